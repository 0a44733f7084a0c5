"""The ISO base media file format (ISO/IEC 14496-12/14), read far enough to find the
MPEG-4 Systems streams of a file: each track's handler, timescale, decoder
configuration (the ``esds`` ES_Descriptor) and its access units with their times,
plus the movie's ``iods``.

No library fits: pymp4 1.4 (construct-based) parses neither ``esds`` nor ``iods``,
so this is a small checked reader. Every box size and every table count is checked
against its parent box and the file before anything is allocated from it; an error
names the file, the box path (``moov/trak[1]/mdia/minf/stbl/stsz``) and the byte
offset.

Examples
--------
>>> import struct
>>> def box(t, body): return struct.pack(">I4s", 8 + len(body), t) + body
>>> data = box(b"ftyp", b"isom" + bytes(4)) + box(b"free", b"")
>>> [b.type for b in top_boxes(data)]
['ftyp', 'free']
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from pyafx.base.errors import FormatError
from pyafx.base.io import read_bytes

#: Boxes that hold only other boxes (the ones this reader descends into).
_CONTAINERS = {"moov", "trak", "mdia", "minf", "stbl", "dinf", "edts", "udta", "mvex"}


@dataclass(frozen=True)
class Box:
    """One box: its four-character type and where its header and body lie in the file."""

    type: str
    start: int      # offset of the box header
    body: int       # offset of the body (after size/type/largesize/uuid)
    end: int        # one past the last byte
    path: str       # 'moov/trak[0]/mdia'


@dataclass
class Sample:
    """One access unit: ``data`` with its decoding and composition time in seconds."""

    data: bytes
    dts_s: float
    cts_s: float
    offset: int     # byte offset in the file
    cts_ticks: int = 0  # composition time in the track's timescale (exact)


@dataclass
class Track:
    """A track of the movie.

    Attributes
    ----------
    track_id : int
    handler : str
        ``'sdsm'`` (scene description), ``'odsm'`` (object descriptors), ``'vide'`` …
    timescale : int
        Ticks per second of the media times.
    entry_type : str
        The sample entry (``'mp4s'`` for MPEG-4 Systems streams).
    es_descriptor : bytes or None
        The ES_Descriptor from ``esds`` (its tag and length included).
    samples : list of Sample
    """

    track_id: int
    handler: str
    timescale: int
    entry_type: str = ""
    es_descriptor: bytes | None = None
    samples: list[Sample] = field(default_factory=list)


@dataclass
class Movie:
    """The streams of an MP4 file."""

    tracks: list[Track]
    iod: bytes | None       # the descriptor in 'iods' (tag and length included)
    brand: str = ""
    size: int = 0

    def track(self, track_id: int) -> Track | None:
        for t in self.tracks:
            if t.track_id == track_id:
                return t
        return None


class _File:
    """Bytes of one file plus its name, for bounded reads with placed errors."""

    def __init__(self, data: bytes, name: str):
        self.data = data
        self.name = name

    def error(self, where: str, offset: int, message: str) -> FormatError:
        return FormatError(f"{self.name}: {where} at byte {offset}: {message}")

    def need(self, box: Box, pos: int, n: int) -> None:
        if n < 0 or pos + n > box.end:
            raise self.error(box.path, pos, f"'{box.type}' box ends at byte {box.end}, "
                             f"{n} more bytes needed")

    def u8(self, box: Box, pos: int) -> int:
        self.need(box, pos, 1)
        return self.data[pos]

    def u16(self, box: Box, pos: int) -> int:
        self.need(box, pos, 2)
        return struct.unpack_from(">H", self.data, pos)[0]

    def u32(self, box: Box, pos: int) -> int:
        self.need(box, pos, 4)
        return struct.unpack_from(">I", self.data, pos)[0]

    def u64(self, box: Box, pos: int) -> int:
        self.need(box, pos, 8)
        return struct.unpack_from(">Q", self.data, pos)[0]

    def table(self, box: Box, pos: int, count: int, fmt: str) -> np.ndarray:
        """``count`` big-endian records of ``fmt`` (numpy dtype) at ``pos``, checked
        against the box before anything is allocated."""
        dt = np.dtype(fmt)
        self.need(box, pos, count * dt.itemsize)
        return np.frombuffer(self.data, dt, count, pos)


def _children(f: _File, start: int, end: int, path: str) -> list[Box]:
    """The boxes lying in ``[start, end)``, each size checked against the parent."""
    out: list[Box] = []
    counts: dict[str, int] = {}
    pos = start
    data = f.data
    while pos < end:
        where = path or "file"
        if end - pos < 8:
            raise f.error(where, pos, f"{end - pos} stray bytes where an 8-byte box header is needed")
        size, raw = struct.unpack_from(">I4s", data, pos)
        btype = raw.decode("latin-1")
        if not all(32 <= c < 127 for c in raw):
            raise f.error(where, pos, f"box type {raw!r} is not four printable characters")
        body = pos + 8
        if size == 1:
            if end - pos < 16:
                raise f.error(where, pos, f"'{btype}' box: 64-bit size runs past its parent")
            size = struct.unpack_from(">Q", data, pos + 8)[0]
            body = pos + 16
        elif size == 0:     # "to the end of the file": only legal at the top level
            size = end - pos
        if btype == "uuid":
            body += 16
        if size < body - pos or pos + size > end:
            limit = "the file" if not path else f"its parent (ends at byte {end})"
            raise f.error(where, pos, f"'{btype}' box of {size} bytes runs past {limit}")
        i = counts.get(btype, 0)
        counts[btype] = i + 1
        name = btype if btype not in ("trak",) else f"{btype}[{i}]"
        out.append(Box(btype, pos, body, pos + size, f"{path}/{name}" if path else name))
        pos += size
    return out


def top_boxes(data: bytes, name: str = "<bytes>") -> list[Box]:
    """The top-level boxes of a file (sizes checked)."""
    return _children(_File(data, name), 0, len(data), "")


def _child(f: _File, parent: Box, btype: str, required: bool = True) -> Box | None:
    for b in _children(f, parent.body, parent.end, parent.path):
        if b.type == btype:
            return b
    if required:
        raise f.error(parent.path, parent.start, f"no '{btype}' box inside '{parent.type}'")
    return None


def _full_box(f: _File, box: Box) -> tuple[int, int]:
    """(version, first byte after version/flags)."""
    return f.u8(box, box.body), box.body + 4


def _track(f: _File, trak: Box) -> Track:
    tkhd = _child(f, trak, "tkhd")
    version, p = _full_box(f, tkhd)
    track_id = f.u32(tkhd, p + (16 if version == 1 else 8))
    mdia = _child(f, trak, "mdia")
    mdhd = _child(f, mdia, "mdhd")
    version, p = _full_box(f, mdhd)
    timescale = f.u32(mdhd, p + (16 if version == 1 else 8))
    if timescale == 0:
        raise f.error(mdhd.path, mdhd.start, "timescale is 0")
    hdlr = _child(f, mdia, "hdlr")
    _, p = _full_box(f, hdlr)
    f.need(hdlr, p + 4, 4)
    handler = f.data[p + 4:p + 8].decode("latin-1")
    track = Track(track_id, handler, timescale)
    minf = _child(f, mdia, "minf")
    stbl = _child(f, minf, "stbl")
    _sample_entry(f, stbl, track)
    track.samples = _samples(f, stbl, timescale)
    return track


def _sample_entry(f: _File, stbl: Box, track: Track) -> None:
    stsd = _child(f, stbl, "stsd")
    _, p = _full_box(f, stsd)
    n = f.u32(stsd, p)
    entries = _children(f, p + 4, stsd.end, stsd.path)
    if n < 1 or not entries:
        raise f.error(stsd.path, stsd.start, "no sample entry")
    entry = entries[0]
    track.entry_type = entry.type
    if entry.type != "mp4s":
        return
    # SampleEntry: 6 reserved bytes and a data_reference_index, then the esds box.
    esds = _child(f, Box(entry.type, entry.start, entry.body + 8, entry.end, entry.path), "esds")
    _, p = _full_box(f, esds)
    track.es_descriptor = f.data[p:esds.end]


def _samples(f: _File, stbl: Box, timescale: int) -> list[Sample]:
    stsz = _child(f, stbl, "stsz")
    _, p = _full_box(f, stsz)
    fixed = f.u32(stsz, p)
    count = f.u32(stsz, p + 4)
    if fixed:
        # A fixed size still needs every sample inside the file: bound the count first.
        if count * fixed > len(f.data):
            raise f.error(stsz.path, stsz.start, f"{count} samples of {fixed} bytes exceed the file")
        sizes = np.full(count, fixed, np.int64)
    else:
        sizes = f.table(stsz, p + 8, count, ">u4").astype(np.int64)

    stts = _child(f, stbl, "stts")
    _, p = _full_box(f, stts)
    n = f.u32(stts, p)
    runs = f.table(stts, p + 4, 2 * n, ">u4").reshape(n, 2).astype(np.int64)
    if int(runs[:, 0].sum()) != count:
        raise f.error(stts.path, stts.start, f"time table covers {int(runs[:, 0].sum())} samples, "
                      f"'stsz' has {count}")
    deltas = np.repeat(runs[:, 1], runs[:, 0])
    dts = np.concatenate([[0], np.cumsum(deltas)[:-1]]) if count else np.zeros(0, np.int64)
    cts = dts.copy()
    ctts = _child(f, stbl, "ctts", required=False)
    if ctts is not None:
        version, p = _full_box(f, ctts)
        n = f.u32(ctts, p)
        rows = f.table(ctts, p + 4, 2 * n, ">i4" if version else ">u4").reshape(n, 2).astype(np.int64)
        if int(rows[:, 0].sum()) != count:
            raise f.error(ctts.path, ctts.start, "composition offsets do not cover every sample")
        cts = dts + np.repeat(rows[:, 1], rows[:, 0])

    offsets = _sample_offsets(f, stbl, sizes)
    data = f.data
    out = []
    for i in range(count):
        o, s = int(offsets[i]), int(sizes[i])
        if o + s > len(data):
            raise f.error(stbl.path, o, f"sample {i} ({s} bytes at byte {o}) runs past the end "
                          f"of the file ({len(data)} bytes)")
        out.append(Sample(data[o:o + s], float(dts[i]) / timescale, float(cts[i]) / timescale, o,
                          int(cts[i])))
    return out


def _sample_offsets(f: _File, stbl: Box, sizes: np.ndarray) -> np.ndarray:
    """File offset of every sample, from the chunk offsets and the sample-to-chunk runs."""
    count = len(sizes)
    co = _child(f, stbl, "stco", required=False)
    wide = co is None
    if wide:
        co = _child(f, stbl, "co64")
    _, p = _full_box(f, co)
    n_chunks = f.u32(co, p)
    chunk_off = f.table(co, p + 4, n_chunks, ">u8" if wide else ">u4").astype(np.int64)
    stsc = _child(f, stbl, "stsc")
    _, p = _full_box(f, stsc)
    n = f.u32(stsc, p)
    rows = f.table(stsc, p + 4, 3 * n, ">u4").reshape(n, 3).astype(np.int64)
    offsets = np.zeros(count, np.int64)
    i = 0
    for r in range(n):
        first = int(rows[r, 0]) - 1
        last = int(rows[r + 1, 0]) - 1 if r + 1 < n else n_chunks
        per = int(rows[r, 1])
        if first < 0 or last > n_chunks or first > last or (r + 1 < n and last <= first):
            raise f.error(stsc.path, stsc.start + 16 + 12 * r,
                          f"sample-to-chunk run {r} names chunks {first + 1}..{last} of {n_chunks}")
        for c in range(first, last):
            if i + per > count:
                raise f.error(stsc.path, stsc.start, f"chunks hold more samples than the {count} "
                              "that 'stsz' lists")
            if per:
                offsets[i:i + per] = chunk_off[c] + np.concatenate([[0], np.cumsum(sizes[i:i + per - 1])])
            i += per
    if i != count:
        raise f.error(stsc.path, stsc.start, f"chunks hold {i} samples, 'stsz' lists {count}")
    return offsets


def loads_movie(data: bytes, name: str = "<bytes>") -> Movie:
    """Parse the boxes of an MP4 file held in memory.

    Raises
    ------
    FormatError
        Naming the file, box path and byte offset of the first inconsistency.
    """
    f = _File(data, name)
    boxes = _children(f, 0, len(data), "")
    if not boxes or boxes[0].type not in ("ftyp", "moov", "free", "skip", "mdat", "wide"):
        raise f.error("file", 0, "not an ISO base media (MP4) file: no 'ftyp' or 'moov' box first")
    brand = ""
    for b in boxes:
        if b.type == "ftyp":
            f.need(b, b.body, 4)
            brand = data[b.body:b.body + 4].decode("latin-1")
    moov = [b for b in boxes if b.type == "moov"]
    if not moov:
        raise f.error("file", len(data), "no 'moov' box (fragmented or truncated file?)")
    moov = moov[0]
    iod = None
    iods = _child(f, moov, "iods", required=False)
    if iods is not None:
        _, p = _full_box(f, iods)
        iod = data[p:iods.end]
    tracks = [_track(f, b) for b in _children(f, moov.body, moov.end, "moov") if b.type == "trak"]
    return Movie(tracks, iod, brand, len(data))


def load_movie(path: Path | str) -> Movie:
    """Read an MP4 file's boxes (see :func:`loads_movie`)."""
    return loads_movie(read_bytes(path), str(path))
