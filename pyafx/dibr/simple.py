"""SimpleTextureV2 → :class:`~pyafx.dibr.samples.View` (AFX Amd 1, 4.5.4.3; docs/standard.md §2.2).

The images are loaded (ImageTexture files, PixelTexture SFImages, MovieTexture
frames at the requested time), checked against each other, and handed to the
kernel as flat ``(H·W, C)`` arrays; only pixels with depth ``d > 0`` become samples.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pyafx.base.errors import PyafxError, ValidationError
from pyafx.scene.node import field_location
from pyafx.media.images import DEFAULT_MAX_PIXELS, first_existing, read_image_size
from pyafx.media.textures import texture_node_pixels
from pyafx.dibr.camera import DepthCamera, depth_max
from pyafx.dibr.samples import (NORMAL_ENCODED, NORMAL_NONE, SPLAT_FOOTPRINT, SPLAT_RADIUS, SPLAT_VECTORS,
                      View)

IMAGE_FIELDS = ("texture", "depth", "normal", "splatU", "splatV")
_U16_MAX = 65535.0


def _at(e: PyafxError, path: str, tex=None) -> PyafxError:
    """The same error, placed at ``path`` (node path + field) and, when it has no file
    position, at the texture node's ``url`` (or the node) in its file."""
    loc = e.location
    if loc is None and tex is not None:
        loc = tex.field_locations.get("url") or tex.location
    return type(e)(e.message, loc, path)


class TextureLoader:
    """Texture node → image array, with the scene's security rules and a cache.

    Parameters
    ----------
    base_dir : Path
        Folder that scene URLs are relative to.
    time_s : float
        Scene time for MovieTexture frames.
    allow_outside : bool
        Permit files outside ``base_dir``'s tree.
    max_pixels : int
        Largest image accepted (checked from the header before decoding).
    max_memory : int, str or Budget, optional
        Memory budget for the decoded views (:mod:`pyafx.base.budget`; default: a share
        of the available memory). Every view's need is estimated from its sizes and
        added up before its pixels are read.

    cache : dict, optional
        Where decoded images are kept: pass the renderer's ``texture_cache`` so
        the frames of an animation, DIBR images and mesh textures share one cache
        (:func:`pyafx.media.textures.texture_node_pixels` explains its keys).
        Default: a cache of this loader's own.

    A loader kept across decodes (``decode(..., loader=...)``) reuses decoded
    images, so repeated decodes measure only the decoding.

    Examples
    --------
    >>> import numpy as np, pyafx
    >>> ld = TextureLoader(".")
    >>> px = pyafx.Node("PixelTexture", image=np.zeros((2, 3, 1), np.uint8))
    >>> ld.image(px, grey=True, where="demo").shape
    (2, 3, 1)
    """

    def __init__(self, base_dir: Path | str = ".", *, time_s: float = 0.0, allow_outside: bool = False,
                 max_pixels: int = DEFAULT_MAX_PIXELS, cache: dict | None = None, max_memory=None):
        from pyafx.base.budget import Budget

        self.base_dir = Path(base_dir)
        self.time_s = float(time_s)
        self.allow_outside = allow_outside
        self.max_pixels = int(max_pixels)
        self.budget = Budget.of(max_memory)
        self.reserved_bytes = 0
        self._cache: dict = {} if cache is None else cache

    def reserve(self, what: str, nbytes: int, *, hint: str | None = None, location=None) -> None:
        """Add ``nbytes`` (the estimate for ``what``) to what the decode holds, raising
        :class:`~pyafx.base.errors.ResourceError` first when the total would exceed the budget
        (placed at ``location``, the node's place in its file, when given)."""
        try:
            self.budget.require(what, self.reserved_bytes + nbytes, hint=hint)
        except PyafxError as e:
            if location is None or e.location is not None:
                raise
            raise type(e)(e.message, location, e.path) from None
        self.reserved_bytes += int(nbytes)

    def provide(self, tex, image: np.ndarray) -> None:
        """Use ``image`` ((H, W, C) uint8/uint16, VRML order) for texture node ``tex``.

        For images already in memory (benchmarks, encoders, 16-bit data that a
        PixelTexture cannot hold): the node's url is then never read.
        """
        a = np.asarray(image)
        if a.ndim == 2:
            a = a[:, :, None]
        if a.ndim != 3 or a.dtype not in (np.uint8, np.uint16):
            raise ValueError(f"image must be (H, W, C) uint8 or uint16, got {a.shape} {a.dtype}")
        self._cache[("provided", id(tex))] = (tex, np.ascontiguousarray(a))

    def _provided(self, tex) -> np.ndarray | None:
        hit = self._cache.get(("provided", id(tex)))
        return hit[1] if hit is not None and hit[0] is tex else None

    def _path(self, tex) -> Path:
        return first_existing(list(tex.get("url")), self.base_dir, allow_outside=self.allow_outside)

    def size(self, tex, *, grey: bool, where: str) -> tuple[int, int]:
        """``(width, height)`` of a texture node, from a file header where possible."""
        provided = self._provided(tex)
        if provided is not None:
            return provided.shape[1], provided.shape[0]
        try:
            if tex.decl.name == "ImageTexture":
                path = self._path(tex)
                decoded = self._cache.get(("pixels", path, self.max_pixels))
                if decoded is not None:         # already decoded: no need to open the file again
                    return decoded.shape[1], decoded.shape[0]
                return read_image_size(path)
        except PyafxError as e:
            raise _at(e, where, tex) from None
        img = self.image(tex, grey=grey, where=where)
        return img.shape[1], img.shape[0]

    def image(self, tex, *, grey: bool, where: str) -> np.ndarray:
        """(H, W, C) uint8/uint16 in VRML order (row 0 = bottom)."""
        kind = tex.decl.name
        provided = self._provided(tex)
        if provided is not None:
            return provided
        if kind not in ("PixelTexture", "ImageTexture", "MovieTexture"):
            raise ValidationError(f"a {kind} cannot supply a DIBR image (use ImageTexture, PixelTexture "
                                  f"or MovieTexture)", tex.location, where)
        try:
            return texture_node_pixels(tex, self.base_dir, time_s=self.time_s, grey=grey,
                                       allow_outside=self.allow_outside, max_pixels=self.max_pixels,
                                       cache=self._cache)
        except PyafxError as e:
            raise _at(e, where, tex) from None


