"""BIFS/MP4 pieces against independent answers, and bad input: one clear pyafx error
(file, box path or bit offset), never another exception, memory bounded by the file."""

from __future__ import annotations

import math
import random
import struct
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import pyafx
from pyafx.base.errors import FormatError, PyafxError
from pyafx.formats import mp4
from pyafx.formats.bifs import loads_mp4
from pyafx.formats.bifs.bits import BitReader, _unpack_run_numpy, unpack_run
from pyafx.formats.bifs.decoder import BifsDecoder, dequantize
from pyafx.formats.bifs.descriptors import BifsConfig
from pyafx.formats.bifs.tables import coding, ndt_bits, node_name
from pyafx.reference.bits import unpack_run as unpack_run_ref
from pyafx.scene.nodes.node_codes import node_code

DATA = Path(__file__).resolve().parents[1] / "data" / "bifs"


class Bits:
    """A tiny MSB-first bit writer for hand-built access units."""

    def __init__(self):
        self.s = []

    def put(self, value: int, n: int) -> "Bits":
        self.s.append(format(value, f"0{n}b") if n else "")
        return self

    def bytes(self) -> bytes:
        b = "".join(self.s)
        b += "0" * (-len(b) % 8)
        return int(b, 2).to_bytes(len(b) // 8, "big") if b else b""


# ------------------------------------------------------------------ bit reader
@settings(max_examples=60, deadline=None)
@given(st.binary(min_size=1, max_size=40), st.integers(0, 57), st.data())
def test_run_kernel_matches_plain_twin(data, width, draw):
    width = max(width, 1)
    total = 8 * len(data)
    count = draw.draw(st.integers(0, total // width))
    start = draw.draw(st.integers(0, total - count * width))
    want = unpack_run_ref(data, start, count, width)
    np.testing.assert_array_equal(unpack_run(data, start, count, width), want)
    if count:   # the numpy path small runs take while numba is not loaded
        got = _unpack_run_numpy(np.frombuffer(data, np.uint8), start, count, width)
        assert got.dtype == np.uint64
        np.testing.assert_array_equal(got, want)


@settings(max_examples=40, deadline=None)
@given(st.binary(min_size=1, max_size=16), st.lists(st.integers(0, 33), max_size=10))
def test_reader_fields_match_twin(data, widths):
    r = BitReader(data)
    pos = 0
    for w in widths:
        if pos + w > 8 * len(data):
            with pytest.raises(FormatError, match=r"bit \d+: .*needs"):
                r.read(w)
            return
        want = int(unpack_run_ref(data, pos, 1, w)[0]) if w else 0
        assert r.read(w) == want
        pos += w


def test_run_refuses_a_count_larger_than_the_payload():
    r = BitReader(bytes(8), "au")
    with pytest.raises(FormatError, match="au: bit 0: .*needs 3000000000 bits, only 64 left"):
        r.run(10**9, 3)


# ---------------------------------------------------------------- coding tables
def test_tables_pin_gpac_facts():
    # NDT code bits of GPAC's bifs_node_tables.c / the standard's tables.
    assert [ndt_bits(n, 1) for n in ("SFWorldNode", "SF3DNode", "SF2DNode", "SFGeometryNode", "SFTopNode")] \
        == [7, 6, 5, 5, 3]
    assert ndt_bits("SFWorldNode", 2) == 4 and ndt_bits("SFTextureNode", 7) == 1
    assert ndt_bits("SFTextureNode", 2) == 1      # empty in v2, still 1 bit (PROTO code)
    assert node_name("SF3DNode", 7, 1) == "DepthImageV2" and node_name("SFGeometryNode", 1, 2) == "Box"
    assert node_code("SFTopNode", 1, "OrderedGroup") == 4 and node_name("SFTopNode", 1, 5) is None
    t = coding("Transform")
    assert [f.name for f in t.def_fields] == ["center", "children", "rotation", "scale", "scaleOrientation",
                                              "translation"]
    assert (t.def_bits, t.in_bits, t.out_bits) == (3, 3, 3)
    q = coding("QuantizationParameter")
    assert len(q.def_fields) == 40 and q.def_bits == 6
    m = coding("MorphShape").fields[1]
    assert (m.name, m.quant, m.quant_bits) == ("morphID", 13, 7)


# ---------------------------------------------------------------- quantisation
def test_dequantize_is_linear_with_exact_ends():
    q = np.array([0, 1, 2, 3, 4, 5, 6, 7], np.uint64)
    v = dequantize(q, -1.0, 1.0, 3)
    assert v[0] == -1 and v[-1] == 1
    np.testing.assert_allclose(v, -1 + 2 * q / 7, rtol=1e-6)


def _decoder(**cfg) -> BifsDecoder:
    return BifsDecoder(BifsConfig(**cfg), "test")


def _unit_vector_bits(nbits: int, orient: int, values, direction: int | None) -> bytes:
    b = Bits()
    if direction is not None:
        b.put(direction, 1)
    b.put(orient, 2)
    for v in values:
        b.put(v, nbits)
    return b.bytes()


@pytest.mark.parametrize("nbits", [4, 8, 16])
def test_normal_codes(nbits):
    """14496-11 §8.8.3.6: the code ``half`` is tangent 0, so face ``orient`` alone."""
    half = 1 << (nbits - 1)
    d = _decoder()
    d.r = BitReader(_unit_vector_bits(nbits, 2, [half, half], 0))
    assert d._normal(nbits) == pytest.approx([0, 0, 1])
    d.r = BitReader(_unit_vector_bits(nbits, 0, [half, half], 1))   # direction bit: the negative face
    assert d._normal(nbits) == pytest.approx([-1, 0, 0])
    # Tangent ±1 (the top code, and its negative) on the first of the other axes: 45°.
    top = (1 << nbits) - 1
    d.r = BitReader(_unit_vector_bits(nbits, 2, [top, half], 0))
    assert d._normal(nbits) == pytest.approx([math.sqrt(0.5), 0, math.sqrt(0.5)], abs=1e-6)
    d.r = BitReader(_unit_vector_bits(nbits, 0, [1, half], 0))      # code 1 = value -(half-1): tangent -1
    n = d._normal(nbits)
    assert n == pytest.approx([math.sqrt(0.5), -math.sqrt(0.5), 0], abs=1e-6)


@pytest.mark.parametrize("nbits", [6, 12])
def test_rotation_codes(nbits):
    """A rotation is a unit quaternion on the 4D cube; face 0 with zero tangents is
    the identity, face 1 with zero tangents the half turn about x."""
    half = 1 << (nbits - 1)
    d = _decoder()
    d.r = BitReader(_unit_vector_bits(nbits, 0, [half] * 3, None))
    assert d._rotation(nbits) == pytest.approx([0, 0, 1, 0])
    d.r = BitReader(_unit_vector_bits(nbits, 1, [half] * 3, None))
    assert d._rotation(nbits) == pytest.approx([1, 0, 0, math.pi], abs=1e-6)


# ----------------------------------------------------------- decoder bad input
def _scene_replace(node_id_bits: int = 3) -> Bits:
    return Bits().put(3, 2).put(0, 6).put(0, 1).put(0, 1)   # SceneReplace, useNames 0, no PROTOs


def test_node_code_out_of_range():
    au = _scene_replace().put(0, 1).put(5, 3).bytes()       # SFTopNode v1 has codes 1-4
    with pytest.raises(FormatError, match=r"AU: bit 11: scene: node code 5 is out of range for SFTopNode"):
        _decoder(node_id_bits=3).decode(au, 0, "AU")


def test_use_of_undefined_id():
    au = _scene_replace().put(1, 1).put(2, 3).bytes()
    with pytest.raises(FormatError, match=r"bit 10: scene: USE of node id 2, which no DEF has defined"):
        _decoder(node_id_bits=3).decode(au, 0, "AU")


def _peak_bytes(fn) -> int:
    import tracemalloc
    tracemalloc.start()
    try:
        fn()
    except PyafxError:
        pass
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return peak


def test_huge_mf_count_is_refused_before_allocating():
    # OrderedGroup, list coding, field 1 (order: MFFloat), vector mode, 31-bit count.
    au = (_scene_replace().put(0, 1).put(4, 3).put(0, 1).put(0, 1)
          .put(0, 1).put(1, 1).put(0, 1).put(0, 1).put(31, 5).put(2**31 - 1, 31)).bytes()
    with pytest.raises(FormatError, match=r"OrderedGroup.order: 2147483647 values announced"):
        _decoder(node_id_bits=3).decode(au, 0, "AU")
    assert _peak_bytes(lambda: _decoder(node_id_bits=3).decode(au, 0, "AU")) < 1_000_000


def test_nesting_10000_deep():
    group_v1 = node_code("SF3DNode", 1, "Group")
    b = _scene_replace().put(0, 1).put(1, 3)                # top Group
    for _ in range(10_000):
        # not DEF, list coding, children (0 bits), MF list mode, one child: a Group
        b.put(0, 1).put(0, 1).put(0, 1).put(0, 1).put(1, 1).put(0, 1).put(0, 1).put(group_v1, 6)
    with pytest.raises(FormatError, match="nested deeper than 200 levels"):
        _decoder(node_id_bits=3).decode(b.bytes(), 0, "AU")


def test_au_ending_mid_field():
    data = (DATA / "commands.mp4").read_bytes()
    movie = mp4.loads_movie(data, "commands.mp4")
    s0 = movie.tracks[0].samples[0]
    cut = data[:s0.offset + len(s0.data) // 2]
    with pytest.raises(FormatError, match=r"commands.mp4: .*(sample 0|byte)"):
        loads_mp4(cut, "commands.mp4")
    # The AU alone, cut short: the error names the bit where the field ran out.
    from pyafx.formats.bifs.descriptors import bifs_config, parse_es_descriptor
    es = parse_es_descriptor(movie.tracks[0].es_descriptor)
    dec = BifsDecoder(bifs_config(es.decoder_specific, es.object_type), "commands.mp4")
    with pytest.raises(FormatError, match=r"AU 0: bit \d+: .*needs \d+ bits, only \d+ left .*mid-field"):
        dec.decode(s0.data[:len(s0.data) // 2], 0, "commands.mp4: AU 0")


def test_pointtexture_depths_disagreeing_with_size_fail_validation():
    s = pyafx.load(DATA / "bad_pointtexture.mp4")
    errors = pyafx.check(s).errors
    assert errors and "PointTextureV2.depth: depth array ends early" in str(errors[0])


# --------------------------------------------------------- container bad input
def _boundaries(data: bytes) -> list[int]:
    """Every box start and end in the file (nested boxes included)."""
    out = set()

    def visit(start, end, depth):
        for b in mp4._children(mp4._File(data, "x"), start, end, "x"):
            out.update((b.start, b.end))
            if b.type in mp4._CONTAINERS and depth < 8:
                visit(b.body, b.end, depth + 1)
    visit(0, len(data), 0)
    return sorted(out)


@pytest.mark.parametrize("name", ["commands", "example_morph_anim"])
def test_truncation_at_every_box_boundary(name):
    data = (DATA / f"{name}.mp4").read_bytes()
    cuts = [c for c in _boundaries(data) if 0 < c < len(data)]
    assert len(cuts) > 20
    for c in cuts + random.Random(1).sample(range(1, len(data)), 40):
        try:
            loads_mp4(data[:c], f"{name}.mp4")
        except PyafxError as e:
            msg = str(e)
            assert msg.startswith(f"{name}.mp4") and "\n" not in msg
            assert "byte" in msg or "bit" in msg or "no BIFS" in msg or "no 'moov'" in msg, msg


def test_wrong_box_size_names_the_box_path():
    data = bytearray((DATA / "commands.mp4").read_bytes())
    movie_boxes = mp4.top_boxes(bytes(data))
    moov = next(b for b in movie_boxes if b.type == "moov")
    trak = next(b for b in mp4._children(mp4._File(bytes(data), "x"), moov.body, moov.end, "moov")
                if b.type == "trak")
    struct.pack_into(">I", data, trak.start, trak.end - trak.start + 1000)
    with pytest.raises(FormatError, match=r"commands.mp4: moov at byte \d+: 'trak' box of \d+ bytes runs past "
                                          r"its parent"):
        loads_mp4(bytes(data), "commands.mp4")


def test_huge_sample_count_is_refused():
    data = bytearray((DATA / "commands.mp4").read_bytes())
    i = data.index(b"stsz")
    struct.pack_into(">I", data, i + 12, 0xFFFFFFF0)      # sample_count
    with pytest.raises(FormatError, match=r"moov/trak\[0\]/mdia/minf/stbl/stsz at byte \d+: 'stsz' box ends"):
        loads_mp4(bytes(data), "commands.mp4")
    assert _peak_bytes(lambda: loads_mp4(bytes(data), "commands.mp4")) < 10 * len(data) + 200_000


# ------------------------------------------------------------------------ fuzz
@settings(max_examples=150, deadline=None)
@given(st.binary(max_size=300))
def test_fuzz_access_units(data):
    try:
        _decoder(node_id_bits=4, route_id_bits=2).decode(data, 0.5, "AU")
    except PyafxError:
        pass


def test_fuzz_mutated_corpus_files():
    rng = random.Random(7)
    files = [p.read_bytes() for p in sorted(DATA.glob("*.mp4")) if p.stat().st_size < 5000]
    for i in range(300):
        data = bytearray(rng.choice(files))
        for _ in range(rng.randint(1, 4)):
            data[rng.randrange(len(data))] = rng.randrange(256)
        try:
            loads_mp4(bytes(data), f"mutant{i}.mp4")
        except PyafxError as e:
            assert str(e).startswith(f"mutant{i}.mp4")
