"""Slow twins of :mod:`pyafx.draw.mesh_draw`'s ``_interp_kernel`` and
``_interp_deriv_kernel``: a per-corner attribute at pixels, and its screen derivatives.

Pixel ``m`` lies in triangle ``tri[m]`` with barycentric weights ``(1 − b1 − b2, b1, b2)``
of its corners ``3·tri[m] + (0, 1, 2)``; the attribute there is the weighted sum of
the corners' values, and its derivative along x (or y) is the same sum taken with
the derivatives of the weights (``∂b0 = −∂b1 − ∂b2``).
"""

from __future__ import annotations

import numpy as np

__all__ = ["interpolate_reference", "interpolate_derivatives_reference"]


def interpolate_reference(attr: np.ndarray, tri: np.ndarray, bary: np.ndarray) -> np.ndarray:
    """``(M, C)``: the attribute at each pixel, one matrix product per pixel.

    Parameters
    ----------
    attr : (T*3, C) float
        Per-corner values, three rows per triangle.
    tri : (M,) int
        The triangle of each pixel.
    bary : (M, 2) float
        Its barycentric ``(b1, b2)``.

    Examples
    --------
    >>> import numpy as np
    >>> attr = np.array([[0.0], [10.0], [20.0]])
    >>> interpolate_reference(attr, np.array([0]), np.array([[0.25, 0.5]])).tolist()
    [[12.5]]
    """
    out = np.zeros((len(tri), attr.shape[1]))
    for m, (t, (b1, b2)) in enumerate(zip(tri, bary)):
        weights = np.array([1.0 - b1 - b2, b1, b2])
        out[m] = weights @ attr[3 * int(t): 3 * int(t) + 3].astype(np.float64)
    return out


def interpolate_derivatives_reference(attr: np.ndarray, tri: np.ndarray, dbary: np.ndarray) -> np.ndarray:
    """``(M, 2C)``: ``[∂a/∂x | ∂a/∂y]`` from ``dbary = (∂b1/∂x, ∂b2/∂x, ∂b1/∂y, ∂b2/∂y)``.

    Examples
    --------
    >>> import numpy as np
    >>> attr = np.array([[0.0], [10.0], [20.0]])
    >>> interpolate_derivatives_reference(attr, np.array([0]), np.array([[0.1, 0.0, 0.0, 0.2]])).tolist()
    [[1.0, 4.0]]
    """
    C = attr.shape[1]
    out = np.zeros((len(tri), 2 * C))
    for m, (t, (b1x, b2x, b1y, b2y)) in enumerate(zip(tri, dbary)):
        corners = attr[3 * int(t): 3 * int(t) + 3].astype(np.float64)
        out[m, :C] = np.array([-b1x - b2x, b1x, b2x]) @ corners
        out[m, C:] = np.array([-b1y - b2y, b1y, b2y]) @ corners
    return out
