"""Triangle, line and point rasterisation into a G-buffer (numba kernels).

The rasteriser knows nothing about materials or textures: it decides, for every
pixel, which primitive is nearest and where on it the pixel centre lies. It
returns a :class:`GBuffer` (primitive id + perspective-correct barycentrics +
depth), from which ``mesh_draw.py`` interpolates any per-corner attribute in
vectorised numpy.

Conventions (shared with ``camera.py`` and the slow twin ``reference/raster.py``):

* pixel ``(x, y)`` has its centre at ``(x + 0.5, y + 0.5)``, y down from the top row;
* screen vertices are snapped to a fixed-point grid of ``1/256`` px
  (:data:`SUBPIXEL_BITS`) so edge functions are exact ``int64`` values and the
  **top-left fill rule** is exact: a pixel centre on an edge shared by two
  triangles belongs to exactly one of them;
* triangles are clipped in camera space against the near plane (and, when a
  vertex projects absurdly far off-screen, against a guard band of
  :data:`GUARD_PX` pixels, which keeps the fixed-point products inside int64);
* depth is the positive distance along the view axis; the z-test is strict
  (``<``), so of two coincident surfaces the first drawn wins, and triangles are
  drawn in input order — the result is deterministic whatever the thread count;
* front faces are counter-clockwise as seen by the viewer (VRML ``ccw TRUE``);
  a ``ccw FALSE`` mesh is the caller's to flip.

Parallelism: triangle set-up runs ``prange`` over triangles (count, prefix sum,
write); rasterisation runs over horizontal bands of rows (``run_ranges``: a serial
kernel over chunks, on numba's threads), each band
visiting its triangles in input order, so no two threads ever touch one pixel.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pyafx.base.numba_cache import njit, prange, run_ranges  # numba itself: on first call

from pyafx.draw.camera import Camera

#: Screen coordinates are snapped to 1/2**SUBPIXEL_BITS of a pixel.
SUBPIXEL_BITS = 8
_SUB = 1 << SUBPIXEL_BITS
_HALF = _SUB // 2
#: Guard band (pixels from the image centre) beyond which triangles are clipped.
GUARD_PX = float(1 << 20)
#: Rows per rasterisation band (the unit of parallel work).
BAND_ROWS = 16


@dataclass
class GBuffer:
    """What the rasteriser knows about every pixel.

    Attributes
    ----------
    prim : (H, W) int32
        Index of the primitive (triangle ``t`` = corners ``3t..3t+2``; line; point)
        that won the pixel, ``-1`` where none did.
    bary : (H, W, 2) float32
        Perspective-correct barycentrics ``(b1, b2)`` of corners 1 and 2 of the
        winning triangle (``b0 = 1 - b1 - b2``); for lines ``b1`` is the parameter
        from the first to the second end point. Undefined where ``prim < 0``.
    depth : (H, W) float32
        ``min(previous depth, this draw's depth)``: the z-buffer after the draw.
    dbary : (H, W, 4) float32 or None
        Screen derivatives ``(db1/dx, db2/dx, db1/dy, db2/dy)`` per pixel (analytic,
        per triangle), for texture level-of-detail. ``None`` unless asked for.
    """

    prim: np.ndarray
    bary: np.ndarray
    depth: np.ndarray
    dbary: np.ndarray | None = None

    @property
    def mask(self) -> np.ndarray:
        """``(H, W) bool``: pixels this draw won."""
        return self.prim >= 0


def camera_params(camera: Camera) -> tuple[np.ndarray, np.ndarray]:
    """The ``(view 4×4 float64, params (6,) float64)`` pair the kernels take.

    ``params = (perspective 1/0, scale_px, cx_px, cy_px, near, far)`` where
    ``scale_px`` is the focal length (perspective) or pixels per unit (orthographic).

    Examples
    --------
    >>> view, p = camera_params(Camera(width_px=64, height_px=32))
    >>> p[2:4].tolist()
    [32.0, 16.0]
    """
    persp = 0.0 if camera.orthographic else 1.0
    scale = camera.px_per_unit if camera.orthographic else camera.focal_px
    params = np.array([persp, scale, 0.5 * camera.width_px, 0.5 * camera.height_px,
                       float(camera.near), float(camera.far)], dtype=np.float64)
    return np.ascontiguousarray(camera.view_matrix(), dtype=np.float64), params


# ---------------------------------------------------------------------------
# Triangle set-up: camera space, clipping, projection, snapping, culling
# ---------------------------------------------------------------------------

@njit(cache=True)
def _plane_value(k: int, X: float, Y: float, D: float, persp: bool, s: float, near: float) -> float:
    # Plane k >= 0 means inside. 0: near; 1..4: guard band on x and y.
    if k == 0:
        return D - near
    g = GUARD_PX
    if persp:
        if k == 1:
            return g * D - s * X
        if k == 2:
            return g * D + s * X
        if k == 3:
            return g * D - s * Y
        return g * D + s * Y
    if k == 1:
        return g - s * X
    if k == 2:
        return g + s * X
    if k == 3:
        return g - s * Y
    return g + s * Y


@njit(cache=True)
def _project(X, Y, D, persp, s, cx, cy):
    # The same operation order as the slow twin, so snapping agrees bit for bit.
    if persp:
        x = cx + (s * X) / D
        y = cy - (s * Y) / D
        z = 1.0 / D
    else:
        x = cx + s * X
        y = cy - s * Y
        z = D
    return x, y, z


@njit(cache=True)
def _snap(v):
    return np.int32(np.floor(v * _SUB + 0.5))


@njit(cache=True, inline="always")
def _emit(x0, y0, x1, y1, x2, y2, z0, z1, z2, cull, W, H, write, j, tid,
          o_tid, o_fx, o_fy, o_z, o_bbox):
    """Test one snapped triangle; write it to slot j if asked. Returns kept."""
    area = (np.int64(x1) - x0) * (np.int64(y2) - y0) - (np.int64(y1) - y0) * (np.int64(x2) - x0)
    if area == 0:
        return False
    # y is down on screen, so a counter-clockwise (front) face has area < 0.
    if cull and area > 0:
        return False
    xmin = np.int64(min(x0, min(x1, x2))); xmax = np.int64(max(x0, max(x1, x2)))
    ymin = np.int64(min(y0, min(y1, y2))); ymax = np.int64(max(y0, max(y1, y2)))
    # Pixel px has its centre at px*SUB + HALF; keep the centres inside the box.
    px0 = -((_HALF - xmin) // _SUB)  # ceil((xmin - HALF) / SUB)
    px1 = (xmax - _HALF) // _SUB
    py0 = -((_HALF - ymin) // _SUB)
    py1 = (ymax - _HALF) // _SUB
    px0 = max(px0, 0); py0 = max(py0, 0)
    px1 = min(px1, W - 1); py1 = min(py1, H - 1)
    if px0 > px1 or py0 > py1:
        return False
    if write:
        o_tid[j] = tid
        o_fx[j, 0] = x0; o_fx[j, 1] = x1; o_fx[j, 2] = x2
        o_fy[j, 0] = y0; o_fy[j, 1] = y1; o_fy[j, 2] = y2
        o_z[j, 0] = z0; o_z[j, 1] = z1; o_z[j, 2] = z2
        o_bbox[j, 0] = px0; o_bbox[j, 1] = px1
        o_bbox[j, 2] = py0; o_bbox[j, 3] = py1
    return True


@njit(cache=True, inline="always")
def _view_rows(view):
    """The view matrix's top three rows as a tuple of scalars: loaded once per
    kernel call, not per triangle (stores into the outputs could alias the matrix
    for all LLVM knows, so it would reload every entry per triangle)."""
    return (view[0, 0], view[0, 1], view[0, 2], view[0, 3], view[1, 0], view[1, 1],
            view[1, 2], view[1, 3], view[2, 0], view[2, 1], view[2, 2], view[2, 3])


@njit(cache=True, inline="always")
def _camera_corners(t, pos, v):
    """Camera-space ``X, Y`` and depth ``D`` of triangle t's corners, and whether all
    are finite (scalars: no allocation on the hot path); ``v`` is :func:`_view_rows`."""
    r = 3 * t
    ax = np.float64(pos[r, 0]); ay = np.float64(pos[r, 1]); az = np.float64(pos[r, 2])
    bx = np.float64(pos[r + 1, 0]); by = np.float64(pos[r + 1, 1]); bz = np.float64(pos[r + 1, 2])
    qx = np.float64(pos[r + 2, 0]); qy = np.float64(pos[r + 2, 1]); qz = np.float64(pos[r + 2, 2])
    if not (np.isfinite(ax + ay + az) and np.isfinite(bx + by + bz) and np.isfinite(qx + qy + qz)):
        return False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    X0 = v[0] * ax + v[1] * ay + v[2] * az + v[3]
    Y0 = v[4] * ax + v[5] * ay + v[6] * az + v[7]
    D0 = -(v[8] * ax + v[9] * ay + v[10] * az + v[11])
    X1 = v[0] * bx + v[1] * by + v[2] * bz + v[3]
    Y1 = v[4] * bx + v[5] * by + v[6] * bz + v[7]
    D1 = -(v[8] * bx + v[9] * by + v[10] * bz + v[11])
    X2 = v[0] * qx + v[1] * qy + v[2] * qz + v[3]
    Y2 = v[4] * qx + v[5] * qy + v[6] * qz + v[7]
    D2 = -(v[8] * qx + v[9] * qy + v[10] * qz + v[11])
    return True, X0, Y0, D0, X1, Y1, D1, X2, Y2, D2


@njit(cache=True, inline="always")
def _setup_one(t, pos, v, persp, s, cx, cy, near, cull, W, H, write, j0,
               o_tid, o_fx, o_fy, o_z, o_bbox, o_cidx):
    """Set up triangle t: 1 if kept (written to slot j0 when ``write``), 0 if dropped,
    ``-need`` (the bit mask of the planes it crosses) if it must be clipped first,
    which :func:`_clip_triangles` does. ``v``: :func:`_view_rows`; ``persp, s, cx, cy,
    near``: the camera parameters (:func:`camera_params`)."""
    ok, X0, Y0, D0, X1, Y1, D1, X2, Y2, D2 = _camera_corners(t, pos, v)
    if not ok:
        return 0
    # Which planes does the triangle cross? All corners outside one plane ⇒ invisible.
    need = 0
    for k in range(5):
        o0 = _plane_value(k, X0, Y0, D0, persp, s, near) < 0.0
        o1 = _plane_value(k, X1, Y1, D1, persp, s, near) < 0.0
        o2 = _plane_value(k, X2, Y2, D2, persp, s, near) < 0.0
        if o0 and o1 and o2:
            return 0
        if o0 or o1 or o2:
            need |= 1 << k
    if need != 0:
        return -need
    x0, y0, z0 = _project(X0, Y0, D0, persp, s, cx, cy)
    x1, y1, z1 = _project(X1, Y1, D1, persp, s, cx, cy)
    x2, y2, z2 = _project(X2, Y2, D2, persp, s, cx, cy)
    kept = _emit(_snap(x0), _snap(y0), _snap(x1), _snap(y1), _snap(x2), _snap(y2),
                 z0, z1, z2, cull, W, H, write, j0, t, o_tid, o_fx, o_fy, o_z, o_bbox)
    if kept and write:
        o_cidx[j0] = -1
    return 1 if kept else 0


@njit(cache=True, parallel=True)
def _setup_kernel(pos, view, params, cull, W, H):
    """The triangles that need no clipping, set up in input order, plus ``cnt`` (per
    triangle: kept, dropped or ``-need``, see :func:`_setup_one`) and the number to
    clip. Two parallel passes: count, then write at the prefix sums.

    A parfor, unlike the other kernels' ``run_ranges``: the same serial loops called
    from Python took 33 % more CPU (47 against 63 ms a frame on one thread, 1M
    triangles: the parfor's body is compiled with ``noalias`` array arguments,
    which numba's jit options do not offer), so this one keeps paying its compile.
    """
    T = pos.shape[0] // 3
    cnt = np.zeros(T, np.int64)
    v = _view_rows(view)
    persp = params[0] > 0.5
    s = params[1]; cx = params[2]; cy = params[3]; near = params[4]
    d_tid = np.empty(1, np.int32); d_i32 = np.empty((1, 3), np.int32)
    d_z = np.empty((1, 3)); d_bb = np.empty((1, 4), np.int32)
    for t in prange(T):
        cnt[t] = _setup_one(t, pos, v, persp, s, cx, cy, near, cull, W, H, False, 0,
                            d_tid, d_i32, d_i32, d_z, d_bb, d_tid)
    off = np.empty(T + 1, np.int64)
    off[0] = 0
    n_clip = 0
    for t in range(T):
        k = cnt[t]
        off[t + 1] = off[t] + max(k, 0)
        if k < 0:
            n_clip += 1
    n = off[T]
    o_tid = np.empty(n, np.int32)
    o_fx = np.empty((n, 3), np.int32)
    o_fy = np.empty((n, 3), np.int32)
    o_z = np.empty((n, 3))
    o_bbox = np.empty((n, 4), np.int32)
    o_cidx = np.empty(n, np.int32)
    for t in prange(T):
        if cnt[t] > 0:
            _setup_one(t, pos, v, persp, s, cx, cy, near, cull, W, H, True, off[t],
                       o_tid, o_fx, o_fy, o_z, o_bbox, o_cidx)
    return o_tid, o_fx, o_fy, o_z, o_bbox, o_cidx, cnt, n_clip


#: A triangle clipped by the near plane and four guard planes has at most 8 corners,
#: i.e. a fan of 6 triangles.
_MAX_FAN = 6


@njit(cache=True)
def _clip_triangles(ids, codes, pos, view, params, cull, W, H):
    """Set up the triangles ``ids`` that cross the planes ``codes`` (see
    :func:`_setup_one`), in order: Sutherland–Hodgman in camera space, each vertex
    carrying its barycentrics with respect to the original corners, so attributes
    stay exact; then a fan per clipped polygon. Returns ``(n, tid, fx, fy, z, bbox,
    B)``, the first ``n`` rows valid, ``B[j]`` the fan triangle j's corners'
    barycentrics.

    A kernel of its own, compiled on first need: few scenes have triangles crossing
    the near plane or the guard band, and inlined into the set-up this path was 9 s
    of every first run's compile (issue 25).
    """
    persp = params[0] > 0.5
    s = params[1]; cx = params[2]; cy = params[3]; near = params[4]
    cap = ids.shape[0] * _MAX_FAN
    o_tid = np.empty(cap, np.int32)
    o_fx = np.empty((cap, 3), np.int32)
    o_fy = np.empty((cap, 3), np.int32)
    o_z = np.empty((cap, 3))
    o_bbox = np.empty((cap, 4), np.int32)
    o_B = np.empty((cap, 3, 3))
    poly = np.zeros((12, 6))
    tmp = np.zeros((12, 6))
    PX = np.empty(12, np.int32)
    PY = np.empty(12, np.int32)
    PZ = np.empty(12)
    v = _view_rows(view)
    j = 0
    for i in range(ids.shape[0]):
        t = ids[i]
        need = codes[i]
        ok, X0, Y0, D0, X1, Y1, D1, X2, Y2, D2 = _camera_corners(t, pos, v)
        for a in range(3):
            for q in range(3):
                poly[a, 3 + q] = 1.0 if q == a else 0.0
        poly[0, 0] = X0; poly[0, 1] = Y0; poly[0, 2] = D0
        poly[1, 0] = X1; poly[1, 1] = Y1; poly[1, 2] = D1
        poly[2, 0] = X2; poly[2, 1] = Y2; poly[2, 2] = D2
        n = 3
        for k in range(5):
            if not (need >> k) & 1:
                continue
            m = 0
            for a in range(n):
                b = (a + 1) % n
                va = _plane_value(k, poly[a, 0], poly[a, 1], poly[a, 2], persp, s, near)
                vb = _plane_value(k, poly[b, 0], poly[b, 1], poly[b, 2], persp, s, near)
                if va >= 0.0:
                    for q in range(6):      # scalar copies: slice assignment costs seconds of compile
                        tmp[m, q] = poly[a, q]
                    m += 1
                if (va >= 0.0) != (vb >= 0.0):
                    u = va / (va - vb)
                    for q in range(6):
                        tmp[m, q] = poly[a, q] + u * (poly[b, q] - poly[a, q])
                    m += 1
            n = m
            for a in range(n):
                for q in range(6):
                    poly[a, q] = tmp[a, q]
            if n < 3:
                break
        if n < 3:
            continue
        for a in range(n):
            x, y, z = _project(poly[a, 0], poly[a, 1], poly[a, 2], persp, s, cx, cy)
            PX[a] = _snap(x); PY[a] = _snap(y); PZ[a] = z
        for f in range(1, n - 1):  # fan (0, f, f+1) keeps the winding
            g = f + 1
            if _emit(PX[0], PY[0], PX[f], PY[f], PX[g], PY[g], PZ[0], PZ[f], PZ[g],
                     cull, W, H, True, j, t, o_tid, o_fx, o_fy, o_z, o_bbox):
                for q in range(3):
                    o_B[j, 0, q] = poly[0, 3 + q]
                    o_B[j, 1, q] = poly[f, 3 + q]
                    o_B[j, 2, q] = poly[g, 3 + q]
                j += 1
    return j, o_tid, o_fx, o_fy, o_z, o_bbox, o_B


def _setup_all(pos: np.ndarray, view: np.ndarray, params: np.ndarray, cull: bool, W: int, H: int):
    """Set up every triangle: ``(tid, fx, fy, z, bbox, cidx, B)`` of the kept ones in
    input order (a clipped triangle's fan in fan order), ``cidx[j]`` the row of ``B``
    of a clipped one, -1 otherwise."""
    o_tid, o_fx, o_fy, o_z, o_bbox, o_cidx, cnt, n_clip = _setup_kernel(pos, view, params, cull, W, H)
    if n_clip == 0:
        return o_tid, o_fx, o_fy, o_z, o_bbox, o_cidx, np.empty((0, 3, 3))
    ids = np.flatnonzero(cnt < 0)
    k, c_tid, c_fx, c_fy, c_z, c_bbox, c_B = _clip_triangles(ids, -cnt[ids], pos, view, params, cull, W, H)
    # merge the two lists, each in input order, by triangle id (no id is in both)
    c_tid = c_tid[:k]
    at_u = np.arange(len(o_tid)) + np.searchsorted(c_tid, o_tid)
    at_c = np.arange(k) + np.searchsorted(o_tid, c_tid)
    merged = []
    for u, c in ((o_tid, c_tid), (o_fx, c_fx), (o_fy, c_fy), (o_z, c_z), (o_bbox, c_bbox)):
        out = np.empty((len(u) + k,) + u.shape[1:], u.dtype)
        out[at_u] = u
        out[at_c] = c[:k]
        merged.append(out)
    cidx = np.full(len(o_tid) + k, -1, np.int32)
    cidx[at_c] = np.arange(k, dtype=np.int32)
    return (*merged, cidx, np.ascontiguousarray(c_B[:k]))


@njit(cache=True)
def _bin(o_bbox, n_bands, band_rows):
    n = o_bbox.shape[0]
    counts = np.zeros(n_bands + 1, np.int64)
    for j in range(n):
        b0 = o_bbox[j, 2] // band_rows
        b1 = o_bbox[j, 3] // band_rows
        for b in range(b0, b1 + 1):
            counts[b + 1] += 1
    for b in range(n_bands):
        counts[b + 1] += counts[b]
    fill = counts[:-1].copy()
    items = np.empty(counts[n_bands], np.int32)
    for j in range(n):
        b0 = o_bbox[j, 2] // band_rows
        b1 = o_bbox[j, 3] // band_rows
        for b in range(b0, b1 + 1):
            items[fill[b]] = j
            fill[b] += 1
    return counts, items


# ---------------------------------------------------------------------------
# Rasterisation of set-up triangles, band by band
# ---------------------------------------------------------------------------

@njit(cache=True, inline="always")
def _top_left(dx, dy):
    # Interior is where the edge function is > 0 (after orienting). In y-down
    # screen space that makes "top" edges point +x and "left" edges point -y;
    # exactly one of an edge and its reverse passes, so shared edges never crack
    # or double-cover.
    return dy < 0 or (dy == 0 and dx > 0)


@njit(cache=True, inline="always")
def _raster_tri(j, row0, row1, o_tid, o_fx, o_fy, o_z, o_bbox, o_cidx, o_B,
                persp, far, zbuf, prim, bary, dbary, want_d):
    X = o_fx[j]; Y = o_fy[j]
    x0 = np.int64(X[0]); y0 = np.int64(Y[0])
    x1 = np.int64(X[1]); y1 = np.int64(Y[1])
    x2 = np.int64(X[2]); y2 = np.int64(Y[2])
    area = (x1 - x0) * (y2 - y0) - (y1 - y0) * (x2 - x0)
    sgn = np.int64(1) if area > 0 else np.int64(-1)
    inv_area = 1.0 / np.float64(area * sgn)
    # Edge k is opposite corner k: (1→2), (2→0), (0→1); oriented so inside > 0.
    ax0 = x1; ay0 = y1; dx0 = (x2 - x1) * sgn; dy0 = (y2 - y1) * sgn
    ax1 = x2; ay1 = y2; dx1 = (x0 - x2) * sgn; dy1 = (y0 - y2) * sgn
    ax2 = x0; ay2 = y0; dx2 = (x1 - x0) * sgn; dy2 = (y1 - y0) * sgn
    b0 = np.int64(1) if _top_left(dx0, dy0) else np.int64(0)
    b1 = np.int64(1) if _top_left(dx1, dy1) else np.int64(0)
    b2 = np.int64(1) if _top_left(dx2, dy2) else np.int64(0)
    px0 = o_bbox[j, 0]; px1 = o_bbox[j, 1]
    py0 = max(o_bbox[j, 2], row0); py1 = min(o_bbox[j, 3], row1 - 1)
    z0 = o_z[j, 0]; z1 = o_z[j, 1]; z2 = o_z[j, 2]
    c = o_cidx[j]
    # Corner weights c_kq = z_k * B_kq (perspective) or B_kq (orthographic),
    # for q = 1, 2; the bary numerators are sum_k lambda_k c_kq.
    if c >= 0:
        B01 = o_B[c, 0, 1]; B02 = o_B[c, 0, 2]
        B11 = o_B[c, 1, 1]; B12 = o_B[c, 1, 2]
        B21 = o_B[c, 2, 1]; B22 = o_B[c, 2, 2]
    else:
        B01 = 0.0; B02 = 0.0; B11 = 1.0; B12 = 0.0; B21 = 0.0; B22 = 1.0
    if persp:
        w0 = z0; w1 = z1; w2 = z2
    else:
        w0 = 1.0; w1 = 1.0; w2 = 1.0
    c01 = w0 * B01; c02 = w0 * B02
    c11 = w1 * B11; c12 = w1 * B12
    c21 = w2 * B21; c22 = w2 * B22
    tid = o_tid[j]
    step0 = -dy0 * _SUB; step1 = -dy1 * _SUB; step2 = -dy2 * _SUB
    for py in range(py0, py1 + 1):
        cyf = np.int64(py) * _SUB + _HALF
        cxf = np.int64(px0) * _SUB + _HALF
        e0 = dx0 * (cyf - ay0) - dy0 * (cxf - ax0)
        e1 = dx1 * (cyf - ay1) - dy1 * (cxf - ax1)
        e2 = dx2 * (cyf - ay2) - dy2 * (cxf - ax2)
        for px in range(px0, px1 + 1):
            if e0 + b0 > 0 and e1 + b1 > 0 and e2 + b2 > 0:
                l0 = e0 * inv_area
                l1 = e1 * inv_area
                l2 = e2 * inv_area
                q = l0 * w0 + l1 * w1 + l2 * w2
                if persp:
                    d = 1.0 / q
                else:
                    d = l0 * z0 + l1 * z1 + l2 * z2
                d32 = np.float32(d)
                if d32 < zbuf[py, px] and d <= far:
                    zbuf[py, px] = d32
                    prim[py, px] = tid
                    n1 = l0 * c01 + l1 * c11 + l2 * c21
                    n2 = l0 * c02 + l1 * c12 + l2 * c22
                    bary[py, px, 0] = n1 / q
                    bary[py, px, 1] = n2 / q
                    if want_d:
                        # d(lambda_k)/dx = -dy_k*SUB/area, d/dy = dx_k*SUB/area
                        gx0 = -dy0 * _SUB * inv_area; gy0 = dx0 * _SUB * inv_area
                        gx1 = -dy1 * _SUB * inv_area; gy1 = dx1 * _SUB * inv_area
                        gx2 = -dy2 * _SUB * inv_area; gy2 = dx2 * _SUB * inv_area
                        qx = gx0 * w0 + gx1 * w1 + gx2 * w2
                        qy = gy0 * w0 + gy1 * w1 + gy2 * w2
                        n1x = gx0 * c01 + gx1 * c11 + gx2 * c21
                        n2x = gx0 * c02 + gx1 * c12 + gx2 * c22
                        n1y = gy0 * c01 + gy1 * c11 + gy2 * c21
                        n2y = gy0 * c02 + gy1 * c12 + gy2 * c22
                        q2 = q * q
                        dbary[py, px, 0] = (n1x * q - n1 * qx) / q2
                        dbary[py, px, 1] = (n2x * q - n2 * qx) / q2
                        dbary[py, px, 2] = (n1y * q - n1 * qy) / q2
                        dbary[py, px, 3] = (n2y * q - n2 * qy) / q2
            e0 += step0
            e1 += step1
            e2 += step2


def _raster_all(order, counts, items, band_rows, o_tid, o_fx, o_fy, o_z, o_bbox, o_cidx, o_B,
                persp, far, zbuf, prim, bary, dbary, want_d):
    """Rasterise the bands ``order`` lists, in parallel (``run_ranges``): each band
    visits its triangles in input order and owns its rows."""
    run_ranges(_raster_bands, len(order), order, counts, items, band_rows, o_tid, o_fx, o_fy,
               o_z, o_bbox, o_cidx, o_B, bool(persp), float(far), zbuf, prim, bary, dbary,
               bool(want_d))


@njit(cache=True, nogil=True, error_model="numpy")
def _raster_bands(lo, hi, order, counts, items, band_rows, o_tid, o_fx, o_fy, o_z, o_bbox,
                  o_cidx, o_B, persp, far, zbuf, prim, bary, dbary, want_d):
    """Bands ``order[lo:hi]`` of :func:`_raster_all`, serially."""
    H = zbuf.shape[0]
    for i in range(np.uint64(lo), np.uint64(hi)):   # unsigned: no wrap-around tests
        b = order[i]
        row0 = b * band_rows
        row1 = min(H, row0 + band_rows)
        for k in range(counts[b], counts[b + 1]):
            _raster_tri(items[k], row0, row1, o_tid, o_fx, o_fy, o_z, o_bbox, o_cidx, o_B,
                        persp, far, zbuf, prim, bary, dbary, want_d)


def _band_order(n_bands: int) -> np.ndarray:
    # run_ranges hands out contiguous chunks of this order; interleaving the bands gives
    # every thread a share of the top, middle and bottom of the image.
    import numba  # already imported by the kernels this runs with

    k = max(1, numba.get_num_threads())
    return np.concatenate([np.arange(r, n_bands, k) for r in range(k)]).astype(np.int64)


def rasterize_triangles(positions: np.ndarray, camera: Camera, depth: np.ndarray | None = None,
                        *, cull_back: bool = False, derivatives: bool = False) -> GBuffer:
    """Rasterise triangles (3 rows of ``positions`` each) into a :class:`GBuffer`.

    Parameters
    ----------
    positions : (T*3, 3) float32
        World-space corners; triangle ``t`` is rows ``3t, 3t+1, 3t+2``,
        counter-clockwise seen from the front. Triangles with a NaN/inf corner,
        zero screen area, or no pixel centre inside are skipped.
    camera : Camera
    depth : (H, W) float32, optional
        The z-buffer to test against (e.g. ``fb.depth``). It is **not** modified;
        the result's ``depth`` is an updated copy. Default: empty (inf).
    cull_back : bool
        Drop back faces (VRML ``solid TRUE``).
    derivatives : bool
        Also return ``dbary`` (screen derivatives of the barycentrics).

    Returns
    -------
    GBuffer

    Examples
    --------
    >>> import numpy as np
    >>> from pyafx.draw.camera import Camera
    >>> tri = np.array([[-1, -1, 0], [1, -1, 0], [0, 1, 0]], np.float32)
    >>> g = rasterize_triangles(tri, Camera(position=(0, 0, 5), width_px=16, height_px=16))
    >>> int(g.prim[8, 8]), round(float(g.depth[8, 8]), 3)
    (0, 5.0)
    """
    W, H = int(camera.width_px), int(camera.height_px)
    pos = np.ascontiguousarray(positions, dtype=np.float32).reshape(-1, 3)
    if len(pos) % 3:
        raise ValueError("positions must have 3 rows per triangle")
    view, params = camera_params(camera)
    zbuf = (np.full((H, W), np.inf, np.float32) if depth is None
            else np.array(depth, dtype=np.float32, copy=True, order="C"))
    if zbuf.shape != (H, W):
        raise ValueError(f"depth buffer is {zbuf.shape}, camera is {(H, W)}")
    prim = np.full((H, W), -1, np.int32)
    bary = np.zeros((H, W, 2), np.float32)
    dbary = np.zeros((H, W, 4) if derivatives else (1, 1, 4), np.float32)
    if len(pos):
        setup = _setup_all(pos, view, params, bool(cull_back), W, H)
        n_bands = (H + BAND_ROWS - 1) // BAND_ROWS
        counts, items = _bin(setup[4], n_bands, BAND_ROWS)
        _raster_all(_band_order(n_bands), counts, items, BAND_ROWS, *setup,
                    params[0] > 0.5, params[5], zbuf, prim, bary, dbary, bool(derivatives))
    return GBuffer(prim, bary, zbuf, dbary if derivatives else None)


# ---------------------------------------------------------------------------
# Lines and points (1 px wide, depth-tested; not a hot path, serial)
# ---------------------------------------------------------------------------

@njit(cache=True)
def _raster_lines(pos, view, params, W, H, zbuf, prim, bary):
    persp = params[0] > 0.5
    s = params[1]; cx = params[2]; cy = params[3]; near = params[4]; far = params[5]
    L = pos.shape[0] // 2
    for i in range(L):
        P = np.empty((2, 3))
        ok = True
        for k in range(2):
            px = np.float64(pos[2 * i + k, 0]); py = np.float64(pos[2 * i + k, 1])
            pz = np.float64(pos[2 * i + k, 2])
            if not (np.isfinite(px) and np.isfinite(py) and np.isfinite(pz)):
                ok = False
            P[k, 0] = view[0, 0] * px + view[0, 1] * py + view[0, 2] * pz + view[0, 3]
            P[k, 1] = view[1, 0] * px + view[1, 1] * py + view[1, 2] * pz + view[1, 3]
            P[k, 2] = -(view[2, 0] * px + view[2, 1] * py + view[2, 2] * pz + view[2, 3])
        if not ok:
            continue
        # Clip the segment's parameter range against the near plane.
        ta = 0.0; tb = 1.0
        da = P[0, 2] - near; db = P[1, 2] - near
        if da < 0 and db < 0:
            continue
        if da < 0:
            ta = da / (da - db)
        elif db < 0:
            tb = da / (da - db)
        A = P[0] + ta * (P[1] - P[0])
        Bp = P[0] + tb * (P[1] - P[0])
        xa, ya, za = _project(A[0], A[1], A[2], persp, s, cx, cy)
        xb, yb, zb = _project(Bp[0], Bp[1], Bp[2], persp, s, cx, cy)
        # Keep the walk bounded: clamp a far-off end point onto the guard band.
        lim = GUARD_PX
        if abs(xa) > lim or abs(ya) > lim or abs(xb) > lim or abs(yb) > lim:
            continue
        n = int(max(abs(xb - xa), abs(yb - ya))) + 1
        for k in range(n + 1):
            u = (k + 0.5) / (n + 1)  # screen-space parameter
            x = xa + u * (xb - xa)
            y = ya + u * (yb - ya)
            ix = int(np.floor(x)); iy = int(np.floor(y))
            if ix < 0 or iy < 0 or ix >= W or iy >= H:
                continue
            if persp:
                q = za + u * (zb - za)  # 1/depth is affine in screen space
                d = 1.0 / q
                v = u * zb / q  # perspective-correct parameter in [0, 1] of A→B
            else:
                d = za + u * (zb - za)
                v = u
            if d > far:
                continue
            d32 = np.float32(d)
            if d32 < zbuf[iy, ix]:
                zbuf[iy, ix] = d32
                prim[iy, ix] = i
                bary[iy, ix, 0] = ta + v * (tb - ta)
                bary[iy, ix, 1] = 0.0


@njit(cache=True)
def _raster_points(pos, view, params, W, H, zbuf, prim):
    persp = params[0] > 0.5
    s = params[1]; cx = params[2]; cy = params[3]; near = params[4]; far = params[5]
    for i in range(pos.shape[0]):
        px = np.float64(pos[i, 0]); py = np.float64(pos[i, 1]); pz = np.float64(pos[i, 2])
        if not (np.isfinite(px) and np.isfinite(py) and np.isfinite(pz)):
            continue
        X = view[0, 0] * px + view[0, 1] * py + view[0, 2] * pz + view[0, 3]
        Y = view[1, 0] * px + view[1, 1] * py + view[1, 2] * pz + view[1, 3]
        D = -(view[2, 0] * px + view[2, 1] * py + view[2, 2] * pz + view[2, 3])
        if D < near or D > far:
            continue
        x, y, _ = _project(X, Y, D, persp, s, cx, cy)
        if not (abs(x) < GUARD_PX and abs(y) < GUARD_PX):
            continue
        ix = int(np.floor(x)); iy = int(np.floor(y))
        if ix < 0 or iy < 0 or ix >= W or iy >= H:
            continue
        d32 = np.float32(D)
        if d32 < zbuf[iy, ix]:
            zbuf[iy, ix] = d32
            prim[iy, ix] = i


def _buffers(camera: Camera, depth):
    W, H = int(camera.width_px), int(camera.height_px)
    zbuf = (np.full((H, W), np.inf, np.float32) if depth is None
            else np.array(depth, dtype=np.float32, copy=True, order="C"))
    return W, H, zbuf, np.full((H, W), -1, np.int32), np.zeros((H, W, 2), np.float32)


def rasterize_lines(positions: np.ndarray, camera: Camera, depth: np.ndarray | None = None) -> GBuffer:
    """Rasterise 1-px line segments (IndexedLineSet) with a depth test.

    Parameters
    ----------
    positions : (L*2, 3) float32
        Segment ``i`` runs from row ``2i`` to row ``2i+1`` (world space).
    camera : Camera
    depth : (H, W) float32, optional
        z-buffer to test against (not modified; the result holds the updated copy).

    Returns
    -------
    GBuffer
        ``prim`` = segment index, ``bary[..., 0]`` = perspective-correct parameter
        along the segment (0 at the first end point).

    Examples
    --------
    >>> import numpy as np
    >>> seg = np.array([[-1, 0, 0], [1, 0, 0]], np.float32)
    >>> g = rasterize_lines(seg, Camera(position=(0, 0, 5), width_px=16, height_px=16))
    >>> bool((g.prim[8] == 0).any())
    True
    """
    W, H, zbuf, prim, bary = _buffers(camera, depth)
    pos = np.ascontiguousarray(positions, dtype=np.float32).reshape(-1, 3)
    view, params = camera_params(camera)
    if len(pos) >= 2:
        _raster_lines(pos, view, params, W, H, zbuf, prim, bary)
    return GBuffer(prim, bary, zbuf)


def rasterize_points(positions: np.ndarray, camera: Camera, depth: np.ndarray | None = None) -> GBuffer:
    """Rasterise 1-px points (PointSet) with a depth test.

    Parameters
    ----------
    positions : (N, 3) float32
        World-space points.
    camera : Camera
    depth : (H, W) float32, optional

    Returns
    -------
    GBuffer
        ``prim`` = point index.

    Examples
    --------
    >>> g = rasterize_points([[0.0, 0.0, 0.0]], Camera(position=(0, 0, 5), width_px=16, height_px=16))
    >>> int(g.prim[8, 8])
    0
    """
    W, H, zbuf, prim, bary = _buffers(camera, depth)
    pos = np.ascontiguousarray(positions, dtype=np.float32).reshape(-1, 3)
    view, params = camera_params(camera)
    if len(pos):
        _raster_points(pos, view, params, W, H, zbuf, prim)
    return GBuffer(prim, bary, zbuf)


def downsample_box(image: np.ndarray, factor: int) -> np.ndarray:
    """Box-filter an image rendered ``factor`` times larger (supersampling).

    Parameters
    ----------
    image : (H*factor, W*factor, C) or (H*factor, W*factor) float array
    factor : int
        Supersampling factor per axis (1 returns the input).

    Returns
    -------
    (H, W, C) or (H, W) float32

    Notes
    -----
    Colours should be straight RGBA composited over an opaque background, or
    premultiplied, before averaging; this helper averages whatever it is given.

    Examples
    --------
    >>> import numpy as np
    >>> downsample_box(np.arange(16.0).reshape(4, 4), 2).tolist()
    [[2.5, 4.5], [10.5, 12.5]]
    """
    f = int(factor)
    if f < 1:
        raise ValueError("factor must be >= 1")
    img = np.asarray(image, dtype=np.float32)
    if f == 1:
        return img.copy()
    H, W = img.shape[0] // f, img.shape[1] // f
    img = img[:H * f, :W * f]
    shp = (H, f, W, f) + img.shape[2:]
    return img.reshape(shp).mean(axis=(1, 3), dtype=np.float64).astype(np.float32)
