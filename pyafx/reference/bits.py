"""Plain twin of :func:`pyafx.formats.bifs.bits.unpack_run`: one value at a time."""

from __future__ import annotations

import numpy as np


def unpack_run(data: bytes, start_bit: int, count: int, width: int) -> np.ndarray:
    """``count`` unsigned ``width``-bit values (MSB first) from bit ``start_bit``.

    Examples
    --------
    >>> unpack_run(bytes([0b10110000]), 0, 2, 2).tolist()
    [2, 3]
    """
    out = np.zeros(count, np.uint64)
    big = int.from_bytes(data, "big")
    total = 8 * len(data)
    for i in range(count):
        end = start_bit + (i + 1) * width
        out[i] = (big >> (total - end)) & ((1 << width) - 1) if width else 0
    return out