def _bits(img: np.ndarray) -> int:
    return 8 * img.dtype.itemsize


def _flat_u16(img: np.ndarray) -> np.ndarray:
    """(H·W, C) uint16 with the full range 0..65535 (8-bit values × 257, exactly c/255)."""
    flat = img.reshape(-1, img.shape[2])
    if flat.dtype == np.uint16:
        return flat
    return np.multiply(flat, 257, dtype=np.uint16)


def simple_texture_view(di, tex, path: str, loader: TextureLoader, *, node_index: int = 0,
                        matrix: np.ndarray | None = None) -> View:
    """Check and prepare one DepthImageV2 whose ``diTexture`` is a SimpleTextureV2.

    Parameters
    ----------
    di, tex : Node
        The DepthImageV2 and its SimpleTextureV2.
    path : str
        Node path of ``tex`` (errors name it and the field).
    loader : TextureLoader
    node_index : int
        Recorded in ``Surfels.source``.
    matrix : (4, 4) float64, optional
        Parent transform of the DepthImageV2.

    Raises
    ------
    ValidationError
        Undefined depth, splatV without splatU, a grey normal map, a colour depth
        image, images of different sizes, grey/colour splat mix-ups.

    Examples
    --------
    >>> import numpy as np, pyafx
    >>> d = np.zeros((2, 2, 1), np.uint8); d[1, 0] = 200          # one valid pixel
    >>> st = pyafx.Node("SimpleTextureV2", depth=pyafx.Node("PixelTexture", image=d))
    >>> di = pyafx.Node("DepthImageV2", diTexture=st)
    >>> v = simple_texture_view(di, st, "ST", TextureLoader("."))
    >>> v.pixel.tolist(), v.camera.d_max
    ([2], 255)
    """
    nodes = {f: tex.get(f) for f in IMAGE_FIELDS}
    present = {f: n for f, n in nodes.items() if n is not None}
    if nodes["depth"] is None and nodes["texture"] is None:
        raise ValidationError("depth is undefined: neither a depth image nor a texture (whose alpha "
                              "would carry depth) is given", field_location(tex, "depth"), f"{path}.depth")
    if nodes["splatV"] is not None and nodes["splatU"] is None:
        raise ValidationError("splatV is given without splatU", field_location(tex, "splatV"), f"{path}.splatV")
    grey_role = {"texture": False, "depth": True, "normal": False, "splatU": False, "splatV": False}
    # sizes first (file headers), so mismatched files are refused before decoding
    sizes = {f: loader.size(n, grey=grey_role[f], where=f"{path}.{f}") for f, n in present.items()}
    if len(set(sizes.values())) > 1:
        desc = ", ".join(f"{f} {w}x{h}" for f, (w, h) in sizes.items())
        raise ValidationError(f"images must all have the same size: {desc}", tex.location, path)
    # the memory the decode will need, from the sizes alone, before any pixel is read
    from pyafx.base.budget import simple_texture_bytes

    w0, h0 = next(iter(sizes.values()))
    loader.reserve(f"{path}: decoding a {w0}x{h0} SimpleTextureV2 ({len(sizes)} image(s))",
                   simple_texture_bytes(w0, h0, len(sizes)), hint="or use smaller images",
                   location=tex.location)
    imgs = {f: loader.image(n, grey=grey_role[f], where=f"{path}.{f}") for f, n in present.items()}
    h_px, w_px = next(iter(imgs.values())).shape[:2]
    view = View(camera=None, pixel=None, image_indexed=True, depth=None)  # type: ignore[arg-type]

    # depth: the grey depth image, else the texture's alpha (then the colour is opaque)
    if "depth" in imgs:
        dimg = imgs["depth"]
        if dimg.shape[2] > 2:
            raise ValidationError(f"the depth image must be grey, got {dimg.shape[2]} channels",
                                  field_location(tex, "depth"), f"{path}.depth")
        view.depth, view.depth_channel = dimg.reshape(-1, dimg.shape[2]), 0
    else:
        dimg = imgs["texture"]
        if dimg.shape[2] not in (2, 4):
            raise ValidationError("depth is NULL and the texture has no alpha channel to carry it",
                                  field_location(tex, "texture"), f"{path}.texture")
        view.depth, view.depth_channel = dimg.reshape(-1, dimg.shape[2]), dimg.shape[2] - 1
        view.alpha_is_depth = True
    d_max = depth_max(_bits(dimg))
    if view.depth.dtype != np.uint16:
        view.depth = view.depth.astype(np.uint16)    # keep values (d_max is from the bits)

    if "texture" in imgs:
        view.color, view.color_scale = _flat_u16(imgs["texture"]), 1.0 / _U16_MAX
    if "normal" in imgs:
        nimg = imgs["normal"]
        if nimg.shape[2] < 3:
            raise ValidationError("the normal map must be a colour (RGB) image, got a grey one",
                                  field_location(tex, "normal"), f"{path}.normal")
        view.normal, view.normal_mode, view.normal_scale = _flat_u16(nimg), NORMAL_ENCODED, 2.0 / _U16_MAX
    else:
        view.normal_mode = NORMAL_NONE

    smin, smax = (float(x) for x in di.get("splatMinMax"))
    view.splat_offset, view.splat_scale = smin, (smax - smin) / _U16_MAX
    if "splatU" in imgs:
        u_grey = imgs["splatU"].shape[2] <= 2
        if u_grey and "splatV" in imgs:
            raise ValidationError("splatU is grey (a circle's radius) but splatV is given; an "
                                  "elliptical splat needs colour splatU and splatV", field_location(tex, "splatV"),
                                  f"{path}.splatV")
        if not u_grey and "splatV" not in imgs:
            raise ValidationError("splatU is a colour image (a vector) but splatV is missing; give "
                                  "splatV, or a grey splatU for a circular splat", field_location(tex, "splatU"),
                                  f"{path}.splatU")
        if not u_grey and imgs["splatV"].shape[2] < 3:
            raise ValidationError("splatV must be a colour image (a vector), got a grey one",
                                  field_location(tex, "splatV"), f"{path}.splatV")
        view.splat_u = _flat_u16(imgs["splatU"])
        if u_grey:
            view.splat_mode = SPLAT_RADIUS
        else:
            view.splat_v, view.splat_mode = _flat_u16(imgs["splatV"]), SPLAT_VECTORS
    else:
        view.splat_mode = SPLAT_FOOTPRINT

    view.pixel = np.flatnonzero(view.depth[:, view.depth_channel])
    view.camera = DepthCamera.from_node(di, w_px, h_px, d_max, path.rsplit(".diTexture", 1)[0])
    view.node_index, view.matrix = node_index, matrix
    return view
