"""The pure DIBR rules the validator and the decoder share (AFX Amd 1, 4.5.4).

They read only arrays and numbers, so they sit in the scene layer:
:func:`depth_max` (largest depth value of a bit depth), the PointTextureV2
layout (:func:`check_layout`, :func:`split_layout`) and
:func:`depth_value_problem`. :mod:`pyafx.scene.dibr_rules`, :mod:`pyafx.dibr.camera`
and :mod:`pyafx.dibr.point` re-export them under their historical names.

The layered depth layout of PointTextureV2 (4.5.4.4):

``depth`` lists, for each pixel from the lower-left corner (left to right, then
row by row upwards), the number of depths n at that pixel followed by n depth
values; ``len(depth) == W·H + Σn``. This module checks that layout and turns it
into flat per-sample arrays, in one compiled pass, before anything is allocated
at a size the file merely claims.
"""

from __future__ import annotations

import numba
import numpy as np

__all__ = ["DEFAULT_MAX_PIXELS", "LayoutError", "check_layout", "split_layout", "depth_max",
           "depth_value_problem"]

#: Largest width·height accepted unless the caller allows more.
DEFAULT_MAX_PIXELS = 16384 * 16384


def depth_max(bits: int) -> int:
    """Largest depth value of a ``bits``-bit sample: ``2**bits − 1``.

    SimpleTextureV2: the image's bits per sample (8 ⇒ 255, 16 ⇒ 65535).
    PointTextureV2 (AMD1-3): ``bits = depthNbBits + 1``.

    Examples
    --------
    >>> depth_max(8), depth_max(16), depth_max(7 + 1)
    (255, 65535, 255)
    """
    return (1 << int(bits)) - 1


def depth_value_problem(pixel: np.ndarray, layer: np.ndarray, values: np.ndarray, width: int,
                        d_max: int) -> str | None:
    """The first depth value outside 0..d_max, described (None: all are in range).

    Shared by the decoder and :func:`pyafx.scene.validate.check`.

    Examples
    --------
    >>> import numpy as np
    >>> depth_value_problem(np.array([0, 1]), np.array([0, 0]), np.array([5, 300]), 2, 255)
    'depth value 300 (pixel (1, 0), layer 0) exceeds d_max = 2^(depthNbBits+1) - 1 = 255'
    """
    bad = (values > d_max) | (values < 0)
    if not values.size or not bad.any():
        return None
    k = int(np.argmax(bad))
    p, v = int(pixel[k]), int(values[k])
    rule = "is negative" if v < 0 else f"exceeds d_max = 2^(depthNbBits+1) - 1 = {d_max}"
    return f"depth value {v} (pixel ({p % width}, {p // width}), layer {int(layer[k])}) {rule}"


@numba.njit(cache=True)
def _scan(depth: np.ndarray, n_pixels: int) -> tuple[int, int, int]:  # pragma: no cover - numba
    """Walk the count-prefixed array. Returns (status, a, b).

    status 0: ok, a = total number of depth values;
    1: a count is negative (a = pixel, b = position);
    2: the array ends before pixel a's values (b = position of its count);
    3: values left over after the last pixel (a = number left over).
    """
    pos = 0
    total = 0
    n = depth.shape[0]
    for p in range(n_pixels):
        if pos >= n:
            return 2, p, pos
        c = depth[pos]
        if c < 0:
            return 1, p, pos
        if pos + 1 + c > n:
            return 2, p, pos
        total += c
        pos += 1 + c
    if pos != n:
        return 3, n - pos, pos
    return 0, total, 0


@numba.njit(cache=True)
def _split(depth: np.ndarray, n_pixels: int, total: int):  # pragma: no cover - numba
    pixel = np.empty(total, np.int64)
    layer = np.empty(total, np.int32)
    values = np.empty(total, np.int64)
    pos = 0
    k = 0
    for p in range(n_pixels):
        c = depth[pos]
        for j in range(c):
            pixel[k] = p
            layer[k] = j
            values[k] = depth[pos + 1 + j]
            k += 1
        pos += 1 + c
    return pixel, layer, values


class LayoutError(ValueError):
    """The depth array does not match width × height; the message says where."""


def check_layout(depth: np.ndarray, width: int, height: int,
                 max_pixels: int = DEFAULT_MAX_PIXELS) -> int:
    """Validate the count-prefixed layout; return the total number of depth values Σn.

    Raises
    ------
    LayoutError
        With the pixel (column, row from the bottom) and array position at fault.

    Examples
    --------
    >>> import numpy as np
    >>> check_layout(np.array([3, 1, 7, 2, 0, 0, 0], np.int32), 2, 2)
    3
    """
    if width < 1 or height < 1:
        raise LayoutError(f"width and height must be at least 1, got {width}x{height}")
    n_pixels = int(width) * int(height)
    if n_pixels > max_pixels:
        raise LayoutError(f"width x height = {width}x{height} = {n_pixels} pixels exceeds the limit "
                          f"of {max_pixels}")
    d = np.ascontiguousarray(depth, dtype=np.int64)
    status, a, b = _scan(d, n_pixels)
    if status == 1:
        raise LayoutError(f"negative depth count {int(d[b])} for pixel ({a % width}, {a // width}) "
                          f"at depth[{b}]")
    if status == 2:
        have = len(d)
        raise LayoutError(f"depth array ends early: pixel ({a % width}, {a // width}) of "
                          f"{width}x{height} starts at depth[{b}] but the array has {have} values "
                          f"(needs one count per pixel plus that many depths)")
    if status == 3:
        raise LayoutError(f"{a} value(s) left over after the last of {width}x{height} pixels "
                          f"(at depth[{b}])")
    return int(a)


def split_layout(depth: np.ndarray, width: int, height: int,
                 max_pixels: int = DEFAULT_MAX_PIXELS) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Flatten the layout into per-sample arrays (after :func:`check_layout`).

    Returns
    -------
    pixel : (S,) int64
        Pixel index ``row * width + column``, row 0 at the bottom.
    layer : (S,) int32
        The sample's position among its pixel's depths.
    values : (S,) int64
        The depth values.

    Examples
    --------
    >>> import numpy as np
    >>> px, layer, val = split_layout(np.array([2, 5, 6, 0, 1, 9, 0]), 2, 2)
    >>> px.tolist(), layer.tolist(), val.tolist()
    ([0, 0, 2], [0, 1, 0], [5, 6, 9])
    """
    total = check_layout(depth, width, height, max_pixels)
    return _split(np.ascontiguousarray(depth, dtype=np.int64), int(width) * int(height), total)
