"""Slow, obvious twin of ``render/raster.py`` (triangles only).

Plain Python per triangle, numpy per pixel: transform, clip against the near
plane and the guard band (Sutherland–Hodgman), project, snap to 1/256 px, then
evaluate the three edge functions over the bounding box with the top-left rule.
It must agree with the fast kernel exactly on coverage and to ~1e-7 on the
barycentrics; tests compare the two on small images.
"""

from __future__ import annotations

import numpy as np

from pyafx.draw.camera import Camera

SUB = 256
GUARD_PX = float(1 << 20)


def _planes(persp: bool, s: float, near: float):
    """Inside tests ``f(X, Y, D) >= 0``: near plane, then the 4 guard planes."""
    g = GUARD_PX
    if persp:
        return [lambda X, Y, D: D - near,
                lambda X, Y, D: g * D - s * X, lambda X, Y, D: g * D + s * X,
                lambda X, Y, D: g * D - s * Y, lambda X, Y, D: g * D + s * Y]
    return [lambda X, Y, D: D - near,
            lambda X, Y, D: g - s * X, lambda X, Y, D: g + s * X,
            lambda X, Y, D: g - s * Y, lambda X, Y, D: g + s * Y]


def _clip(poly: list, plane) -> list:
    """One Sutherland–Hodgman pass; vertices are [X, Y, D, b0, b1, b2] lists."""
    out = []
    for a in range(len(poly)):
        A, B = poly[a], poly[(a + 1) % len(poly)]
        va, vb = plane(A[0], A[1], A[2]), plane(B[0], B[1], B[2])
        if va >= 0.0:
            out.append(A)
        if (va >= 0.0) != (vb >= 0.0):
            u = va / (va - vb)
            out.append([A[q] + u * (B[q] - A[q]) for q in range(6)])
    return out


def rasterize_triangles_ref(positions, camera: Camera, depth=None, *, cull_back: bool = False):
    """Reference rasteriser: returns ``(prim, bary, depth)`` like ``rasterize_triangles``.

    Examples
    --------
    >>> import numpy as np
    >>> tri = np.array([[-1, -1, 0], [1, -1, 0], [0, 1, 0]], np.float32)
    >>> prim, bary, z = rasterize_triangles_ref(tri, Camera(position=(0, 0, 5), width_px=16, height_px=16))
    >>> int(prim[8, 8])
    0
    """
    W, H = camera.width_px, camera.height_px
    pos = np.asarray(positions, np.float32).reshape(-1, 3)
    persp = not camera.orthographic
    s = camera.focal_px if persp else camera.px_per_unit
    cx, cy = 0.5 * W, 0.5 * H
    near, far = float(camera.near), float(camera.far)
    m = camera.view_matrix()
    zbuf = np.full((H, W), np.inf, np.float32) if depth is None else np.array(depth, np.float32)
    prim = np.full((H, W), -1, np.int32)
    bary = np.zeros((H, W, 2), np.float32)
    planes = _planes(persp, s, near)
    for t in range(len(pos) // 3):
        P = pos[3 * t:3 * t + 3].astype(np.float64)
        if not np.all(np.isfinite(P)):
            continue
        poly = []
        for k in range(3):
            px, py, pz = P[k]
            X = m[0, 0] * px + m[0, 1] * py + m[0, 2] * pz + m[0, 3]
            Y = m[1, 0] * px + m[1, 1] * py + m[1, 2] * pz + m[1, 3]
            D = -(m[2, 0] * px + m[2, 1] * py + m[2, 2] * pz + m[2, 3])
            poly.append([X, Y, D] + [1.0 if q == k else 0.0 for q in range(3)])
        for plane in planes:
            if any(plane(v[0], v[1], v[2]) < 0.0 for v in poly):
                poly = _clip(poly, plane)
            if len(poly) < 3:
                break
        if len(poly) < 3:
            continue
        scr = []
        for X, Y, D, *b in poly:
            if persp:
                x, y, z = cx + (s * X) / D, cy - (s * Y) / D, 1.0 / D
            else:
                x, y, z = cx + s * X, cy - s * Y, D
            scr.append((int(np.floor(x * SUB + 0.5)), int(np.floor(y * SUB + 0.5)), z, b))
        for f in range(1, len(scr) - 1):
            _draw(scr[0], scr[f], scr[f + 1], t, persp, far, cull_back, zbuf, prim, bary)
    return prim, bary, zbuf


def _draw(A, B, C, t, persp, far, cull_back, zbuf, prim, bary):
    H, W = zbuf.shape
    (x0, y0, z0, B0), (x1, y1, z1, B1), (x2, y2, z2, B2) = A, B, C
    area = (x1 - x0) * (y2 - y0) - (y1 - y0) * (x2 - x0)
    if area == 0 or (cull_back and area > 0):  # y down: front faces have area < 0
        return
    sg = 1 if area > 0 else -1
    xs = np.arange(max(0, -((SUB // 2 - min(x0, x1, x2)) // SUB)), min(W - 1, (max(x0, x1, x2) - SUB // 2) // SUB) + 1)
    ys = np.arange(max(0, -((SUB // 2 - min(y0, y1, y2)) // SUB)), min(H - 1, (max(y0, y1, y2) - SUB // 2) // SUB) + 1)
    if len(xs) == 0 or len(ys) == 0:
        return
    PX = (xs[None, :].astype(np.int64) * SUB + SUB // 2)
    PY = (ys[:, None].astype(np.int64) * SUB + SUB // 2)
    inside = np.ones((len(ys), len(xs)), bool)
    lam = []
    # corner k's weight is the edge function of the opposite edge
    for (ax, ay), (bx, by) in (((x1, y1), (x2, y2)), ((x2, y2), (x0, y0)), ((x0, y0), (x1, y1))):
        dx, dy = (bx - ax) * sg, (by - ay) * sg
        e = dx * (PY - ay) - dy * (PX - ax)
        top_left = dy < 0 or (dy == 0 and dx > 0)
        inside &= (e >= 0) if top_left else (e > 0)
        lam.append(e * (1.0 / (area * sg)))
    l0, l1, l2 = lam
    w = (z0, z1, z2) if persp else (1.0, 1.0, 1.0)
    q = l0 * w[0] + l1 * w[1] + l2 * w[2]
    d = 1.0 / q if persp else l0 * z0 + l1 * z1 + l2 * z2
    n1 = l0 * (w[0] * B0[1]) + l1 * (w[1] * B1[1]) + l2 * (w[2] * B2[1])
    n2 = l0 * (w[0] * B0[2]) + l1 * (w[1] * B1[2]) + l2 * (w[2] * B2[2])
    yy, xx = np.nonzero(inside)
    for i, j in zip(yy, xx):  # in order: strict z-test, first drawn wins ties
        gy, gx = ys[i], xs[j]
        d32 = np.float32(d[i, j])
        if d32 < zbuf[gy, gx] and d[i, j] <= far:
            zbuf[gy, gx] = d32
            prim[gy, gx] = t
            bary[gy, gx] = (n1[i, j] / q[i, j], n2[i, j] / q[i, j])
