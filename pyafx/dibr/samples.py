"""Per-sample surfel construction shared by SimpleTextureV2 and PointTextureV2.

Both textures reduce to a :class:`View`: a :class:`~pyafx.dibr.camera.DepthCamera`,
the pixel of every sample, and the raw per-pixel (SimpleTexture images) or
per-sample (PointTexture arrays) sources of depth, colour, normal and splat data.
One compiled, parallel kernel turns a list of views into one :class:`Surfels`
in a single pass per sample, writing straight into arrays allocated once for the
whole group (so a six-view BoxTexture is never concatenated afterwards).

The kernel repeats the camera arithmetic of :mod:`pyafx.dibr.camera` (the numpy
twin; tests compare the two) and adds the splat-axis rules of docs/standard.md §2.2/§2.3:

* colour splatU + splatV ⇒ the two axes (``splatMin + c/c_max·(splatMax − splatMin)``
  per channel for images, as given for PointTexture);
* grey splatU (PointTexture: splatU without splatV) ⇒ a circle of that radius in
  the normal's plane (facing the reference camera without a normal);
* no splat data ⇒ the pixel footprint, projected along the viewing ray onto the
  normal's plane (the axis across the tilt grows as h/cos θ, capped at 4h), or
  facing the reference camera without a normal.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pyafx.base.numba_cache import njit, run_ranges  # numba itself: on first call

from pyafx.drawables import Surfels
from pyafx.dibr.camera import DepthCamera

#: Footprint stretch cap: the axis across a tilt is h / max(cos θ, 1/FOOTPRINT_CAP).
FOOTPRINT_CAP = 4.0

NORMAL_NONE, NORMAL_ENCODED, NORMAL_FLOAT = 0, 1, 2
SPLAT_FOOTPRINT, SPLAT_RADIUS, SPLAT_VECTORS = 0, 1, 2


@dataclass
class View:
    """What the kernel needs for one DepthImageV2.

    Attributes
    ----------
    camera : DepthCamera
    pixel : (S,) int64
        ``j·W + i`` of each sample (j from the bottom).
    image_indexed : bool
        True: the sources below have one row per *pixel* (``H·W`` rows, looked up
        through ``pixel``); False: one row per *sample* (``S`` rows).
    depth : (R, Cd) integer array
        Depth values, read from column ``depth_channel``.
    color : (R, Cc) array or None
        Cc = 1 grey, 2 grey+alpha, 3 RGB, 4 RGBA; multiplied by ``color_scale``.
    alpha_is_depth : bool
        The colour's alpha carries depth, so the colour is opaque.
    normal : (R, >=3) array or None
        ``normal_mode`` NORMAL_ENCODED: ``n = c·normal_scale − 1`` (normal_scale =
        2/c_max); NORMAL_FLOAT: as given.
    splat_u, splat_v : (R, 3) / (R, 1) arrays or None
        ``splat_mode`` SPLAT_VECTORS uses both, SPLAT_RADIUS column 0 of splat_u;
        each value is mapped by ``splat_offset + splat_scale·c``.
    layer : (S,) int32 or None
        PointTexture layer of each sample (0 for SimpleTexture).
    node_index : int
        Recorded in ``Surfels.source``.
    matrix : (4, 4) float64
        Local (DepthImageV2 parent) frame → output frame.
    """

    camera: DepthCamera
    pixel: np.ndarray
    image_indexed: bool
    depth: np.ndarray
    depth_channel: int = 0
    color: np.ndarray | None = None
    color_scale: float = 1.0
    alpha_is_depth: bool = False
    normal: np.ndarray | None = None
    normal_mode: int = NORMAL_NONE
    normal_scale: float = 1.0
    splat_u: np.ndarray | None = None
    splat_v: np.ndarray | None = None
    splat_mode: int = SPLAT_FOOTPRINT
    splat_offset: float = 0.0
    splat_scale: float = 1.0
    layer: np.ndarray | None = None
    node_index: int = 0
    matrix: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.pixel)

    @property
    def has_normals(self) -> bool:
        """The view defines normals (a normal source, or splatU × splatV)."""
        return self.normal_mode != NORMAL_NONE or self.splat_mode == SPLAT_VECTORS


@njit(cache=True, inline="always")
def _cross(ax, ay, az, bx, by, bz):  # pragma: no cover - numba
    return ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx


def _build(pix, image_indexed, layer, has_layer, node_index,
           depth, dch, cam, R, C,
           color, has_color, color_scale, alpha_is_depth,
           normal, normal_mode, normal_scale,
           su, sv, splat_mode, s_off, s_scale,
           L, T, NM, want_normals,
           out_pos, out_col, out_u, out_v, out_nrm, out_src):
    """Fill the output rows of every sample: :func:`_build_range` over chunks of
    samples on numba's threads (``run_ranges``: no parfor to compile, issue 25)."""
    run_ranges(_build_range, pix.shape[0], pix, image_indexed, layer, has_layer, node_index,
               depth, dch, cam, R, C, color, has_color, color_scale, alpha_is_depth,
               normal, normal_mode, normal_scale, su, sv, splat_mode, s_off, s_scale,
               L, T, NM, want_normals, out_pos, out_col, out_u, out_v, out_nrm, out_src)


