"""Depth image-based representation, version 2 (AFX Amd 1, 4.5.4): decoding to surfels.

Public API::

    import pyafx, pyafx.dibr
    scene = pyafx.load("object.bt")
    surfels = pyafx.dibr.decode(scene, time_s=0.0)          # everything, world space
    objects = pyafx.dibr.decode_objects(scene, time_s=0.0)  # [(group path, Surfels)]

Authoring: ``pyafx.make_dibr(source, layout=..., resolution=...) -> Scene``
(implemented in :mod:`pyafx.pipeline.authoring`, resolved on first use) and
:func:`~pyafx.dibr.encode.encode_views` (buffers → nodes, :mod:`~pyafx.dibr.encode`).

Modules: :mod:`~pyafx.dibr.camera` (pixel ↔ point), :mod:`~pyafx.dibr.simple`
and :mod:`~pyafx.dibr.point` (texture nodes → views), :mod:`~pyafx.dibr.samples`
(the compiled kernel), :mod:`~pyafx.scene.dibr_rules` (PointTextureV2 array layout, shared with validation);
MovieTexture frames come from :mod:`pyafx.media.video`.

:func:`describe_depth_image` gives ``pyafx info`` its DepthImageV2 details.
"""

from __future__ import annotations

from pyafx.base.errors import PyafxError
from pyafx.dibr.camera import DepthCamera, depth_max, depth_from_dist, dist_from_depth
from pyafx.dibr.encode import encode_views, point_texture
from pyafx.dibr.decode import DepthImageRef, decode, decode_objects, depth_image_view, find_depth_images, objects_from_refs
from pyafx.dibr.samples import View, build_surfels
from pyafx.dibr.simple import TextureLoader


def describe_depth_image(node, scene) -> dict:
    """``pyafx info`` details of a DepthImageV2: resolution, bit depth, maps, valid samples.

    Problems reading its images are reported as ``decode_error``, never raised.

    Examples
    --------
    >>> import numpy as np, pyafx
    >>> d = np.zeros((2, 3, 1), np.uint8); d[0, 0] = 9
    >>> di = pyafx.Node("DepthImageV2", diTexture=pyafx.Node("SimpleTextureV2",
    ...                 depth=pyafx.Node("PixelTexture", image=d)))
    >>> info = describe_depth_image(di, pyafx.Scene(roots=[di]))
    >>> info["resolution"], info["depth_bits"], info["valid_samples"], info["maps"]
    ('3x2', 8, 1, ['depth'])
    """
    out: dict = {"projection": "orthographic" if node.get("orthographic") else "perspective"}
    tex = node.get("diTexture")
    if tex is None:
        out["valid_samples"] = 0
        return out
    if tex.decl.name == "SimpleTextureV2":
        out["maps"] = [f for f in ("texture", "depth", "normal", "splatU", "splatV")
                       if tex.get(f) is not None]
    elif tex.decl.name == "PointTextureV2":
        out["maps"] = [f for f, present in (
            ("color", len(tex.get("color")) > 0), ("normal", tex.get("normal") is not None),
            ("splatU", len(tex.get("splatU")) > 0), ("splatV", len(tex.get("splatV")) > 0))
            if present]
    try:
        loader = TextureLoader(scene.base_dir if scene is not None else ".")
        view = depth_image_view(DepthImageRef(node, node.label(), None, node.label()), loader)
        cam = view.camera
        out["resolution"] = f"{cam.width_px}x{cam.height_px}"
        out["depth_bits"] = cam.d_max.bit_length()
        out["valid_samples"] = len(view)
    except PyafxError as e:
        out["decode_error"] = str(e)
    return out


def __getattr__(name: str):
    # pyafx.make_dibr is implemented in pyafx.pipeline.authoring, a layer above (it captures views
    # with the renderer): resolved on first use, so importing pyafx.dibr loads no renderer
    # (tests/test_layers.py lists this lazy forward in SHIMS).
    if name == "make":
        from pyafx.pipeline.authoring import make

        return make
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["decode", "decode_objects", "find_depth_images", "depth_image_view", "DepthImageRef",
           "DepthCamera", "depth_max", "dist_from_depth", "depth_from_dist", "View",
           "build_surfels", "TextureLoader", "describe_depth_image", "encode_views", "point_texture",
           "make"]
