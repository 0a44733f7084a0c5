"""Fuzz harnesses: one per reader, each feeding bytes through pyafx's public API.

A harness takes the input bytes, writes them as a file of its format into a private
folder and ``pyafx.load``s it (so gzip detection, header sniffing and the folder rule
run as for a user's file), runs ``pyafx.check``, and when the load succeeds sends the
scene through every writer and a 32×24 render. The promise under test
(docs/reliability.md): every refusal is a :class:`~pyafx.base.errors.PyafxError` that
names its place; anything else — another exception, a hang, memory past the budget —
is a bug.

Used by ``tools/fuzz.py`` (the coverage-guided campaign, atheris) and by
``tests/test_fuzz_smoke.py`` (a short deterministic run in CI).

Examples
--------
>>> h = HARNESSES["vrml"]
>>> h.run(b"#VRML V2.0 utf8\\nShape { geometry Box { } }", render=False)
'loaded'
>>> h.run(b"#VRML V2.0 utf8\\nShape { geometry Box { } ", render=False)    # unclosed
'refused'
"""

from __future__ import annotations

import gzip
import re
import tempfile
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

REPO = Path(__file__).resolve().parent.parent

#: Writers every loaded scene is sent through (a refusal with a reason is fine).
WRITERS = ("bt", "wrl", "x3dv", "x3d", "xmt", "glb", "ply", "mp4")
#: The render every loaded scene gets.
RENDER_SIZE = (32, 24)
#: Memory budget for one input's render (bytes): over it pyafx must refuse, not grow.
RENDER_BUDGET = 256 * 2**20


class NoPlace(AssertionError):
    """A PyafxError from a reader that does not say where (issue 26 item 5)."""


_PLACE = re.compile(r"\bfuzz\b|\bbit\b|\bbyte\b|\boffset\b|\bbox\b|\btrack\b|\bAU\b|:\d+:\d+")


def has_place(err: BaseException) -> bool:
    """Whether a PyafxError names a place: a ``Location``, a node path, the file, or a
    box path / bit or byte offset for binary input.

    Examples
    --------
    >>> from pyafx.base.errors import Location, ParseError
    >>> has_place(ParseError("bad", Location("x.bt", 1, 2))), has_place(ParseError("bad"))
    (True, False)
    >>> has_place(ParseError("/tmp/fuzz.mp4: moov/trak: truncated box"))
    True
    """
    return (getattr(err, "location", None) is not None or bool(getattr(err, "path", None))
            or bool(_PLACE.search(str(err))))