# error_model="numpy": no zero-division checks in the hot loop (no divisor can be 0 here);
# fastmath without nnan/ninf: reassociation and reciprocals, NaN tests stay meaningful.
@njit(cache=True, nogil=True, error_model="numpy", fastmath={"contract", "arcp", "nsz", "reassoc"})
def _build_range(lo, hi, pix, image_indexed, layer, has_layer, node_index,  # pragma: no cover - numba
                 depth, dch, cam, R, C,
                 color, has_color, color_scale, alpha_is_depth,
                 normal, normal_mode, normal_scale,
                 su, sv, splat_mode, s_off, s_scale,
                 L, T, NM, want_normals,
                 out_pos, out_col, out_u, out_v, out_nrm, out_src):
    """Samples ``lo..hi-1`` of :func:`_build`, serially."""
    ortho = cam[0] != 0.0
    W = np.int32(cam[1])      # 32-bit division: pixel indices are below 2^31 (max_pixels)
    inv_w = 1.0 / cam[1]
    inv_h = 1.0 / cam[2]
    sx, sy, near, far, dm1 = cam[3], cam[4], cam[5], cam[6], cam[7]
    span = far - near
    inv_dm1 = 1.0 / dm1
    inv_cap = 1.0 / cam[8]
    n_color = color.shape[1]
    for k in range(np.uint64(lo), np.uint64(hi)):   # unsigned: no wrap-around tests
        p = np.int64(pix[k])
        src = p if image_indexed else np.int64(k)
        p32 = np.int32(p)
        j = p32 // W
        i = p32 - j * W
        d = float(depth[src, dch])
        # AMD1-2; standard.md pixel centres and camera mapping
        dist = near + (1.0 - (d - 1.0) * inv_dm1) * span
        u = (i + 0.5) * inv_w
        v = (j + 0.5) * inv_h
        if ortho:
            x = (u - 0.5) * sx
            y = (v - 0.5) * sy
            hx = sx * inv_w
            hy = sy * inv_h
        else:
            x = (2.0 * u - 1.0) * sx * dist
            y = (2.0 * v - 1.0) * sy * dist
            hx = 2.0 * dist * sx * inv_w
            hy = 2.0 * dist * sy * inv_h
        z = -dist
        rx = R[0, 0] * x + R[0, 1] * y + R[0, 2] * z
        ry = R[1, 0] * x + R[1, 1] * y + R[1, 2] * z
        rz = R[2, 0] * x + R[2, 1] * y + R[2, 2] * z
        lx, ly, lz = C[0] + rx, C[1] + ry, C[2] + rz
        # viewing ray w (local frame), camera axes ex, ey
        if ortho:
            wx, wy, wz = -R[0, 2], -R[1, 2], -R[2, 2]
        else:
            wl = math.sqrt(rx * rx + ry * ry + rz * rz)
            wx, wy, wz = rx / wl, ry / wl, rz / wl
        exx, exy, exz = R[0, 0], R[1, 0], R[2, 0]
        eyx, eyy, eyz = R[0, 1], R[1, 1], R[2, 1]
        # normal (zero length or not finite => missing for this sample)
        has_n = False
        nx = ny = nz = 0.0
        if normal_mode != 0:
            nx = float(normal[src, 0])
            ny = float(normal[src, 1])
            nz = float(normal[src, 2])
            if normal_mode == 1:
                nx = nx * normal_scale - 1.0
                ny = ny * normal_scale - 1.0
                nz = nz * normal_scale - 1.0
            nl = math.sqrt(nx * nx + ny * ny + nz * nz)
            # an encoded unit normal decodes to length 1 ± quantisation; mid grey
            # (length ~0) and black (length √3) are "no normal here" texels
            if (nl > 0.5 and nl < 1.5) if normal_mode == 1 else (nl > 1e-30 and nl < 1e300):
                nx, ny, nz = nx / nl, ny / nl, nz / nl
                has_n = True
        # splat axes
        if splat_mode == 2:
            ux = s_off + s_scale * float(su[src, 0])
            uy = s_off + s_scale * float(su[src, 1])
            uz = s_off + s_scale * float(su[src, 2])
            vx = s_off + s_scale * float(sv[src, 0])
            vy = s_off + s_scale * float(sv[src, 1])
            vz = s_off + s_scale * float(sv[src, 2])
            if not has_n:
                # splatU × splatV, turned to face the reference camera (a sample
                # the camera saw faces it; the cross product's sign is the encoder's)
                cx, cy, cz = _cross(ux, uy, uz, vx, vy, vz)
                cl = math.sqrt(cx * cx + cy * cy + cz * cz)
                if cl > 1e-30:
                    if cx * wx + cy * wy + cz * wz > 0.0:
                        cl = -cl
                    nx, ny, nz = cx / cl, cy / cl, cz / cl
                    has_n = True
        elif splat_mode == 1:
            r = s_off + s_scale * float(su[src, 0])
            if has_n:
                # tangent t: the camera's x axis projected into the plane (stable, and
                # aligned with the image where the surface faces the camera)
                dn = exx * nx + exy * ny + exz * nz
                tx, ty, tz = exx - dn * nx, exy - dn * ny, exz - dn * nz
                tl = math.sqrt(tx * tx + ty * ty + tz * tz)
                if tl < 1e-6:
                    dn = eyx * nx + eyy * ny + eyz * nz
                    tx, ty, tz = eyx - dn * nx, eyy - dn * ny, eyz - dn * nz
                    tl = math.sqrt(tx * tx + ty * ty + tz * tz)
                tx, ty, tz = tx / tl, ty / tl, tz / tl
                bx, by, bz = _cross(nx, ny, nz, tx, ty, tz)
                ux, uy, uz = r * tx, r * ty, r * tz
                vx, vy, vz = r * bx, r * by, r * bz
            else:
                ux, uy, uz = r * exx, r * exy, r * exz
                vx, vy, vz = r * eyx, r * eyy, r * eyz
        else:
            ux, uy, uz = hx * exx, hx * exy, hx * exz
            vx, vy, vz = hy * eyx, hy * eyy, hy * eyz
            if has_n:
                # Project the footprint along w onto the tangent plane: with t2 = the
                # in-plane direction perpendicular to w, e1 = t2 × w (in the camera
                # plane), t1 = the tilt direction in the tangent plane, P(a) =
                # (a·t2) t2 + (a·e1)/cos θ · t1, the 1/cos θ capped at FOOTPRINT_CAP.
                cos_t = abs(wx * nx + wy * ny + wz * nz)
                t2x, t2y, t2z = _cross(nx, ny, nz, wx, wy, wz)
                l2 = math.sqrt(t2x * t2x + t2y * t2y + t2z * t2z)
                if l2 > 1e-9:
                    t2x, t2y, t2z = t2x / l2, t2y / l2, t2z / l2
                    e1x, e1y, e1z = _cross(t2x, t2y, t2z, wx, wy, wz)
                    t1x, t1y, t1z = _cross(nx, ny, nz, t2x, t2y, t2z)
                    if e1x * t1x + e1y * t1y + e1z * t1z < 0.0:
                        t1x, t1y, t1z = -t1x, -t1y, -t1z
                    stretch = 1.0 / max(cos_t, inv_cap)
                    a2 = ux * t2x + uy * t2y + uz * t2z
                    a1 = (ux * e1x + uy * e1y + uz * e1z) * stretch
                    b2 = vx * t2x + vy * t2y + vz * t2z
                    b1 = (vx * e1x + vy * e1y + vz * e1z) * stretch
                    ux, uy, uz = a2 * t2x + a1 * t1x, a2 * t2y + a1 * t1y, a2 * t2z + a1 * t1z
                    vx, vy, vz = b2 * t2x + b1 * t1x, b2 * t2y + b1 * t1y, b2 * t2z + b1 * t1z
        if not has_n:
            nx, ny, nz = -wx, -wy, -wz
        # local -> output frame (points affine, axes linear, normals inverse transpose)
        out_pos[k, 0] = L[0, 0] * lx + L[0, 1] * ly + L[0, 2] * lz + T[0]
        out_pos[k, 1] = L[1, 0] * lx + L[1, 1] * ly + L[1, 2] * lz + T[1]
        out_pos[k, 2] = L[2, 0] * lx + L[2, 1] * ly + L[2, 2] * lz + T[2]
        out_u[k, 0] = L[0, 0] * ux + L[0, 1] * uy + L[0, 2] * uz
        out_u[k, 1] = L[1, 0] * ux + L[1, 1] * uy + L[1, 2] * uz
        out_u[k, 2] = L[2, 0] * ux + L[2, 1] * uy + L[2, 2] * uz
        out_v[k, 0] = L[0, 0] * vx + L[0, 1] * vy + L[0, 2] * vz
        out_v[k, 1] = L[1, 0] * vx + L[1, 1] * vy + L[1, 2] * vz
        out_v[k, 2] = L[2, 0] * vx + L[2, 1] * vy + L[2, 2] * vz
        if want_normals:
            mx = NM[0, 0] * nx + NM[0, 1] * ny + NM[0, 2] * nz
            my = NM[1, 0] * nx + NM[1, 1] * ny + NM[1, 2] * nz
            mz = NM[2, 0] * nx + NM[2, 1] * ny + NM[2, 2] * nz
            ml = math.sqrt(mx * mx + my * my + mz * mz)
            out_nrm[k, 0] = mx / ml
            out_nrm[k, 1] = my / ml
            out_nrm[k, 2] = mz / ml
        if has_color:
            if n_color <= 2:
                g = color[src, 0] * color_scale
                out_col[k, 0] = g
                out_col[k, 1] = g
                out_col[k, 2] = g
            else:
                out_col[k, 0] = color[src, 0] * color_scale
                out_col[k, 1] = color[src, 1] * color_scale
                out_col[k, 2] = color[src, 2] * color_scale
            if (n_color == 2 or n_color == 4) and not alpha_is_depth:
                out_col[k, 3] = color[src, n_color - 1] * color_scale
            else:
                out_col[k, 3] = 1.0
        else:
            out_col[k, 0] = 1.0
            out_col[k, 1] = 1.0
            out_col[k, 2] = 1.0
            out_col[k, 3] = 1.0
        out_src[k, 0] = node_index
        out_src[k, 1] = p
        out_src[k, 2] = layer[k] if has_layer else 0


