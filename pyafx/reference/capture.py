"""Slow, obvious twins of :func:`pyafx.draw.capture.ortho_fragments` and
:func:`pyafx.draw.capture.surface_samples`.

``ortho_fragments``:
For every triangle and every pixel centre: the barycentric coordinates of the
centre in the projected triangle, by solving the 2×2 system; the centre is a hit
when all three are >= 0 (ties on edges shared by two triangles count for both
here, so tests compare hits away from edges, and the total up to shared-edge
duplicates).
"""

from __future__ import annotations

import numpy as np

from pyafx.draw.camera import Camera


def ortho_fragments(positions: np.ndarray, camera: Camera):
    """``(pixel, depth, tri, bary)`` like the fast kernel, in triangle order."""
    p = np.asarray(positions, np.float64).reshape(-1, 3)
    v = camera.view_matrix()
    pc = p @ v[:3, :3].T + v[:3, 3]
    s = camera.px_per_unit
    sx = 0.5 * camera.width_px + s * pc[:, 0]
    sy = 0.5 * camera.height_px - s * pc[:, 1]
    sz = -pc[:, 2]
    W, H = camera.width_px, camera.height_px
    ys, xs = np.mgrid[0:H, 0:W]
    cx, cy = xs.ravel() + 0.5, ys.ravel() + 0.5
    out = ([], [], [], [])
    for t in range(len(p) // 3):
        a, b, c = 3 * t, 3 * t + 1, 3 * t + 2
        m = np.array([[sx[b] - sx[a], sx[c] - sx[a]], [sy[b] - sy[a], sy[c] - sy[a]]])
        if abs(np.linalg.det(m)) < 1e-12:
            continue
        b12 = np.linalg.solve(m, np.stack([cx - sx[a], cy - sy[a]]))
        b0 = 1.0 - b12[0] - b12[1]
        hit = (b0 >= 0) & (b12[0] >= 0) & (b12[1] >= 0)
        idx = np.flatnonzero(hit)
        out[0].append(idx)
        out[1].append(b0[idx] * sz[a] + b12[0, idx] * sz[b] + b12[1, idx] * sz[c])
        out[2].append(np.full(len(idx), t))
        out[3].append(np.stack([b12[0, idx], b12[1, idx]], axis=1))
    if not out[0]:
        return np.zeros(0, np.int64), np.zeros(0), np.zeros(0, np.int64), np.zeros((0, 2))
    return (np.concatenate(out[0]), np.concatenate(out[1]), np.concatenate(out[2]),
            np.concatenate(out[3]))


def surface_samples(positions, normals, tri, bary, camera: Camera, face_camera: bool):
    """``(points, normal, dist)`` of fragments like the fast kernel, in plain numpy."""
    corners = np.asarray(positions, np.float64).reshape(-1, 3, 3)[np.asarray(tri)]
    b = np.asarray(bary, np.float64)
    w = np.stack([1.0 - b[:, 0] - b[:, 1], b[:, 0], b[:, 1]], axis=1)   # (S, 3) corner weights
    points = np.einsum("sk,skc->sc", w, corners)
    if normals is None:
        n = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    else:
        n = np.einsum("sk,skc->sc", w, np.asarray(normals, np.float64).reshape(-1, 3, 3)[tri])
    n = n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-30)
    fwd = camera.rotation @ np.array([0.0, 0.0, -1.0])
    to_point = points - np.asarray(camera.position, np.float64)
    if face_camera:
        view = np.broadcast_to(fwd, n.shape) if camera.orthographic else to_point
        n = np.where((np.sum(n * view, axis=1) > 0)[:, None], -n, n)
    return points, n.astype(np.float32), to_point @ fwd
