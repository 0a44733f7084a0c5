"""The ISO base media file format written (ISO/IEC 14496-12/14): the boxes an MPEG-4
Systems file needs and nothing more, the inverse of :mod:`pyafx.formats.mp4`.

``ftyp``, then ``moov`` (``mvhd``, ``iods``, one ``trak`` per stream: ``tkhd``,
``tref``, ``mdia/mdhd/hdlr/minf`` with the media header, ``dinf/dref`` and the sample
table ``stsd/stts/stss/stsc/stsz/stco``), then ``mdat`` holding each track's samples
as one chunk. The layout is MP4Box's (moov before mdat, brand ``mp42``).

Examples
--------
>>> from pyafx.formats.mp4 import loads_movie
>>> t = OutTrack(1, "sdsm", 1000, mp4s_entry(b"\\x03\\x00"), [OutSample(b"ab", 0)])
>>> m = loads_movie(dumps_movie([t]))
>>> m.tracks[0].handler, m.tracks[0].samples[0].data
('sdsm', b'ab')
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, field

#: The movie timescale (MP4Box's).
MOVIE_TIMESCALE = 600
_MATRIX = struct.pack(">9I", 0x10000, 0, 0, 0, 0x10000, 0, 0, 0, 0x40000000)


@dataclass
class OutSample:
    """One access unit: its bytes, decoding time in track ticks and sync flag."""

    data: bytes
    dts: int
    sync: bool = True


@dataclass
class OutTrack:
    """A track to write.

    ``entry`` is the sample entry box (see :func:`mp4s_entry`); ``media`` picks the
    media header (``'nmhd'`` for systems streams, ``'vmhd'``, ``'smhd'``); ``tref`` maps
    reference types (``'mpod'``) to track ids.
    """

    track_id: int
    handler: str
    timescale: int
    entry: bytes
    samples: list[OutSample]
    tref: dict[str, list[int]] = field(default_factory=dict)
    media: str = "nmhd"
    name: str = ""
    width: int = 0
    height: int = 0


def box(kind: str, *parts: bytes) -> bytes:
    """A box of four-character type ``kind`` holding ``parts``."""
    body = b"".join(parts)
    return struct.pack(">I4s", 8 + len(body), kind.encode("latin-1")) + body


def full_box(kind: str, version: int, flags: int, *parts: bytes) -> bytes:
    return box(kind, struct.pack(">I", (version << 24) | flags), *parts)


def mp4s_entry(es_descriptor: bytes, kind: str = "mp4s") -> bytes:
    """An MPEG-4 systems sample entry with its ``esds`` (``es_descriptor`` from tag 0x03 on)."""
    return box(kind, bytes(6), struct.pack(">H", 1), full_box("esds", 0, 0, es_descriptor))


def visual_entry(es_descriptor: bytes, width: int, height: int) -> bytes:
    """An ``mp4v`` sample entry (images and MPEG-4 visual streams) with its ``esds``."""
    body = bytes(6) + struct.pack(">H", 1) + bytes(16) + struct.pack(">HHIIIH", width, height, 0x480000,
                                                                     0x480000, 0, 1)
    body += bytes(32) + struct.pack(">Hh", 0x18, -1)
    return box("mp4v", body, full_box("esds", 0, 0, es_descriptor))


def _duration(t: OutTrack) -> int:
    return t.samples[-1].dts if t.samples else 0


def _stbl(t: OutTrack, chunk_offset: int) -> bytes:
    s = t.samples
    deltas: list[list[int]] = []
    for i in range(len(s)):
        d = s[i + 1].dts - s[i].dts if i + 1 < len(s) else 0
        if deltas and deltas[-1][1] == d:
            deltas[-1][0] += 1
        else:
            deltas.append([1, d])
    stts = full_box("stts", 0, 0, struct.pack(">I", len(deltas)), b"".join(struct.pack(">II", *e) for e in deltas))
    parts = [full_box("stsd", 0, 0, struct.pack(">I", 1), t.entry), stts]
    if not all(x.sync for x in s):
        sync = [i + 1 for i, x in enumerate(s) if x.sync]
        parts.append(full_box("stss", 0, 0, struct.pack(">I", len(sync)), struct.pack(f">{len(sync)}I", *sync)))
    parts.append(full_box("stsc", 0, 0, struct.pack(">I", 1 if s else 0),
                          struct.pack(">III", 1, len(s), 1) if s else b""))
    sizes = [len(x.data) for x in s]
    if len(sizes) > 1 and min(sizes) == max(sizes):
        # one size for every sample (constant-bit-rate audio): no table, as MP4Box writes it
        parts.append(full_box("stsz", 0, 0, struct.pack(">II", sizes[0], len(sizes))))
    else:
        parts.append(full_box("stsz", 0, 0, struct.pack(">II", 0, len(s)), struct.pack(f">{len(s)}I", *sizes)))
    parts.append(full_box("stco", 0, 0, struct.pack(">I", 1 if s else 0),
                          struct.pack(">I", chunk_offset) if s else b""))
    return box("stbl", *parts)


def _trak(t: OutTrack, chunk_offset: int) -> bytes:
    dur = _duration(t)
    movie_dur = dur * MOVIE_TIMESCALE // t.timescale
    visual = t.media == "vmhd"
    tkhd = full_box("tkhd", 0, 1, struct.pack(">IIIII", 0, 0, t.track_id, 0, movie_dur), bytes(8),
                    struct.pack(">hhHH", 0, 0, 0x0100 if t.media == "smhd" else 0, 0), _MATRIX,
                    struct.pack(">II", (t.width << 16) if visual else 0, (t.height << 16) if visual else 0))
    parts = [tkhd]
    if t.tref:
        parts.append(box("tref", *(box(k, struct.pack(f">{len(v)}I", *v)) for k, v in t.tref.items())))
    mdhd = full_box("mdhd", 0, 0, struct.pack(">IIII", 0, 0, t.timescale, dur), struct.pack(">HH", 0x55C4, 0))
    hdlr = full_box("hdlr", 0, 0, struct.pack(">I4s", 0, t.handler.encode("latin-1")), bytes(12),
                    (t.name or f"pyafx {t.handler}").encode("utf-8") + b"\0")
    if t.media == "vmhd":
        mh = full_box("vmhd", 0, 1, bytes(8))
    elif t.media == "smhd":
        mh = full_box("smhd", 0, 0, bytes(4))
    else:
        mh = full_box("nmhd", 0, 0)
    dinf = box("dinf", full_box("dref", 0, 0, struct.pack(">I", 1), full_box("url ", 0, 1)))
    minf = box("minf", mh, dinf, _stbl(t, chunk_offset))
    parts.append(box("mdia", mdhd, hdlr, minf))
    return box("trak", *parts)


def dumps_movie(tracks: list[OutTrack], iod: bytes | None = None) -> bytes:
    """The MP4 file of ``tracks`` (``iod``: the InitialObjectDescriptor for ``iods``)."""
    ftyp = box("ftyp", b"mp42", struct.pack(">I", 1), b"isommp42mp41")

    def moov(offsets: list[int]) -> bytes:
        next_id = max((t.track_id for t in tracks), default=0) + 1
        dur = max((_duration(t) * MOVIE_TIMESCALE // t.timescale for t in tracks), default=0)
        mvhd = full_box("mvhd", 0, 0, struct.pack(">IIII", 0, 0, MOVIE_TIMESCALE, dur),
                        struct.pack(">IH", 0x10000, 0x0100), bytes(10), _MATRIX, bytes(24),
                        struct.pack(">I", next_id))
        parts = [mvhd]
        if iod is not None:
            parts.append(full_box("iods", 0, 0, iod))
        parts += [_trak(t, o) for t, o in zip(tracks, offsets)]
        return box("moov", *parts)

    sizes = [sum(len(s.data) for s in t.samples) for t in tracks]
    head = len(ftyp) + len(moov([0] * len(tracks))) + 8
    offsets, pos = [], head
    for n in sizes:
        offsets.append(pos)
        pos += n
    if pos >= 1 << 32:
        raise ValueError("MP4 files over 4 GiB (64-bit chunk offsets) are not written by pyafx")
    mdat = box("mdat", *(s.data for t in tracks for s in t.samples))
    return ftyp + moov(offsets) + mdat


__all__ = ["OutSample", "OutTrack", "box", "full_box", "mp4s_entry", "visual_entry", "dumps_movie",
           "MOVIE_TIMESCALE"]