@dataclass
class Harness:
    """One reader: the file name its input is written as, its seeds and its tokens."""

    name: str
    filename: str                            #: written as this (the extension picks the codec)
    seed_globs: tuple[str, ...]              #: relative to the repository
    tokens: tuple[bytes, ...] = ()           #: a dictionary for the mutator (text formats)
    encode: Callable[[bytes], bytes] = staticmethod(lambda b: b)   # e.g. gzip
    load: Callable[[Path], object] | None = None   #: None: pyafx.load (a scene)
    seed_bytes: Callable[[Path], bytes] = staticmethod(lambda p: p.read_bytes())   #: a seed file's input
    max_len: int = 65536                     #: longest input (bytes); longer seeds are left out
    #: a structure-aware mutation ``(data, seed) -> bytes | None`` (None: it has no hold on
    #: this input); the campaign alternates it with libFuzzer's own byte mutations
    mutator: Callable[[bytes, int], bytes | None] | None = None
    _dir: Path | None = field(default=None, repr=False)

    def seeds(self) -> list[Path]:
        out = []
        for g in self.seed_globs:
            out += sorted(p for p in REPO.glob(g) if p.is_file() and p.stat().st_size <= 256 * 1024)
        return out

    def seed_inputs(self, limit: int | None = None) -> list[bytes]:
        """The seeds as inputs (a glTF with its buffers embedded: the input is one file)."""
        out = []
        for p in self.seeds():
            if limit is not None and len(out) >= limit:
                break
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    data = self.seed_bytes(p)
            except Exception:        # noqa: BLE001 - a seed pyafx cannot convert is no seed
                continue
            if len(data) <= self.max_len:
                out.append(data)
        return out

    def path(self) -> Path:
        if self._dir is None:
            self._dir = Path(tempfile.mkdtemp(prefix=f"pyafx-fuzz-{self.name}-"))
        return self._dir / self.filename

    def run(self, data: bytes, *, render: bool = True, downstream: bool = True) -> str:
        """Feed ``data``; ``'loaded'`` or ``'refused'`` (a located PyafxError). Any other
        exception propagates: that is what the fuzzer reports. :class:`NoPlace` is raised
        for a refusal that names no place. ``downstream=False`` stops after the load and
        ``check`` (the campaign's sampled inputs, docs/reliability.md); ``render=False``
        skips only the render."""
        import pyafx
        from pyafx.base.errors import PyafxError

        p = self.path()
        p.write_bytes(self.encode(data))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                scene = (self.load or pyafx.load)(p)
            except PyafxError as e:
                if not has_place(e):
                    raise NoPlace(f"{self.name}: {type(e).__name__} without a place: {e}") from e
                return "refused"
            if not isinstance(scene, pyafx.Scene):
                return "loaded"              # media and vertex readers return arrays
            try:
                pyafx.check(scene)
            except PyafxError:
                pass
            if not downstream:
                return "loaded"
            for fmt in WRITERS:
                try:
                    pyafx.dumps(scene, fmt)
                except PyafxError:
                    pass                     # a named loss or a refusal is a fine answer
            if render:
                try:
                    pyafx.render(scene, size=RENDER_SIZE, max_memory=RENDER_BUDGET)
                except PyafxError:
                    pass
        return "loaded"


def _self_contained_gltf(p: Path) -> bytes:
    import pyafx

    out = pyafx.dumps(pyafx.load(p), "gltf")
    return out if isinstance(out, bytes) else out.encode("utf-8")


def _as(fmt: str, **options):
    """A seed made by pyafx from a bundled scene (no file of that kind is in tests/data)."""
    def make(p: Path) -> bytes:
        import pyafx

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            out = pyafx.dumps(pyafx.load(p), fmt, **options)
        return out if isinstance(out, bytes) else out.encode("utf-8")
    return staticmethod(make)


def _glb(p: Path) -> bytes:
    """A ``.glb`` as it is, or a bundled scene written as one (small seeds run fast)."""
    import pyafx

    return p.read_bytes() if p.suffix == ".glb" else pyafx.dumps(pyafx.load(p), "glb")


def _ply_3dgs(p: Path) -> bytes:
    import pyafx
    from pyafx.dibr import decode
    from pyafx.formats.ply import dumps_surfels

    return dumps_surfels(decode(pyafx.load(p), 0.0), "3dgs")


def _load_image(p: Path):
    from pyafx.media.images import load_image

    return load_image(p, max_pixels=4096 * 4096)


def _load_ply(p: Path):
    from pyafx.formats.ply import load_surfels, load_vertices
    from pyafx.base.errors import PyafxError

    cols = load_vertices(p)
    try:
        load_surfels(p)
    except PyafxError as e:
        if not has_place(e):
            raise NoPlace(f"ply: surfels error without a place: {e}") from e
    return cols


_VRML_TOKENS = (b"DEF", b"USE", b"PROTO", b"EXTERNPROTO", b"IS", b"ROUTE", b"TO", b"NULL", b"TRUE", b"FALSE",
                b"[", b"]", b"{", b"}", b"Shape", b"Transform", b"children", b"geometry", b"IndexedFaceSet",
                b"coord", b"Coordinate", b"point", b"coordIndex", b"MorphShape", b"DepthImageV2", b"PointTextureV2",
                b"SimpleTextureV2", b"MultiTexture", b"Script", b"field", b"exposedField", b"eventIn", b"SFNode",
                b"MFVec3f", b"\"", b"-1", b"1e308", b"0x7fffffff")
