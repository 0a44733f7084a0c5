"""PointTextureV2 → :class:`~pyafx.dibr.samples.View` (AFX Amd 1, 4.5.4.4; docs/standard.md §2.3).

Every inconsistency is refused before anything is allocated at a size the file
merely claims: the width·height limit and the count-prefixed layout are checked
by :func:`~pyafx.scene.dibr_rules.check_layout` (one compiled pass over the array that
exists anyway), the per-sample lengths against its total, and only then are the
per-sample arrays built. Depth values run through AMD1-2 with
``d_max = 2^(depthNbBits+1) − 1``; normals and splat vectors are object-frame
floats used as given.
"""

from __future__ import annotations

import numpy as np

from pyafx.base.errors import ValidationError
from pyafx.scene.node import field_location
from pyafx.dibr.camera import DepthCamera, depth_max
from pyafx.scene.dibr_rules import (DEFAULT_MAX_PIXELS, LayoutError, check_layout, depth_value_problem,  # noqa: F401
                                split_layout)
from pyafx.dibr.samples import (NORMAL_FLOAT, NORMAL_NONE, SPLAT_FOOTPRINT, SPLAT_RADIUS, SPLAT_VECTORS,
                      View)


def point_texture_view(di, tex, path: str, *, max_pixels: int = DEFAULT_MAX_PIXELS,
                       node_index: int = 0, matrix: np.ndarray | None = None, loader=None) -> View:
    """Check and prepare one DepthImageV2 whose ``diTexture`` is a PointTextureV2.

    Parameters
    ----------
    di, tex : Node
        The DepthImageV2 and its PointTextureV2.
    path : str
        Node path of ``tex`` (errors name it and the field).
    max_pixels : int
        Largest ``width·height`` accepted.
    loader : TextureLoader, optional
        Its memory budget is charged with this view's samples before they are made.

    Raises
    ------
    ValidationError
        Layout errors (counts past the end, leftovers, negative counts), too many
        pixels, a depth value below 0 or above d_max, colour / normal / splat lengths that are
        not one per depth value, splatV without splatU.

    Examples
    --------
    >>> import pyafx
    >>> pt = pyafx.Node("PointTextureV2", width=2, height=1, depthNbBits=7,
    ...                 depth=[1, 255, 2, 1, 128], color=[[1, 0, 0], [0, 1, 0], [0, 0, 1]])
    >>> v = point_texture_view(pyafx.Node("DepthImageV2", diTexture=pt), pt, "PT")
    >>> v.pixel.tolist(), v.layer.tolist(), v.depth[:, 0].tolist()
    ([0, 1, 1], [0, 0, 1], [255, 1, 128])
    """
    w_px, h_px, bits = int(tex.get("width")), int(tex.get("height")), int(tex.get("depthNbBits"))
    if not 0 <= bits <= 31:
        raise ValidationError(f"depthNbBits {bits} is outside 0..31", field_location(tex, "depthNbBits"),
                              f"{path}.depthNbBits")
    depth = tex.get("depth")
    try:
        total = check_layout(depth, w_px, h_px, max_pixels)
    except LayoutError as e:
        raise ValidationError(str(e), field_location(tex, "depth"), f"{path}.depth") from None

    color, splat_u, splat_v = tex.get("color"), tex.get("splatU"), tex.get("splatV")
    normal_node = tex.get("normal")
    normals = normal_node.get("vector") if normal_node is not None else None
    for fname, arr in (("color", color), ("splatU", splat_u), ("splatV", splat_v)):
        if len(arr) and len(arr) != total:
            raise ValidationError(f"has {len(arr)} values for {total} depth values; there must be "
                                  f"one per depth value (or none)", field_location(tex, fname), f"{path}.{fname}")
    if normals is not None and len(normals) != total:
        raise ValidationError(f"Normal has {len(normals)} vectors for {total} depth values; there "
                              f"must be one per depth value", field_location(tex, "normal"), f"{path}.normal")
    if len(splat_v) and not len(splat_u):
        raise ValidationError("splatV is given without splatU", field_location(tex, "splatV"), f"{path}.splatV")

    if loader is not None:
        from pyafx.base.budget import samples_bytes

        # the split layout (three int64 arrays) and the samples built from it
        loader.reserve(f"{path}: decoding a {w_px}x{h_px} PointTextureV2 ({total} depth values)",
                       samples_bytes(total) + 24 * total, location=tex.location)
    pixel, layer, values = split_layout(depth, w_px, h_px, max_pixels)
    d_max = depth_max(bits + 1)
    problem = depth_value_problem(pixel, layer, values, w_px, d_max)
    if problem:
        raise ValidationError(problem, field_location(tex, "depth"), f"{path}.depth")

    view = View(camera=DepthCamera.from_node(di, w_px, h_px, d_max,
                                             path.rsplit(".diTexture", 1)[0]),
                pixel=pixel, image_indexed=False, depth=values.reshape(-1, 1), layer=layer,
                node_index=node_index, matrix=matrix)
    if len(color):
        view.color = np.ascontiguousarray(color, np.float32)
    if normals is not None:
        view.normal, view.normal_mode = np.ascontiguousarray(normals, np.float32), NORMAL_FLOAT
    else:
        view.normal_mode = NORMAL_NONE
    if len(splat_v):
        view.splat_u = np.ascontiguousarray(splat_u, np.float32)
        view.splat_v = np.ascontiguousarray(splat_v, np.float32)
        view.splat_mode = SPLAT_VECTORS
    elif len(splat_u):
        # splatU alone: a circle of radius |splatU| in the normal's plane
        view.splat_u = np.linalg.norm(np.asarray(splat_u, np.float32), axis=1,
                                      keepdims=True).astype(np.float32)
        view.splat_mode = SPLAT_RADIUS
    else:
        view.splat_mode = SPLAT_FOOTPRINT
    return view
