"""DIBR encoding: per-pixel surface samples → DepthImageV2 nodes (the inverse of decoding).

:mod:`pyafx.dibr.camera` holds the arithmetic in both directions
(:meth:`~pyafx.dibr.camera.DepthCamera.pixel_to_local` and its exact inverse
:meth:`~pyafx.dibr.camera.DepthCamera.local_to_pixel`, :func:`depth_from_dist`);
this module only rounds and packs what those functions give, so an encoded
sample decodes to the point it came from within half a depth quantum along the
view axis (and exactly at the pixel centre across it).

What is here (no rendering; the views are captured by
:mod:`pyafx.draw.capture`, and :func:`pyafx.make_dibr` ties the two together):

* camera layouts: :func:`box_cameras` (the standard's BoxTexture: six orthographic
  views on the faces of a bounding box, one square-pixel lattice shared by all
  faces), :func:`orbit_cameras` (N perspective views around the object) and
  :func:`axis_cameras` (the orthographic views of a layered depth image);
* :func:`encode_views`: per-pixel distance / colour / normal buffers →
  ``DepthImageV2 { SimpleTextureV2 }`` nodes and the images they name;
* :func:`point_texture`: samples binned on an orthographic grid → one
  ``DepthImageV2 { PointTextureV2 }`` (count-prefixed layered depth);
* :func:`lighting_info` / :func:`lighting_of`: the colour-and-light mark a made
  object carries in its ``WorldInfo`` (docs/dibr-make.md).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pyafx.base.errors import PyafxError
from pyafx.base.geometry import rotation_from_matrix
from pyafx.scene.node import Node
from pyafx.dibr.camera import DepthCamera, depth_from_dist, depth_max

#: ``WorldInfo.info`` entry prefix of the colour-and-light mark.
LIGHTING_TAG = "pyafx:dibr-lighting="
#: The two rules: samples store albedo and are lit through their normals, or they
#: store the final (unlit) colour.
LIT, UNLIT = "lit", "unlit"

#: Maps a SimpleTextureV2 may carry (``--maps``).
MAPS = ("color", "depth", "normal", "splat")

#: (name, axis, sign): the six BoxTexture faces; the view of face (axis, sign)
#: sits on the +sign side of the box and looks towards −sign along the axis.
BOX_FACES = (("front", 2, 1), ("back", 2, -1), ("right", 0, 1), ("left", 0, -1),
             ("top", 1, 1), ("bottom", 1, -1))

#: Camera (x right, y up, viewing −z) in world axes for a view looking along −sign·axis.
_FACE_AXES = {(2, 1): ((1, 0, 0), (0, 1, 0)), (2, -1): ((-1, 0, 0), (0, 1, 0)),
              (0, 1): ((0, 0, -1), (0, 1, 0)), (0, -1): ((0, 0, 1), (0, 1, 0)),
              (1, 1): ((1, 0, 0), (0, 0, -1)), (1, -1): ((1, 0, 0), (0, 0, 1))}


def _rotation(x_axis, y_axis) -> np.ndarray:
    x = np.asarray(x_axis, np.float64)
    y = np.asarray(y_axis, np.float64)
    return np.stack([x, y, np.cross(x, y)], axis=1)


@dataclass(frozen=True)
class Lattice:
    """A square-pixel lattice over a box: pixel centres at ``origin + (k + ½)·h``.

    Every BoxTexture face and every layered-depth axis of one object uses the same
    lattice, so a sample decoded from one view lies on the lattice of the views
    perpendicular to it (what makes :func:`point_texture` round trips exact).

    Attributes
    ----------
    origin : (3,) float64
        Lower corner of the padded box.
    h : float
        Pixel spacing (world units).
    cells : (3,) int
        Pixels along x, y, z.
    """

    origin: np.ndarray
    h: float
    cells: tuple[int, int, int]

    @staticmethod
    def around(lo, hi, resolution: int, pad_px: int = 1) -> "Lattice":
        """The lattice whose longest side has ``resolution`` pixels, ``pad_px`` of them
        empty on each side (so silhouettes are never cut by the image border).

        Examples
        --------
        >>> lat = Lattice.around((0, 0, 0), (2, 1, 1), 10)
        >>> lat.h, lat.cells
        (0.25, (10, 6, 6))
        """
        lo, hi = np.asarray(lo, np.float64), np.asarray(hi, np.float64)
        ext = np.maximum(hi - lo, 0.0)
        big = float(ext.max())
        if not big > 0:
            big = 1.0
        n_in = max(int(resolution) - 2 * pad_px, 1)
        h = big / n_in
        cells = np.maximum(np.ceil(ext / h - 1e-9).astype(int), 1) + 2 * pad_px
        origin = (lo + hi) / 2.0 - cells * h / 2.0
        return Lattice(origin, h, tuple(int(c) for c in cells))

    @property
    def lo(self) -> np.ndarray:
        return self.origin

    @property
    def hi(self) -> np.ndarray:
        return self.origin + np.asarray(self.cells) * self.h


def _face_camera(lat: Lattice, axis: int, sign: int, d_max: int, margin: float) -> DepthCamera:
    """Orthographic view of face (axis, sign) of the lattice box; near/far span the box."""
    R = _rotation(*_FACE_AXES[(axis, sign)])
    lo, hi = lat.lo, lat.hi
    centre = (lo + hi) / 2.0
    pos = centre.copy()
    pos[axis] = (hi[axis] if sign > 0 else lo[axis]) + sign * margin
    ix = int(np.argmax(np.abs(R[:, 0])))
    iy = int(np.argmax(np.abs(R[:, 1])))
    w_px, h_px = lat.cells[ix], lat.cells[iy]
    return DepthCamera(pos, R, np.array([w_px * lat.h, h_px * lat.h]), margin,
                       margin + float(hi[axis] - lo[axis]), True, int(w_px), int(h_px), int(d_max))


def box_cameras(lo, hi, resolution: int, depth_bits: int = 16) -> list[tuple[str, DepthCamera]]:
    """The six BoxTexture views of the box ``lo..hi``, on one shared lattice.

    Near/far enclose the (padded) box exactly, from a viewpoint ``h`` outside it.

    Examples
    --------
    >>> cams = box_cameras((-1, -1, -1), (1, 1, 1), 8)
    >>> [(n, c.width_px, c.height_px) for n, c in cams][:2]
    [('front', 8, 8), ('back', 8, 8)]
    >>> c = cams[0][1]; round(c.near, 3), round(c.far, 3), c.position.round(3).tolist()
    (0.333, 3.0, [0.0, 0.0, 1.667])
    """
    lat = Lattice.around(lo, hi, resolution)
    return [(name, _face_camera(lat, axis, sign, depth_max(depth_bits), lat.h))
            for name, axis, sign in BOX_FACES]


def axis_cameras(lat: Lattice, axes=(0, 1, 2), depth_bits: int = 16) -> list[tuple[str, DepthCamera]]:
    """Orthographic layered-depth views along ``axes`` (each from its + side) of a lattice."""
    names = {0: "x", 1: "y", 2: "z"}
    return [(names[a], _face_camera(lat, a, 1, depth_max(depth_bits), lat.h)) for a in axes]


def orbit_cameras(lo, hi, n_views: int, resolution: int, depth_bits: int = 16,
                  fov_rad: float = 0.6, elevation_rad: float = 0.35) -> list[tuple[str, DepthCamera]]:
    """``n_views`` perspective views around the box ``lo..hi`` (alternating above and
    below the equator by ``elevation_rad``), each framing the bounding sphere.

    Examples
    --------
    >>> cams = orbit_cameras((-1, -1, -1), (1, 1, 1), 4, 16)
    >>> len(cams), cams[0][1].orthographic, cams[0][1].width_px
    (4, False, 16)
    """
    lo, hi = np.asarray(lo, np.float64), np.asarray(hi, np.float64)
    centre = (lo + hi) / 2.0
    radius = max(float(np.linalg.norm(hi - lo)) / 2.0, 1e-9)
    dist = radius / np.sin(fov_rad / 2.0) * 1.02
    out = []
    for k in range(int(n_views)):
        az = 2.0 * np.pi * k / n_views
        el = elevation_rad * (1 if k % 2 == 0 else -1)
        back = np.array([np.sin(az) * np.cos(el), np.sin(el), np.cos(az) * np.cos(el)])
        x = np.cross((0.0, 1.0, 0.0), back)
        x /= np.linalg.norm(x)
        R = _rotation(x, np.cross(back, x))
        out.append((f"orbit{k}", DepthCamera(centre + dist * back, R, np.array([fov_rad, fov_rad]),
                                             dist - radius * 1.01, dist + radius * 1.01, False,
                                             int(resolution), int(resolution), depth_max(depth_bits))))
    return out


# ------------------------------------------------------------------ quantisation
def quantise_depth(camera: DepthCamera, dist: np.ndarray) -> np.ndarray:
    """Distances → depth values (AMD1-2 inverted, rounded); 0 where there is no sample
    (``dist`` not finite or outside near..far).

    Examples
    --------
    >>> cam = DepthCamera.from_fields(position=(0, 0, 0), orientation=(0, 0, 1, 0), fov=(1, 1),
    ...                               near=1.0, far=3.0, orthographic=True, width_px=1,
    ...                               height_px=1, d_max=255)
    >>> quantise_depth(cam, np.array([1.0, 3.0, 2.0, np.inf])).tolist()
    [255, 1, 128, 0]
    """
    dist = np.asarray(dist, np.float64)
    ok = np.isfinite(dist) & (dist >= camera.near) & (dist <= camera.far)
    d = depth_from_dist(np.where(ok, dist, camera.far), camera.near, camera.far, camera.d_max)
    d = np.clip(np.rint(d), 1, camera.d_max)
    dtype = np.uint8 if camera.d_max <= 255 else (np.uint16 if camera.d_max <= 65535 else np.uint32)
    return np.where(ok, d, 0).astype(dtype)


def encode_normals(normals: np.ndarray, valid: np.ndarray | None = None) -> np.ndarray:
    """Unit normals (…, 3) → 8-bit RGB ``round((n + 1)/2 · 255)``; black where not valid.

    The decoder reads ``c·2/255 − 1`` and takes black (length √3) as "no normal".

    Examples
    --------
    >>> encode_normals(np.array([[0.0, 0.0, 1.0]])).tolist()
    [[128, 128, 255]]
    """
    n = np.asarray(normals, np.float64)
    out = np.rint((np.clip(n, -1, 1) + 1.0) * 127.5).astype(np.uint8)
    if valid is not None:
        out[~valid] = 0
    return out


def footprint_axes(camera: DepthCamera, points: np.ndarray, normals: np.ndarray,
                   cap: float = 4.0) -> tuple[np.ndarray, np.ndarray]:
    """The pixel footprint projected along the viewing ray onto each sample's tangent
    plane (the decoder's rule without splat maps; the tilt stretch capped at ``cap``).

    Returns ``(axis_u, axis_v)``, (N, 3) float64 each.
    """
    p = np.asarray(points, np.float64).reshape(-1, 3)
    n = np.asarray(normals, np.float64).reshape(-1, 3)
    q = (p - camera.position) @ camera.rotation
    hs = camera.pixel_spacing(-q[:, 2])
    w = camera.view_directions(p)
    ex, ey = camera.rotation[:, 0], camera.rotation[:, 1]
    u0, v0 = hs[:, :1] * ex, hs[:, 1:] * ey
    cos_t = np.abs(np.einsum("ij,ij->i", w, n))
    t2 = np.cross(n, w)
    l2 = np.linalg.norm(t2, axis=1, keepdims=True)
    ok = l2[:, 0] > 1e-9
    t2 = np.where(ok[:, None], t2 / np.maximum(l2, 1e-30), 0.0)
    e1 = np.cross(t2, w)
    t1 = np.cross(n, t2)
    t1 = np.where((np.einsum("ij,ij->i", e1, t1) < 0)[:, None], -t1, t1)
    stretch = 1.0 / np.maximum(cos_t, 1.0 / cap)

    def project(a):
        a2 = np.einsum("ij,ij->i", a, t2)[:, None]
        a1 = (np.einsum("ij,ij->i", a, e1) * stretch)[:, None]
        return np.where(ok[:, None], a2 * t2 + a1 * t1, a)

    return project(u0), project(v0)


# ------------------------------------------------------------------ nodes
@dataclass
class EncodedView:
    """One encoded SimpleTextureV2 view: its node and the images its URLs name.

    Attributes
    ----------
    node : Node
        The DepthImageV2.
    images : dict[str, ndarray]
        File name → image in VRML order (row 0 = bottom): colour (H, W, 3|4) uint8,
        depth (H, W) uint8/uint16, normal / splat (H, W, 3) uint8.
    n_samples : int
        Pixels with a sample (depth > 0).
    """

    node: Node
    images: dict = field(default_factory=dict)
    n_samples: int = 0


def camera_fields(camera: DepthCamera) -> dict:
    """The DepthImageV2 fields of a camera (position, orientation, fieldOfView, planes)."""
    return dict(position=[float(x) for x in camera.position],
                orientation=[float(x) for x in rotation_from_matrix(camera.rotation)],
                fieldOfView=[float(x) for x in camera.fov], nearPlane=float(camera.near),
                farPlane=float(camera.far), orthographic=bool(camera.orthographic))


def _texture(url: str) -> Node:
    return Node("ImageTexture", url=[url])


def encode_views(cameras: list[tuple[str, DepthCamera]], dist: list[np.ndarray],
                 color: list[np.ndarray], normal: list[np.ndarray] | None = None, *,
                 maps=("color", "depth", "normal"), prefix: str = "view",
                 def_prefix: str | None = None) -> list[EncodedView]:
    """Per-view buffers → DepthImageV2 { SimpleTextureV2 } nodes and their images.

    Parameters
    ----------
    cameras : list of (name, DepthCamera)
    dist : list of (H, W) float
        Distance from each view's viewpoint plane, VRML row order (row 0 = bottom);
        inf where the view sees nothing.
    color : list of (H, W, 4) float in [0, 1]
        RGBA (alpha is written only where it is not all 1).
    normal : list of (H, W, 3) float, optional
        Unit normals in the DepthImageV2's frame.
    maps : iterable of {"color", "depth", "normal", "splat"}
        The maps written ("depth" always is).
    prefix : str
        Image file names are ``{prefix}_{view}_{c|d|n|su|sv}.png`` (relative URLs).
    def_prefix : str, optional
        DEF names ``{def_prefix}_{view}`` for the nodes.

    Examples
    --------
    >>> cams = box_cameras((-1, -1, -1), (1, 1, 1), 4)[:1]
    >>> dist = [np.full((4, 4), 1.0)]; dist[0][0, 0] = np.inf
    >>> col = [np.ones((4, 4, 4))]
    >>> ev = encode_views(cams, dist, col, maps=("color", "depth"))[0]
    >>> sorted(ev.images), ev.n_samples, ev.node.get("diTexture").get("depth").get("url")
    (['view_front_c.png', 'view_front_d.png'], 15, ['view_front_d.png'])
    """
    maps = set(maps) | {"depth"}
    unknown = maps - set(MAPS)
    if unknown:
        raise PyafxError(f"unknown map(s) {', '.join(sorted(unknown))}; choose from {', '.join(MAPS)}")
    out = []
    for k, (name, cam) in enumerate(cameras):
        d = quantise_depth(cam, dist[k])
        valid = d > 0
        base = f"{prefix}_{name}"
        images = {f"{base}_d.png": d}
        tex = {"depth": _texture(f"{base}_d.png")}
        if "color" in maps:
            c = np.clip(np.asarray(color[k], np.float64), 0.0, 1.0)
            opaque = bool(np.all(c[..., 3][valid] >= 1.0))
            c8 = np.rint(c[..., :3 if opaque else 4] * 255.0).astype(np.uint8)
            c8[~valid] = 0
            images[f"{base}_c.png"] = c8
            tex["texture"] = _texture(f"{base}_c.png")
        node_extra = {}
        if ("normal" in maps or "splat" in maps) and normal is not None:
            n = np.asarray(normal[k], np.float64)
            if "normal" in maps:
                images[f"{base}_n.png"] = encode_normals(n, valid)
                tex["normal"] = _texture(f"{base}_n.png")
            if "splat" in maps:
                su, sv, smin, smax = _splat_images(cam, d, n, valid)
                images[f"{base}_su.png"], images[f"{base}_sv.png"] = su, sv
                tex["splatU"], tex["splatV"] = _texture(f"{base}_su.png"), _texture(f"{base}_sv.png")
                node_extra["splatMinMax"] = [smin, smax]
        node = Node("DepthImageV2", def_name=f"{def_prefix}_{name}" if def_prefix else None,
                    **camera_fields(cam), **node_extra,
                    diTexture=Node("SimpleTextureV2", **tex))
        out.append(EncodedView(node, images, int(valid.sum())))
    return out


def _splat_images(cam: DepthCamera, d: np.ndarray, n: np.ndarray, valid: np.ndarray):
    """splatU / splatV colour images of the footprint axes and their value range."""
    H, W = d.shape
    jj, ii = np.nonzero(valid)
    pts = cam.pixel_to_local(ii, jj, d[jj, ii])
    u, v = footprint_axes(cam, pts, n[jj, ii])
    lo = float(min(u.min(), v.min())) if len(u) else -1.0
    hi = float(max(u.max(), v.max())) if len(u) else 1.0
    if not hi > lo:
        hi = lo + 1.0
    imgs = []
    for a in (u, v):
        img = np.zeros((H, W, 3), np.uint8)
        img[jj, ii] = np.rint((a - lo) / (hi - lo) * 255.0).astype(np.uint8)
        imgs.append(img)
    return imgs[0], imgs[1], lo, hi


def _pixel_depth_order(pix: np.ndarray, d: np.ndarray, d_max: int) -> np.ndarray:
    """``np.lexsort((-d, pix))`` (by pixel, then largest depth value first, ties in input
    order): one plain argsort of a packed int64 key (pixel, d_max − d, index) when it
    fits in 63 bits, which is several times faster than the two-key stable sort."""
    n = len(pix)
    if not n:
        return np.zeros(0, np.int64)
    bits_i = max(int(n - 1).bit_length(), 1)
    bits_d = max(int(d_max).bit_length(), 1)
    if int(pix.max()).bit_length() + bits_d + bits_i > 63:
        return np.lexsort((-d, pix))
    key = (pix.astype(np.int64) << (bits_d + bits_i)) | ((d_max - d) << bits_i) | np.arange(n)
    return np.argsort(key)


def point_texture(camera: DepthCamera, i: np.ndarray, j: np.ndarray, dist: np.ndarray,
                  color: np.ndarray | None = None, normal: np.ndarray | None = None,
                  max_layers: int | None = None, def_name: str | None = None,
                  splat: np.ndarray | None = None) -> tuple[Node, int]:
    """Samples at pixels ``(i, j)`` (j from the bottom) → DepthImageV2 { PointTextureV2 }.

    Samples are sorted per pixel front to back (the layer order of AFX 4.5.4.4);
    ``max_layers`` keeps the nearest ones. ``camera.d_max`` must be
    ``2^(depthNbBits + 1) − 1``. ``splat`` ``(N, 2, 3)``: each sample's splat axes
    (``splatU``, ``splatV``, in the camera's local frame), for samples that do not lie
    on the pixel grid. Returns the node and the number of samples kept.

    Examples
    --------
    >>> cam = DepthCamera.from_fields(position=(0, 0, 2), orientation=(0, 0, 1, 0),
    ...                               fov=(2, 1), near=1.0, far=3.0, orthographic=True,
    ...                               width_px=2, height_px=1, d_max=255)
    >>> node, n = point_texture(cam, np.array([1, 1, 0]), np.array([0, 0, 0]),
    ...                         np.array([2.5, 1.5, 2.0]))
    >>> node.get("diTexture").get("depth").tolist(), n
    ([1, 128, 2, 192, 64], 3)
    """
    W, H = camera.width_px, camera.height_px
    d = quantise_depth(camera, dist).astype(np.int64)
    keep = (d > 0) & (i >= 0) & (i < W) & (j >= 0) & (j < H)
    pix = (np.asarray(j, np.int64) * W + np.asarray(i, np.int64))[keep]
    d = d[keep]
    order = _pixel_depth_order(pix, d, int(camera.d_max))   # per pixel, nearest first
    pix, d = pix[order], d[order]
    idx = np.flatnonzero(keep)[order]
    if max_layers is not None and len(pix):
        first = np.searchsorted(pix, pix, side="left")
        rank = np.arange(len(pix)) - first
        sel = rank < int(max_layers)
        pix, d, idx = pix[sel], d[sel], idx[sel]
    counts = np.bincount(pix, minlength=W * H)
    depth = np.empty(W * H + len(pix), np.int64)
    starts = np.arange(W * H) + np.concatenate([[0], np.cumsum(counts)[:-1]])
    depth[starts] = counts
    slot = np.ones(len(depth), bool)
    slot[starts] = False
    depth[slot] = d
    bits = int(camera.d_max).bit_length() - 1
    tex = dict(width=W, height=H, depthNbBits=bits, depth=depth)
    if color is not None:
        tex["color"] = np.asarray(color, np.float32)[idx, :3]
    if normal is not None:
        tex["normal"] = Node("Normal", vector=np.asarray(normal, np.float32)[idx])
    if splat is not None:
        axes = np.asarray(splat, np.float32)[idx]
        tex["splatU"], tex["splatV"] = axes[:, 0], axes[:, 1]
    node = Node("DepthImageV2", def_name=def_name, **camera_fields(camera),
                diTexture=Node("PointTextureV2", **tex))
    return node, len(pix)


# ------------------------------------------------------------------ colour and light
def lighting_info(rule: str) -> str:
    """The ``WorldInfo.info`` string marking how a made object's colours are meant.

    Examples
    --------
    >>> lighting_info(LIT)
    'pyafx:dibr-lighting=lit'
    """
    if rule not in (LIT, UNLIT):
        raise ValueError(f"lighting rule must be {LIT!r} or {UNLIT!r}, got {rule!r}")
    return LIGHTING_TAG + rule


def lighting_of(roots) -> str | None:
    """The lighting rule marked in the first ``WorldInfo`` under ``roots`` that has one.

    Examples
    --------
    >>> wi = Node("WorldInfo", info=[lighting_info(LIT)])
    >>> lighting_of([Node("Group", children=[wi])])
    'lit'
    """
    from pyafx.scene.node import walk

    for node in walk([r for r in roots if r is not None]):
        if node.decl.name == "WorldInfo":
            for s in node.get("info"):
                if str(s).startswith(LIGHTING_TAG) and str(s)[len(LIGHTING_TAG):].strip() in (LIT, UNLIT):
                    return str(s)[len(LIGHTING_TAG):].strip()
    return None


__all__ = ["Lattice", "box_cameras", "axis_cameras", "orbit_cameras", "quantise_depth",
           "encode_normals", "footprint_axes", "encode_views", "EncodedView", "point_texture",
           "camera_fields", "lighting_info", "lighting_of", "LIT", "UNLIT", "LIGHTING_TAG", "MAPS",
           "BOX_FACES"]
