"""Slow twins of :mod:`pyafx.scene.dibr_rules`' ``_scan`` and ``_split``: the
PointTextureV2 count-prefixed depth layout (AFX Amd 1, 4.5.4.4), read as written.

For each pixel in order: a count n, then n depth values.
"""

from __future__ import annotations

import numpy as np

__all__ = ["scan_reference", "split_reference"]


def scan_reference(depth, n_pixels: int) -> tuple[int, int, int]:
    """``(status, a, b)`` exactly as the kernel reports them.

    status 0: fine, ``a`` = number of depth values; 1: pixel ``a``'s count (at
    position ``b``) is negative; 2: the array ends inside pixel ``a`` (its count at
    ``b``); 3: ``a`` values are left over after the last pixel (from position ``b``).

    Examples
    --------
    >>> scan_reference([2, 5, 6, 0, 1, 9, 0], 4), scan_reference([2, 5], 1), scan_reference([0, 0, 7], 2)
    ((0, 3, 0), (2, 0, 0), (3, 1, 2))
    """
    depth = [int(v) for v in depth]
    pos = total = 0
    for p in range(n_pixels):
        if pos >= len(depth):
            return 2, p, pos
        count = depth[pos]
        if count < 0:
            return 1, p, pos
        if pos + 1 + count > len(depth):
            return 2, p, pos
        total += count
        pos += 1 + count
    if pos != len(depth):
        return 3, len(depth) - pos, pos
    return 0, total, 0


def split_reference(depth, n_pixels: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(pixel, layer, value)`` of every depth value, for a layout that scans fine.

    Examples
    --------
    >>> [a.tolist() for a in split_reference([2, 5, 6, 0, 1, 9, 0], 4)]
    [[0, 0, 2], [0, 1, 0], [5, 6, 9]]
    """
    depth = [int(v) for v in depth]
    pixel, layer, value = [], [], []
    pos = 0
    for p in range(n_pixels):
        count = depth[pos]
        values = depth[pos + 1: pos + 1 + count]
        pixel += [p] * count
        layer += list(range(count))
        value += values
        pos += 1 + count
    return np.array(pixel, np.int64), np.array(layer, np.int32), np.array(value, np.int64)
