"""MSB-first bit reading for BIFS and descriptor payloads.

:class:`BitReader` reads single fields (a Python call each) and whole runs of
fixed-width values (:meth:`BitReader.run`, one numba kernel over the run), which is
how coordinate, colour and depth arrays are decoded. Every read is checked against
the end of the payload first; an error names the payload and the bit offset.

Examples
--------
>>> r = BitReader(bytes([0b10110011, 0xFF]), "demo")
>>> r.read(1), r.read(3), r.pos
(1, 3, 4)
>>> r.run(3, 4).tolist()
[3, 15, 15]
"""

from __future__ import annotations

import struct

import numpy as np
from pyafx.base.numba_cache import njit, numba_loaded  # numba itself: on first call

from pyafx.base.errors import FormatError


@njit(cache=True)
def _unpack_run(buf, start_bit, count, width):  # pragma: no cover - compiled
    out = np.empty(count, np.uint64)
    mask = (np.uint64(1) << np.uint64(width)) - np.uint64(1)
    for i in range(count):
        begin = start_bit + i * width
        end = begin + width
        first = begin >> 3
        last = (end - 1) >> 3
        acc = np.uint64(0)
        for b in range(first, last + 1):
            acc = (acc << np.uint64(8)) | np.uint64(buf[b])
        acc >>= np.uint64((last + 1) * 8 - end)
        out[i] = acc & mask
    return out


def unpack_run(data, start_bit: int, count: int, width: int) -> np.ndarray:
    """``count`` unsigned ``width``-bit values (1 ≤ width ≤ 57) starting at ``start_bit``.

    The caller has checked that the run lies inside ``data``. Byte-aligned runs of
    8/16/32-bit values are a plain big-endian view; others go through the kernel.
    Plain twin: :func:`pyafx.reference.bits.unpack_run`.

    Examples
    --------
    >>> unpack_run(bytes([0x12, 0x34]), 4, 3, 4).tolist()
    [2, 3, 4]
    """
    if count == 0:
        return np.zeros(0, np.uint64)
    if start_bit % 8 == 0 and width in (8, 16, 32):
        dt = {8: ">u1", 16: ">u2", 32: ">u4"}[width]
        return np.frombuffer(data, dt, count, start_bit // 8).astype(np.uint64)
    buf = np.frombuffer(data, np.uint8)
    if count * width <= SMALL_RUN_BITS and not numba_loaded():
        return _unpack_run_numpy(buf, start_bit, count, width)
    return _unpack_run(buf, start_bit, count, width)


#: Runs up to this many bits are unpacked in numpy when numba is not loaded yet: a
#: small MP4 (``pyafx info``) then decodes without paying numba's import (~1 s).
SMALL_RUN_BITS = 1 << 20


def _unpack_run_numpy(buf: np.ndarray, start_bit: int, count: int, width: int) -> np.ndarray:
    """:func:`unpack_run` through one bit per byte (8× the run's size in memory)."""
    first = start_bit >> 3
    skip = start_bit - 8 * first
    bits = np.unpackbits(buf[first:(start_bit + count * width + 7) >> 3])[skip:skip + count * width]
    weights = np.left_shift(np.uint64(1), np.arange(width - 1, -1, -1, dtype=np.uint64))
    return (bits.reshape(count, width).astype(np.uint64) * weights).sum(axis=1, dtype=np.uint64)


class BitReader:
    """Reads a byte string bit by bit, most significant bit first.

    Parameters
    ----------
    data : bytes
    name : str
        Named in errors (``"scene.mp4: track 1 AU 0"``).
    """

    __slots__ = ("data", "name", "pos", "end")

    def __init__(self, data: bytes, name: str = "<bits>"):
        self.data = bytes(data)
        self.name = name
        self.pos = 0
        self.end = 8 * len(self.data)

    @property
    def remaining(self) -> int:
        """Bits left."""
        return self.end - self.pos

    def error(self, message: str, pos: int | None = None) -> FormatError:
        return FormatError(f"{self.name}: bit {self.pos if pos is None else pos}: {message}")

    def need(self, n: int, what: str) -> None:
        if n > self.end - self.pos:
            raise self.error(f"{what} needs {n} bits, only {self.end - self.pos} left "
                             "(the access unit ends mid-field)")

    def read(self, n: int, what: str = "a value") -> int:
        """An unsigned ``n``-bit integer (``n`` may be 0)."""
        if n == 0:
            return 0
        p = self.pos
        if n > self.end - p:
            self.need(n, what)
        first = p >> 3
        last = (p + n - 1) >> 3
        v = int.from_bytes(self.data[first:last + 1], "big")
        v >>= (last + 1) * 8 - (p + n)
        self.pos = p + n
        return v & ((1 << n) - 1)

    def bit(self, what: str = "a flag") -> bool:
        p = self.pos
        if p >= self.end:
            self.need(1, what)
        self.pos = p + 1
        return bool((self.data[p >> 3] >> (7 - (p & 7))) & 1)

    def signed(self, n: int, what: str = "an integer") -> int:
        v = self.read(n, what)
        return v - (1 << n) if n and v >> (n - 1) else v

    def float32(self, what: str = "a float") -> float:
        return struct.unpack(">f", self.read(32, what).to_bytes(4, "big"))[0]

    def float64(self, what: str = "a double") -> float:
        return struct.unpack(">d", self.read(64, what).to_bytes(8, "big"))[0]

    def raw_bytes(self, n: int, what: str = "bytes") -> bytes:
        """``n`` bytes that need not be byte-aligned in the stream."""
        self.need(8 * n, what)
        if self.pos % 8 == 0:
            b = self.data[self.pos // 8:self.pos // 8 + n]
        else:
            b = unpack_run(self.data, self.pos, n, 8).astype(np.uint8).tobytes()
        self.pos += 8 * n
        return b

    def run(self, count: int, width: int, what: str = "values") -> np.ndarray:
        """``count`` unsigned ``width``-bit values as ``(count,) uint64``.

        The run's length is checked against the bits left before anything is
        allocated, so a huge count in a small file is an error, not a memory grab.
        """
        if width == 0:
            # Zero-bit values cost nothing in the stream; bound them by the payload anyway.
            if count > self.end:
                raise self.error(f"{count} {what} of 0 bits: more values than the payload has bits")
            return np.zeros(count, np.uint64)
        self.need(count * width, f"{count} {what} of {width} bits")
        if width > 57:
            raise self.error(f"{what}: runs of {width}-bit values are not supported")
        out = unpack_run(self.data, self.pos, count, width)
        self.pos += count * width
        return out

    def align(self) -> None:
        self.pos = (self.pos + 7) & ~7