_BT_TOKENS = _VRML_TOKENS + (b"AT", b"REPLACE", b"INSERT", b"DELETE", b"BY", b"APPEND", b"InitialObjectDescriptor",
                             b"UPDATE", b"OD", b"ObjectDescriptor", b"ES_Descriptor", b"muxInfo", b"Conditional")
_XML_TOKENS = (b"<", b">", b"/>", b"</", b"=\"", b"DEF=\"", b"USE=\"", b"containerField=\"", b"<ProtoDeclare",
               b"<ProtoInstance", b"<fieldValue", b"<IS>", b"<connect", b"<Scene>", b"<X3D", b"<Shape", b"<Box",
               b"<![CDATA[", b"&amp;", b"<!DOCTYPE", b"<!ENTITY")
_JSON_TOKENS = (b"{", b"}", b"[", b"]", b"\"accessors\"", b"\"bufferViews\"", b"\"buffers\"", b"\"meshes\"",
                b"\"nodes\"", b"\"byteLength\"", b"\"byteOffset\"", b"\"count\"", b"\"componentType\"", b"5126",
                b"\"targets\"", b"\"weights\"", b"\"uri\"", b"\"data:application/octet-stream;base64,\"")
_PLY_TOKENS = (b"ply\n", b"format ascii 1.0\n", b"format binary_little_endian 1.0\n", b"element vertex ",
               b"property float ", b"property uchar ", b"end_header\n", b"f_dc_0", b"scale_0", b"rot_0", b"opacity")

_MP4_CONTAINERS = {b"moov", b"trak", b"mdia", b"minf", b"stbl", b"dinf", b"edts", b"udta", b"mvex", b"tref"}
_MP4_TYPES = (b"moov", b"trak", b"mdia", b"minf", b"stbl", b"stsd", b"stsz", b"stco", b"co64", b"stsc", b"stts",
              b"stss", b"ctts", b"esds", b"iods", b"mdat", b"tkhd", b"mdhd", b"hdlr", b"tref", b"mpod", b"free")
_EDGES32 = (0, 1, 7, 8, 0x7FFFFFFF, 0x80000000, 0xFFFFFFFF)


def _boxes(data: bytes, start: int = 0, end: int | None = None, depth: int = 0) -> list[tuple[int, int, bytes]]:
    """Every ISOBMFF box ``(offset, size, type)`` in ``data[start:end]``, containers opened."""
    end = len(data) if end is None else end
    out, at = [], start
    while at + 8 <= end and depth < 8:
        size = int.from_bytes(data[at:at + 4], "big")
        kind = data[at + 4:at + 8]
        if size < 8 or at + size > end:
            break
        out.append((at, size, kind))
        if kind in _MP4_CONTAINERS:
            out += _boxes(data, at + 8, at + size, depth + 1)
        at += size
    return out


