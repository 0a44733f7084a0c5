"""16-bit RGB/RGBA PNG reading and writing (Pillow keeps only 8 bits of these).

Only what normal maps and splat images need: non-interlaced, bit depth 16,
colour types 0 (grey), 2 (RGB), 4 (grey+alpha), 6 (RGBA).
"""

from __future__ import annotations

import struct
import zlib
from pathlib import Path

from pyafx.base.numba_cache import njit  # numba itself: on first call
import numpy as np

from pyafx.base.errors import FormatError

_CHANNELS = {0: 1, 2: 3, 4: 2, 6: 4}


@njit(cache=True)
def _unfilter(data: np.ndarray, height: int, stride: int, bpp: int) -> np.ndarray:  # pragma: no cover - numba
    out = np.empty((height, stride), np.uint8)
    prev = np.zeros(stride, np.int32)
    pos = 0
    for y in range(height):
        ftype = data[pos]
        pos += 1
        for x in range(stride):
            raw = np.int32(data[pos + x])
            a = np.int32(out[y, x - bpp]) if x >= bpp else 0
            b = prev[x]
            c = prev[x - bpp] if x >= bpp else 0
            if ftype == 0:
                v = raw
            elif ftype == 1:
                v = raw + a
            elif ftype == 2:
                v = raw + b
            elif ftype == 3:
                v = raw + ((a + b) >> 1)
            else:
                p = a + b - c
                pa = abs(p - a)
                pb = abs(p - b)
                pc = abs(p - c)
                if pa <= pb and pa <= pc:
                    v = raw + a
                elif pb <= pc:
                    v = raw + b
                else:
                    v = raw + c
            out[y, x] = v & 255
        for x in range(stride):
            prev[x] = out[y, x]
        pos += stride
    return out


def read_png16(path: Path | str) -> np.ndarray:
    """Decode a 16-bit PNG to ``(H, W, C) uint16`` in file order (row 0 = top)."""
    data = Path(path).read_bytes()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise FormatError(f"{path}: not a PNG file")
    pos, idat, hdr = 8, [], None
    while pos + 8 <= len(data):
        (length,) = struct.unpack(">I", data[pos:pos + 4])
        ctype = data[pos + 4:pos + 8]
        body = data[pos + 8:pos + 8 + length]
        if len(body) != length:
            raise FormatError(f"{path}: truncated PNG chunk {ctype!r}")
        if ctype == b"IHDR":
            hdr = struct.unpack(">IIBBBBB", body)
        elif ctype == b"IDAT":
            idat.append(body)
        elif ctype == b"IEND":
            break
        pos += 12 + length
    if hdr is None:
        raise FormatError(f"{path}: PNG without IHDR")
    w, h, depth, ctype_, _, _, interlace = hdr
    if depth != 16 or ctype_ not in _CHANNELS or interlace:
        raise FormatError(f"{path}: only non-interlaced 16-bit PNGs are read here")
    ch = _CHANNELS[ctype_]
    stride = w * ch * 2
    try:
        raw = zlib.decompress(b"".join(idat))
    except zlib.error as e:
        raise FormatError(f"{path}: corrupt PNG data ({e})") from None
    if len(raw) != h * (stride + 1):
        raise FormatError(f"{path}: PNG data has {len(raw)} bytes, expected {h * (stride + 1)}")
    rows = _unfilter(np.frombuffer(raw, np.uint8), h, stride, ch * 2)
    return rows.view(">u2").reshape(h, w, ch).astype(np.uint16)


def write_png16(img: np.ndarray) -> bytes:
    """Encode ``(H, W, C) uint16`` (file order) as a 16-bit PNG."""
    h, w, ch = img.shape
    ctype = {1: 0, 2: 4, 3: 2, 4: 6}[ch]
    be = np.ascontiguousarray(img.astype(">u2")).reshape(h, w * ch * 2 // 2).view(np.uint8).reshape(h, -1)
    raw = np.concatenate([np.zeros((h, 1), np.uint8), be], axis=1).tobytes()

    def chunk(t: bytes, d: bytes) -> bytes:
        return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xFFFFFFFF)

    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 16, ctype, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b""))
