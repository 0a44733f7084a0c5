"""Slow twin of :func:`pyafx.drawables.texture._sample_kernel` (bilinear / trilinear sampling).

Sampling by the book: the level of detail from the larger screen-space footprint
``lod = log2(max(|∂(sW, tH)/∂x|, |∂(sW, tH)/∂y|))`` (clamped to the pyramid),
then a bilinear lookup in the two nearest levels blended by the fraction. Texel
``(i, j)`` has its centre at ``((i + 0.5)/W, (j + 0.5)/H)``; ``repeat`` wraps
texel indices, otherwise coordinates clamp to [0, 1] and indices to the edge.
"""

from __future__ import annotations

import numpy as np

__all__ = ["sample_reference"]


def _texel_index(i: int, n: int, repeat: bool) -> int:
    return i % n if repeat else min(max(i, 0), n - 1)


def _bilinear(level: np.ndarray, s: float, t: float, repeat_s: bool, repeat_t: bool) -> np.ndarray:
    h, w = level.shape[:2]
    x, y = s * w - 0.5, t * h - 0.5
    x0, y0 = int(np.floor(x)), int(np.floor(y))
    ax, ay = x - x0, y - y0
    out = np.zeros(4)
    for dx, wx in ((0, 1 - ax), (1, ax)):
        for dy, wy in ((0, 1 - ay), (1, ay)):
            i = _texel_index(x0 + dx, w, repeat_s)
            j = _texel_index(y0 + dy, h, repeat_t)
            out += wx * wy * level[j, i].astype(np.float64)
    return out


def sample_reference(levels: list[np.ndarray], uv, duv=None, *, repeat_s: bool = True,
                     repeat_t: bool = True, lod_bias: float = 0.0) -> np.ndarray:
    """RGBA at texture coordinates ``uv`` from a mip pyramid, one sample at a time.

    Parameters
    ----------
    levels : list of (H_k, W_k, 4) float32
        The pyramid, level 0 first (:attr:`pyafx.drawables.texture.Texture.levels`).
    uv : (M, 2) float
        ``(s, t)``; non-finite coordinates give transparent black.
    duv : (M, 4) float, optional
        ``(ds/dx, dt/dx, ds/dy, dt/dy)``; without it, level 0 only.

    Returns
    -------
    (M, 4) float64

    Examples
    --------
    >>> import numpy as np
    >>> lv = [np.array([[[0, 0, 0, 1], [1, 1, 1, 1]]], np.float32)]    # 1×2: black, white
    >>> sample_reference(lv, [[0.5, 0.5]], repeat_s=False)[0].tolist()
    [0.5, 0.5, 0.5, 1.0]
    """
    uv = np.asarray(uv, np.float64).reshape(-1, 2)
    out = np.zeros((len(uv), 4))
    h0, w0 = levels[0].shape[:2]
    for m, (s, t) in enumerate(uv):
        if not (np.isfinite(s) and np.isfinite(t)):
            continue
        s = s if repeat_s else min(max(s, 0.0), 1.0)
        t = t if repeat_t else min(max(t, 0.0), 1.0)
        lod = 0.0
        if duv is not None:
            dsdx, dtdx, dsdy, dtdy = np.asarray(duv, np.float64).reshape(-1, 4)[m]
            along_x = np.hypot(dsdx * w0, dtdx * h0)
            along_y = np.hypot(dsdy * w0, dtdy * h0)
            rho = max(along_x, along_y)
            if rho > 1.0 and np.isfinite(rho):
                lod = np.log2(rho) + lod_bias
            lod = min(max(lod, 0.0), len(levels) - 1.0)
        k = int(np.floor(lod))
        frac = lod - k
        out[m] = (1 - frac) * _bilinear(levels[k], s, t, repeat_s, repeat_t)
        if frac > 0 and k + 1 < len(levels):
            out[m] += frac * _bilinear(levels[k + 1], s, t, repeat_s, repeat_t)
    return out