def mutate_mp4(data: bytes, seed: int) -> bytes | None:
    """A box or descriptor edit: a box's size set to an edge value, the box deleted,
    duplicated, swapped with another, retyped; or, inside ``esds`` / ``iods`` (the
    descriptors), a tag's length byte set to an edge.

    Examples
    --------
    >>> box = lambda t, body: (8 + len(body)).to_bytes(4, "big") + t + body
    >>> mp4 = box(b"ftyp", b"isom") + box(b"moov", box(b"iods", b"\\x00" * 4 + b"\\x10\\x07" + b"\\x00" * 7))
    >>> len({mutate_mp4(mp4, s) for s in range(40)}) > 10     # many different edits
    True
    """
    import random

    rng = random.Random(seed)
    boxes = _boxes(data)
    if not boxes:
        return None
    at, size, kind = rng.choice(boxes)
    b = bytearray(data)
    op = rng.randrange(6)
    if op == 0:
        b[at:at + 4] = rng.choice(_EDGES32 + (size - 1, size + 1, len(data) - at + 1)).to_bytes(4, "big", signed=False) \
            if size + 1 < 2**32 else b"\\xff\\xff\\xff\\xff"
    elif op == 1:
        del b[at:at + size]
    elif op == 2:
        b[at:at] = data[at:at + size]
    elif op == 3:
        at2, size2, _ = rng.choice(boxes)
        if at2 >= at + size or at2 + size2 <= at:          # two boxes that do not nest
            first, second = sorted([(at, size), (at2, size2)])
            b = bytearray(data[:first[0]] + data[second[0]:second[0] + second[1]]
                          + data[first[0] + first[1]:second[0]] + data[first[0]:first[0] + first[1]]
                          + data[second[0] + second[1]:])
    elif op == 4:
        b[at + 4:at + 8] = rng.choice(_MP4_TYPES)
    else:
        descr = [x for x in boxes if x[2] in (b"esds", b"iods")]
        if not descr:
            return None
        at, size, _ = rng.choice(descr)
        tags = [i for i in range(at + 12, at + size - 1) if 0x01 <= data[i] <= 0x1F]
        if not tags:
            return None
        b[rng.choice(tags) + 1] = rng.choice((0x00, 0x01, 0x7F, 0x80, 0xFF))
    return bytes(b)


_JSON_VALUES = (0, -1, 1, 2**31, -2**63, 1e308, -0.0, 0.5, "", "x", "data:,", [], {}, None, True, [0, 0, 0],
                [1e9] * 16, {"uri": "x.bin"})


def mutate_json(data: bytes, seed: int) -> bytes | None:
    """A JSON edit of a glTF document (or a ``.glb``'s JSON chunk, re-packed with right or
    wrong lengths): a value replaced by an edge value of any JSON type or by another value
    of the document, a key deleted, a list item duplicated.

    Examples
    --------
    >>> import json
    >>> doc = b'{"asset": {"version": "2.0"}, "nodes": [{"mesh": 0}], "meshes": [{"primitives": []}]}'
    >>> outs = {mutate_json(doc, s) for s in range(30)}
    >>> all(isinstance(json.loads(o), dict) for o in outs) and len(outs) > 5
    True
    """
    import json
    import random
    import struct

    rng = random.Random(seed)
    glb = data[:4] == b"glTF" and len(data) >= 20
    if glb:
        n = struct.unpack_from("<I", data, 12)[0]
        text, rest = data[20:20 + n], data[20 + n:]
    else:
        text, rest = data, b""
    try:
        doc = json.loads(text)
    except (ValueError, UnicodeDecodeError, RecursionError):
        return None
    spots, stack = [], [doc]
    while stack and len(spots) < 5000:
        c = stack.pop()
        for k in (range(len(c)) if isinstance(c, list) else list(c) if isinstance(c, dict) else ()):
            v = c[k]
            if isinstance(v, str) and len(v) > 200:         # a data: URI: keep, editing it is byte fuzzing
                continue
            spots.append((c, k))
            if isinstance(v, (list, dict)):
                stack.append(v)
    if not spots:
        return None
    c, k = rng.choice(spots)
    op = rng.randrange(4)
    if op == 0:
        c[k] = rng.choice(_JSON_VALUES)
    elif op == 1:
        oc, ok = rng.choice(spots)
        c[k] = oc[ok]
    elif op == 2:
        if isinstance(c, dict):
            del c[k]
        else:
            c.pop(k)
    else:
        if isinstance(c, list):
            c.insert(k, c[k])
        else:
            c[k] = [c[k]]
    try:
        out = json.dumps(doc).encode()
    except (ValueError, RecursionError):              # the same object twice inside itself
        return None
    if not glb:
        return out
    out += b" " * (-len(out) % 4)
    n = len(out) if rng.random() < 0.8 else rng.choice((0, len(out) + 4, 0xFFFFFFFF))
    total = 20 + len(out) + len(rest)
    return data[:8] + struct.pack("<I", total) + struct.pack("<I", n) + b"JSON" + out + rest


