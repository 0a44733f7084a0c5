"""VRML97 Fog (§6.19) applied to what is drawn, by distance from the eye.

Node-free. The blend factor is VRML's: LINEAR ``f = (r − d) / r``, EXPONENTIAL
``f = exp(−d / (r − d))`` (0 beyond ``r``), and colour = ``f·C + (1 − f)·fog``.
Applying it after drawing, from the depth buffer, equals per-fragment fog for
everything opaque; the background is not fogged (§6.19: fog affects geometry).
"""

from __future__ import annotations

import numpy as np

from pyafx.draw.camera import Camera


def fog_factor(distance: np.ndarray, visibility_range: float, fog_type: str = "LINEAR") -> np.ndarray:
    """VRML's f (1 = no fog, 0 = all fog) for eye distances.

    Examples
    --------
    >>> fog_factor(np.array([0.0, 5.0, 10.0, 20.0]), 10.0).tolist()
    [1.0, 0.5, 0.0, 0.0]
    >>> round(float(fog_factor(np.array([5.0]), 10.0, "EXPONENTIAL")[0]), 6)   # exp(-1)
    0.367879
    """
    d = np.asarray(distance, np.float64)
    r = float(visibility_range)
    if r <= 0:
        return np.ones_like(d)
    if fog_type.upper() == "EXPONENTIAL":
        with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
            f = np.where(d < r, np.exp(-d / np.maximum(r - d, 1e-30)), 0.0)
    else:
        f = (r - d) / r
    return np.clip(f, 0.0, 1.0)


def apply_fog(color: np.ndarray, depth: np.ndarray, camera: Camera, fog_rgb, visibility_range: float,
              fog_type: str = "LINEAR") -> None:
    """Fog ``color`` ``(H, W, 4)`` in place where ``depth`` ``(H, W)`` (view-axis distance) is finite."""
    hit = np.isfinite(depth)
    if not hit.any() or visibility_range <= 0:
        return
    ys, xs = np.nonzero(hit)
    pts = camera.unproject(xs, ys, depth[hit])
    dist = np.linalg.norm(pts - np.asarray(camera.position, np.float64), axis=1)
    f = fog_factor(dist, visibility_range, fog_type)[:, None]
    c = color[hit]
    c[:, :3] = c[:, :3] * f + np.asarray(fog_rgb, np.float64)[None, :3] * (1 - f)
    color[hit] = c
