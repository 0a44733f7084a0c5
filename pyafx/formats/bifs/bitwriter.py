"""MSB-first bit writing for BIFS and descriptor payloads: the inverse of :mod:`.bits`.

:class:`BitWriter` writes single fields into a Python integer accumulator (flushed
to bytes every few hundred bits, so no quadratic big-int growth) and whole runs of
fixed-width values (:meth:`BitWriter.run`) in one pass: byte-aligned 8/16/32-bit
runs as a big-endian array, every other run through one numba kernel
(:func:`pack_run`; its plain twin :func:`pyafx.reference.bits.pack_run` is compared in the tests).

Examples
--------
>>> w = BitWriter()
>>> w.write(1, 1); w.write(3, 3); w.run(np.array([3, 15, 15]), 4)
>>> w.getvalue().hex(), w.pos
('b3ff', 16)
"""

from __future__ import annotations

import struct

import numpy as np

from pyafx.base.numba_cache import njit

_FLUSH = 512
#: Widths a run is written in as a big-endian array (its bytes are the bits).
_BIG_ENDIAN = {8: ">u1", 16: ">u2", 32: ">u4"}


@njit(cache=True)
def _pack_run(values, width, lead, lead_bits, out):  # pragma: no cover - compiled
    """OR ``values`` (``width`` bits each, MSB first) into ``out`` after ``lead_bits``
    bits of ``lead``."""
    pos = 0
    for k in range(lead_bits):
        bit = (lead >> np.uint64(lead_bits - 1 - k)) & np.uint64(1)
        if bit:
            out[pos >> 3] |= np.uint8(1 << (7 - (pos & 7)))
        pos += 1
    for i in range(values.shape[0]):
        v = values[i]
        rem = width
        while rem > 0:
            free = 8 - (pos & 7)
            take = rem if rem < free else free
            chunk = (v >> np.uint64(rem - take)) & np.uint64((1 << take) - 1)
            out[pos >> 3] |= np.uint8(chunk << np.uint64(free - take))
            pos += take
            rem -= take
    return pos


def pack_run(values: np.ndarray, width: int, lead: int = 0, lead_bits: int = 0) -> tuple[bytes, int]:
    """``lead_bits`` bits of ``lead`` then every value of ``values`` in ``width`` bits:
    ``(bytes, bit count)``, the last byte zero-padded.

    Plain twin: :func:`pyafx.reference.bits.pack_run`.

    Examples
    --------
    >>> pack_run(np.array([2, 3, 4]), 4, 1, 4)
    (b'\\x124', 16)
    """
    total = lead_bits + len(values) * width
    out = np.zeros((total + 7) // 8 + 1, np.uint8)
    v = np.ascontiguousarray(values, np.uint64)
    n = _pack_run(v, int(width), np.uint64(lead), int(lead_bits), out)
    return out[:(n + 7) // 8].tobytes(), n


class BitWriter:
    """Collects bits most significant first; :meth:`getvalue` pads the last byte with zeros."""

    __slots__ = ("_parts", "_acc", "_n", "_done")

    def __init__(self):
        self._parts: list[bytes] = []
        self._acc = 0       # pending bits (fewer than _FLUSH + 64)
        self._n = 0
        self._done = 0      # bits already in _parts (a multiple of 8)

    @property
    def pos(self) -> int:
        """Bits written so far."""
        return self._done + self._n

    def write(self, value: int, n: int) -> None:
        """The low ``n`` bits of ``value`` (``n`` may be 0)."""
        if n <= 0:
            return
        self._acc = (self._acc << n) | (int(value) & ((1 << n) - 1))
        self._n += n
        if self._n >= _FLUSH:
            self._flush()

    def bit(self, flag) -> None:
        self._acc = (self._acc << 1) | (1 if flag else 0)
        self._n += 1
        if self._n >= _FLUSH:
            self._flush()

    def _flush(self) -> None:
        nbytes = self._n >> 3
        if nbytes:
            rem = self._n & 7
            self._parts.append((self._acc >> rem).to_bytes(nbytes, "big"))
            self._acc &= (1 << rem) - 1
            self._n = rem
            self._done += 8 * nbytes

    def float32(self, v: float) -> None:
        self.write(struct.unpack(">I", struct.pack(">f", v))[0], 32)

    def float64(self, v: float) -> None:
        self.write(struct.unpack(">Q", struct.pack(">d", v))[0], 64)

    def raw_bytes(self, data: bytes) -> None:
        """Bytes, aligned or not."""
        if not data:
            return
        self._flush()
        if self._n == 0:
            self._parts.append(bytes(data))
            self._done += 8 * len(data)
        else:
            self.run(np.frombuffer(data, np.uint8), 8)

    def run(self, values: np.ndarray, width: int) -> None:
        """Every value of ``values`` (unsigned, < 2**width) in ``width`` bits."""
        n = len(values)
        if n == 0 or width == 0:
            return
        if n * width <= 256:
            # a short run (an SF vector): one Python integer beats a kernel call
            dt = _BIG_ENDIAN.get(width)
            if dt is not None:      # the bytes of the big-endian array are that integer
                self.write(int.from_bytes(np.asarray(values).astype(dt).tobytes(), "big"), n * width)
                return
            acc = 0
            for v in np.asarray(values, np.uint64).tolist():
                acc = (acc << width) | v
            self.write(acc, n * width)
            return
        self._flush()
        if self._n == 0 and width in _BIG_ENDIAN:
            self._parts.append(np.asarray(values).astype(_BIG_ENDIAN[width]).tobytes())
            self._done += n * width
            return
        data, nbits = pack_run(values, width, self._acc, self._n)
        full = nbits >> 3
        self._parts.append(data[:full])
        self._done += 8 * full
        self._n = nbits & 7
        self._acc = data[full] >> (8 - self._n) if self._n else 0

    def getvalue(self) -> bytes:
        """The bits written, zero-padded to a whole byte."""
        self._flush()
        tail = b""
        if self._n:
            tail = bytes([(self._acc << (8 - self._n)) & 0xFF])
        return b"".join(self._parts) + tail


__all__ = ["BitWriter", "pack_run"]