def _or_placeholder(a: np.ndarray | None, like: np.ndarray, cols: int) -> np.ndarray:
    """The array, or a one-row stand-in of the same dtype (the kernel ignores it)."""
    if a is not None:
        return a
    return np.zeros((1, cols), like.dtype)


def _run(view: View, want_normals: bool, out: tuple[np.ndarray, ...]) -> None:
    cam = view.camera
    m = np.eye(4) if view.matrix is None else np.asarray(view.matrix, np.float64)
    lin = np.ascontiguousarray(m[:3, :3])
    nm = np.ascontiguousarray(np.linalg.inv(lin).T) if want_normals else np.eye(3)
    cam_arr = np.array([1.0 if cam.orthographic else 0.0, cam.width_px, cam.height_px,
                        *cam.scale, cam.near, cam.far, max(cam.d_max - 1, 1), FOOTPRINT_CAP])
    # PointTexture sources are float32 / int64, SimpleTexture sources uint16: one
    # stand-in dtype per texture kind keeps the kernel at two compiled variants.
    like = view.color if view.color is not None else (
        view.normal if view.normal is not None else (
            view.splat_u if view.splat_u is not None else
            np.zeros(0, np.uint16 if view.image_indexed else np.float32)))
    layer = view.layer if view.layer is not None else np.zeros(1, np.int32)
    pos, col, au, av, nrm, src = out
    _build(view.pixel, view.image_indexed, layer, view.layer is not None, int(view.node_index),
           view.depth, int(view.depth_channel), cam_arr, np.ascontiguousarray(cam.rotation),
           np.ascontiguousarray(cam.position),
           _or_placeholder(view.color, like, 1), view.color is not None, float(view.color_scale),
           bool(view.alpha_is_depth),
           _or_placeholder(view.normal, like, 3), int(view.normal_mode), float(view.normal_scale),
           _or_placeholder(view.splat_u, like, 3), _or_placeholder(view.splat_v, like, 3),
           int(view.splat_mode), float(view.splat_offset), float(view.splat_scale),
           lin, np.ascontiguousarray(m[:3, 3]), nm, want_normals,
           pos, col, au, av, nrm, src)


