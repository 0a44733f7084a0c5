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

import sys

from pyafx.base.numba_cache import njit  # numba itself: on first call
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


@njit(cache=True)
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


@njit(cache=True)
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


def layout_is_valid(depth: np.ndarray, n_pixels: int) -> bool:
    """Whether the count-prefixed walk over ``depth`` (int64) ends exactly at its end after
    ``n_pixels`` counts — :func:`_scan`'s status 0, in numpy, without numba.

    The walk is a chain ``p → p + 1 + depth[p]``; pointer doubling follows it
    ``n_pixels`` steps in ``log2(n_pixels)`` gathers over the whole array, with
    absorbing states for "exactly at the end", "past the end" and "negative count".
    O(n log n) instead of the kernel's O(n), but a command that reads a
    PointTexture without drawing it (``pyafx info``, ``validate``) need not import
    numba for it (half a second, issue 25).

    Examples
    --------
    >>> import numpy as np
    >>> layout_is_valid(np.array([3, 1, 7, 2, 0, 0, 0]), 4), layout_is_valid(np.array([3, 1, 7]), 2)
    (True, False)
    """
    n = depth.shape[0]
    end, over, neg = n, n + 1, n + 2
    nxt = np.arange(1, n + 1, dtype=np.int64) + depth
    nxt = np.where(depth < 0, neg, np.where(nxt > n, over, nxt))
    jump = np.concatenate([nxt, [end, over, neg]])
    step = jump.copy()
    p, k = 0, n_pixels - 1            # follow n_pixels − 1 steps: the last pixel's count
    while k > 0:
        if k & 1:
            p = int(step[p])
        k >>= 1
        if k:
            step = step[step]
    return p < n and int(jump[p]) == end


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
    if "numba" not in sys.modules:        # nothing compiled loaded yet: try without it
        if layout_is_valid(d, n_pixels):
            return len(d) - n_pixels
    status, a, b = _scan(d, n_pixels)     # the compiled walk (and where a bad layout breaks)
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
    d = np.ascontiguousarray(depth, dtype=np.int64)
    n_pixels = int(width) * int(height)
    if "numba" not in sys.modules and n_pixels <= _PY_SPLIT_MAX_PIXELS:
        return _split_numpy(d, n_pixels, total)
    return _split(d, n_pixels, total)


#: Up to this many pixels a process that has not loaded numba splits in numpy: the
#: Python walk over the counts (about 0.1 µs a pixel) is cheaper than importing numba.
_PY_SPLIT_MAX_PIXELS = 1 << 20


def _split_numpy(d: np.ndarray, n_pixels: int, total: int):
    """:func:`_split` for a valid layout without numba: walk the counts in Python
    (one step per pixel on a list), then everything else in whole-array numpy."""
    values = d.tolist()
    cpos = [0] * n_pixels
    pos = 0
    for p in range(n_pixels):
        cpos[p] = pos
        pos += 1 + values[pos]
    cpos = np.asarray(cpos, np.int64)
    counts = d[cpos]
    pixel = np.repeat(np.arange(n_pixels, dtype=np.int64), counts)
    first = np.cumsum(counts) - counts                  # index of each pixel's first sample
    layer = (np.arange(total, dtype=np.int64) - np.repeat(first, counts)).astype(np.int32)
    is_value = np.ones(len(d), np.bool_)
    is_value[cpos] = False
    return pixel, layer, d[is_value]
