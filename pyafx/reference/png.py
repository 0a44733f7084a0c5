"""Slow twin of :func:`pyafx.media.png._unfilter`: undo PNG's per-row filters.

PNG (ISO/IEC 15948 §9): every scanline starts with a filter-type byte; byte ``x``
is reconstructed from the raw byte and its neighbours a (left, ``bpp`` bytes back),
b (above) and c (above-left), each 0 outside the image: type 0 None, 1 Sub (+a),
2 Up (+b), 3 Average (+⌊(a+b)/2⌋), 4 Paeth (+ whichever of a, b, c is nearest to
a + b − c, ties in that order), all modulo 256.
"""

from __future__ import annotations

import numpy as np

__all__ = ["unfilter_reference"]


def _paeth(a: int, b: int, c: int) -> int:
    p = a + b - c
    pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
    if pa <= pb and pa <= pc:
        return a
    return b if pb <= pc else c


def unfilter_reference(data, height: int, stride: int, bpp: int) -> np.ndarray:
    """``(height, stride) uint8`` scanlines from the decompressed filtered stream.

    Examples
    --------
    >>> unfilter_reference(bytes([1, 10, 5, 2, 1, 1]), 2, 2, 1).tolist()    # Sub, then Up
    [[10, 15], [11, 16]]
    """
    data = bytes(data)
    out = np.zeros((height, stride), np.uint8)
    for y in range(height):
        row = data[y * (stride + 1): (y + 1) * (stride + 1)]
        ftype, raw = row[0], row[1:]
        for x in range(stride):
            a = int(out[y, x - bpp]) if x >= bpp else 0
            b = int(out[y - 1, x]) if y > 0 else 0
            c = int(out[y - 1, x - bpp]) if y > 0 and x >= bpp else 0
            predictor = {0: 0, 1: a, 2: b, 3: (a + b) // 2}.get(ftype, None)
            if predictor is None:
                predictor = _paeth(a, b, c)
            out[y, x] = (raw[x] + predictor) % 256
    return out
