"""Plain twins of :func:`pyafx.formats.bifs.bits.unpack_run` (one value at a time) and
:func:`pyafx.formats.bifs.bitwriter.pack_run` (one bit array, then ``packbits``)."""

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


def pack_run(values, width: int, lead: int = 0, lead_bits: int = 0) -> tuple[bytes, int]:
    """``lead_bits`` bits of ``lead`` then each value in ``width`` bits, MSB first:
    ``(bytes, bit count)``, the last byte zero-padded.

    Examples
    --------
    >>> pack_run([2, 3, 4], 4, 1, 4)
    (b'\\x124', 16)
    """
    v = np.asarray(values, np.uint64).reshape(-1, 1)
    shifts = np.arange(width - 1, -1, -1, dtype=np.uint64)
    bits = ((v >> shifts) & np.uint64(1)).astype(np.uint8).reshape(-1)
    head = np.array([(lead >> (lead_bits - 1 - k)) & 1 for k in range(lead_bits)], np.uint8)
    allbits = np.concatenate([head, bits])
    return np.packbits(allbits).tobytes(), len(allbits)