def build_surfels(views: list[View]) -> Surfels:
    """Turn views into one :class:`Surfels`, allocating the outputs once.

    Normals are kept when every view defines them (as :meth:`Surfels.concatenate`
    does); samples whose own normal is missing (zero-length normal texel) get the
    direction towards the reference camera.

    Examples
    --------
    >>> import numpy as np
    >>> from pyafx.dibr.camera import DepthCamera
    >>> cam = DepthCamera.from_fields(position=(0, 0, 10), orientation=(0, 0, 1, 0),
    ...                               fov=(2, 2), near=1, far=11, orthographic=True,
    ...                               width_px=2, height_px=1, d_max=255)
    >>> depth = np.array([[255], [1]], np.uint16)          # (H·W, 1): near, far
    >>> s = build_surfels([View(cam, np.array([0, 1]), True, depth)])
    >>> s.positions.tolist()
    [[-0.5, 0.0, 9.0], [0.5, 0.0, -1.0]]
    """
    total = sum(len(v) for v in views)
    want_normals = bool(views) and all(v.has_normals for v in views)
    pos = np.empty((total, 3), np.float32)
    col = np.empty((total, 4), np.float32)
    au = np.empty((total, 3), np.float32)
    av = np.empty((total, 3), np.float32)
    nrm = np.empty((total if want_normals else 1, 3), np.float32)
    src = np.empty((total, 3), np.int32)
    start = 0
    for v in views:
        n = len(v)
        if n:
            stop = start + n
            nslice = nrm[start:stop] if want_normals else nrm
            _run(v, want_normals, (pos[start:stop], col[start:stop], au[start:stop],
                                   av[start:stop], nslice, src[start:stop]))
            start = stop
    return Surfels(pos, col, au, av, nrm if want_normals else None, src)


__all__ = ["View", "build_surfels", "FOOTPRINT_CAP", "NORMAL_NONE", "NORMAL_ENCODED",
           "NORMAL_FLOAT", "SPLAT_FOOTPRINT", "SPLAT_RADIUS", "SPLAT_VECTORS"]