HARNESSES: dict[str, Harness] = {h.name: h for h in (
    Harness("bt", "fuzz.bt", ("tests/data/gpac-bt/*.bt", "pyafx/examples/*.bt"), _BT_TOKENS),
    Harness("vrml", "fuzz.wrl", ("pyafx/examples/*.bt",), _VRML_TOKENS, seed_bytes=_as("wrl")),
    Harness("x3dv", "fuzz.x3dv", ("tests/data/**/*.x3dv", "pyafx/examples/*.x3dv"), _VRML_TOKENS),
    Harness("vrml-gzip", "fuzz.wrl.gz", ("pyafx/examples/*.bt",), _VRML_TOKENS, seed_bytes=_as("wrl"),
            encode=staticmethod(lambda b: gzip.compress(b, mtime=0))),
    Harness("x3d-xml", "fuzz.x3d", ("tests/data/**/*.x3d",), _XML_TOKENS),
    Harness("xmt", "fuzz.xmt", ("tests/data/**/*.xmt",), _XML_TOKENS),
    Harness("gltf", "fuzz.gltf", ("tests/data/gltf-morph/**/*.gltf", "pyafx/examples/*.bt"), _JSON_TOKENS,
            seed_bytes=staticmethod(_self_contained_gltf), mutator=mutate_json),
    Harness("glb", "fuzz.glb", ("tests/data/**/*.glb", "pyafx/examples/*.glb", "pyafx/examples/*.bt"),
            seed_bytes=staticmethod(_glb), mutator=mutate_json),
    Harness("ply", "fuzz.ply", ("pyafx/examples/dibr_point_sphere.bt",), _PLY_TOKENS, load=staticmethod(_load_ply),
            seed_bytes=_as("ply"), max_len=262144),
    Harness("ply-3dgs", "fuzz.ply", ("pyafx/examples/dibr_simple_sphere.bt",), _PLY_TOKENS,
            load=staticmethod(_load_ply), seed_bytes=staticmethod(_ply_3dgs), max_len=262144),
    Harness("mp4", "fuzz.mp4", ("tests/data/bifs/*.mp4", "pyafx/examples/*.mp4"), mutator=mutate_mp4),
    Harness("png", "fuzz.png", ("tests/data/**/*.png", "pyafx/examples/*.png"), load=staticmethod(_load_image),
            max_len=262144),
    Harness("jpeg", "fuzz.jpg", ("tests/data/**/*.jpg",), load=staticmethod(_load_image)),
)}


def mutate(data: bytes, rng, tokens: tuple[bytes, ...] = ()) -> bytes:
    """One deterministic mutation (for the smoke run; atheris mutates in the campaign):
    flip, insert, delete, duplicate a span, or splice in a token.

    Examples
    --------
    >>> import random
    >>> a = mutate(b"Shape { }", random.Random(1)); b = mutate(b"Shape { }", random.Random(1))
    >>> a == b
    True
    """
    b = bytearray(data or b" ")
    op = rng.randrange(6 if tokens else 5)
    i = rng.randrange(len(b))
    if op == 0:
        b[i] ^= 1 << rng.randrange(8)
    elif op == 1:
        b[i:i] = bytes([rng.randrange(256)])
    elif op == 2:
        del b[i:i + rng.randrange(1, 16)]
    elif op == 3:
        j = min(len(b), i + rng.randrange(1, 64))
        b[i:i] = b[i:j]
    elif op == 4:
        b[i:i + 4] = rng.choice([b"\xff\xff\xff\xff", b"\x00\x00\x00\x00", b"\x7f\xff\xff\xff", b"9999"])
    else:
        b[i:i] = rng.choice(tokens)
    return bytes(b)
