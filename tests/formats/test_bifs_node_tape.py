"""The compiled node walk (pyafx.formats.bifs.node_tape) against its slow twin, the
decoder's Python path: every BIFS MP4 of the test data decodes to the same scene both
ways — node for node, DEF names, field order, value types and bytes, shared nodes —
or fails with the same message."""

from __future__ import annotations

import math
import random
from pathlib import Path

import numpy as np
import pytest

import pyafx
from pyafx.base.errors import PyafxError
from pyafx.formats import bifs
from pyafx.formats.bifs import loads_mp4, node_tape
from pyafx.formats.bifs.decoder import BifsDecoder
from pyafx.scene.node import Node, trusted_nodes, trusted_values, walk
from pyafx.scene.scene import Route
from tests import conftest

ROOT = Path(__file__).resolve().parents[2]
FILES = sorted((ROOT / "tests" / "data" / "bifs").glob("*.mp4")) + sorted((ROOT / "pyafx" / "examples").glob("*.mp4"))


@pytest.fixture(autouse=True)
def _numba_loaded():
    """The compiled walk runs where numba is loaded (small payloads are walked in Python
    until it is: test_small_mp4_decodes_without_numba)."""
    import numba  # noqa: F401


def test_small_mp4_decodes_without_numba():
    # a small MP4 (pyafx info) decodes through the Python walk and numpy bit runs, never
    # paying numba's import; the scene is the one the compiled walk gives
    import subprocess
    import sys

    path = ROOT / "pyafx" / "examples" / "morph_anim.mp4"
    code = ("import sys, pickle, pyafx; s = pyafx.load(sys.argv[1]); "
            "assert 'numba' not in sys.modules, 'numba imported'; "
            "sys.stdout.buffer.write(pickle.dumps(s))")
    out = subprocess.run([sys.executable, "-c", code, str(path)], capture_output=True, check=True)
    import pickle
    assert pickle.loads(out.stdout) == pyafx.load(path)


def _load(path: Path, fast: bool, monkeypatch):
    monkeypatch.setattr(BifsDecoder, "fast_nodes", fast)
    try:
        return bifs.load(path)
    except PyafxError as e:
        return f"error: {e}"


def _same_value(a, b, pairs: dict) -> None:
    assert type(a) is type(b), (a, b)
    if isinstance(a, Node):
        _same_node(a, b, pairs)
    elif isinstance(a, list):
        assert len(a) == len(b)
        for x, y in zip(a, b):
            _same_value(x, y, pairs)
    elif isinstance(a, np.ndarray):
        assert (a.dtype, a.shape) == (b.dtype, b.shape)
        assert a.tobytes() == b.tobytes()
    elif hasattr(a, "kind") and hasattr(a, "target"):        # a command (Conditional.buffer)
        _same_command(a, b, pairs)
    elif isinstance(a, Route):
        assert (a.from_field, a.to_field, a.name) == (b.from_field, b.to_field, b.name)
        _same_node(a.from_node, b.from_node, pairs)
        _same_node(a.to_node, b.to_node, pairs)
    else:
        assert a == b or (isinstance(a, float) and math.isnan(a) and math.isnan(b)), (a, b)


def _same_node(a: Node, b: Node, pairs: dict) -> None:
    """Same node in both decodes; a node shared in one is shared in the other."""
    if id(a) in pairs:
        assert pairs[id(a)] is b, f"{a.label()} is shared differently"
        return
    pairs[id(a)] = b
    assert (a.type_name, a.def_name, a.proto_name) == (b.type_name, b.def_name, b.proto_name)
    assert list(a.values) == list(b.values), a.label()
    for name in a.values:
        _same_value(a.values[name], b.values[name], pairs)


def _same_command(a, b, pairs: dict) -> None:
    assert (a.kind, a.field, a.index, a.route_name) == (b.kind, b.field, b.index, b.route_name)
    for x, y in ((a.target, b.target), (a.value, b.value)):
        if x is None or y is None:
            assert x is y
        else:
            _same_value(x, y, pairs)


def _same_scene(slow, fast) -> None:
    pairs: dict = {}
    assert len(slow.roots) == len(fast.roots)
    for a, b in zip(slow.roots, fast.roots):
        _same_node(a, b, pairs)
    assert [(r.from_field, r.to_field, r.name) for r in slow.routes] == \
           [(r.from_field, r.to_field, r.name) for r in fast.routes]
    for a, b in zip(slow.routes, fast.routes):
        _same_node(a.from_node, b.from_node, pairs)
        _same_node(a.to_node, b.to_node, pairs)
    assert [(c.time_ms, len(c.commands)) for c in slow.commands] == \
           [(c.time_ms, len(c.commands)) for c in fast.commands]
    for ba, bb in zip(slow.commands, fast.commands):
        for a, b in zip(ba.commands, bb.commands):
            _same_command(a, b, pairs)
    assert slow.warnings == fast.warnings
    assert slow == fast


@pytest.mark.parametrize("path", FILES, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_fast_walk_decodes_as_the_python_path(path, monkeypatch):
    slow = _load(path, False, monkeypatch)
    fast = _load(path, True, monkeypatch)
    if isinstance(slow, str):
        assert fast == slow
        return
    _same_scene(slow, fast)
    assert pyafx.dumps(fast, format="bt") == pyafx.dumps(slow, format="bt")


@conftest.needs_testdata
def test_fast_walk_on_gpac_encoded_files(monkeypatch):
    files = sorted((conftest.TESTDATA / "gpac-bt").glob("*.mp4"))
    assert files
    for path in files:
        slow, fast = _load(path, False, monkeypatch), _load(path, True, monkeypatch)
        if isinstance(slow, str):
            assert fast == slow
        else:
            _same_scene(slow, fast)


@pytest.mark.parametrize("name", ["defs.mp4", "defs_names.mp4", "commands.mp4", "example_ifs.mp4"])
def test_tape_arrays_that_fill_up_are_grown(name, monkeypatch):
    """Tape arrays that start with room for nothing: the kernel asks for more, again
    and again, and the scene comes out the same."""
    path = ROOT / "tests" / "data" / "bifs" / name
    want = _load(path, True, monkeypatch)
    monkeypatch.setattr(node_tape, "_start_rows", lambda bits: [0] * len(node_tape._POOLS))
    _same_scene(want, _load(path, True, monkeypatch))


def test_the_kernel_decodes_the_nodes_of_plain_files(monkeypatch):
    """Not a silent fallback: on a file with no PROTO, Script or QP the kernel builds
    the whole scene graph in one walk."""
    built = []
    real = node_tape.build

    def counting(dec, tb, root, pools, counts):
        built.append(counts[0])
        return real(dec, tb, root, pools, counts)

    monkeypatch.setattr(node_tape, "build", counting)
    scene = bifs.load(ROOT / "tests" / "data" / "bifs" / "defs.mp4")
    assert built[0] == len(list(walk(scene.roots))) > 5


def test_a_proto_instance_falls_back_to_python_at_that_node(monkeypatch):
    """proto.mp4 holds PROTO instances: the kernel gives up on them (and on the nodes
    that hold them), the Python path decodes those, the kernel the rest."""
    calls = {"fast": 0, "slow": 0}
    real = node_tape.fast_node

    def counting(dec, ndt, depth):
        got = real(dec, ndt, depth)
        calls["slow" if got is node_tape.SLOW else "fast"] += 1
        return got

    monkeypatch.setattr("pyafx.formats.bifs.decoder.fast_node", counting)
    fast = bifs.load(ROOT / "tests" / "data" / "bifs" / "proto.mp4")
    assert calls["fast"] and calls["slow"]
    _same_scene(_load(ROOT / "tests" / "data" / "bifs" / "proto.mp4", False, monkeypatch), fast)


def _decode_both(data: bytes, name: str, monkeypatch) -> None:
    got = []
    for fast in (False, True):
        monkeypatch.setattr(BifsDecoder, "fast_nodes", fast)
        try:
            got.append(loads_mp4(data, name))
        except PyafxError as e:
            got.append(f"error: {e}")
    if isinstance(got[0], str) or isinstance(got[1], str):
        assert got[0] == got[1]
    else:
        _same_scene(got[0].scene, got[1].scene)


def test_mutated_files_decode_or_fail_alike(monkeypatch):
    """Corrupt payloads (bytes changed at random, files cut short): the kernel gives up
    where the Python path fails, so both give the same scene or the same error."""
    rng = random.Random(11)
    files = [p.read_bytes() for p in sorted((ROOT / "tests" / "data" / "bifs").glob("*.mp4"))
             if p.stat().st_size < 20000]
    for i in range(150):
        data = bytearray(rng.choice(files))
        if i % 3 == 0:
            data = data[:rng.randrange(len(data) // 2, len(data))]
        else:
            for _ in range(rng.randint(1, 4)):
                data[rng.randrange(len(data) // 2, len(data))] = rng.randrange(256)
        _decode_both(bytes(data), f"mutant{i}.mp4", monkeypatch)


def test_access_units_cut_short_fail_alike(monkeypatch):
    """Every AU of commands.mp4 cut at many bit lengths: the same error both ways."""
    from pyafx.formats import mp4
    from pyafx.formats.bifs.descriptors import bifs_config, parse_es_descriptor

    movie = mp4.loads_movie((ROOT / "tests" / "data" / "bifs" / "defs_names.mp4").read_bytes(), "x.mp4")
    es = parse_es_descriptor(movie.tracks[0].es_descriptor)
    cfg = bifs_config(es.decoder_specific, es.object_type)
    au = movie.tracks[0].samples[0].data
    for cut in range(1, len(au)):
        out = []
        for fast in (False, True):
            monkeypatch.setattr(BifsDecoder, "fast_nodes", fast)
            try:
                BifsDecoder(cfg, "x").decode(au[:cut], 0.0, "AU 0")
                out.append("decoded")
            except PyafxError as e:
                out.append(str(e))
        assert out[0] == out[1]


def test_trusted_nodes_read_like_constructed_ones():
    import pyafx.scene.nodes  # registers the node tables

    a, b = trusted_nodes([pyafx.scene.node.NODE_TYPES["Transform"]] * 2, {1: "T"})
    trusted_values([a], [{"translation": np.array([1, 2, 3], np.float32)}])
    ref = Node("Transform", translation=[1, 2, 3])
    assert a.translation.tolist() == ref.translation.tolist() and a.def_name is None
    assert b.def_name == "T" and b.values == {} and b.location is None and b.proto is None
    assert b.scale.tolist() == ref.scale.tolist()            # unset: the default
    b.set("scale", [2, 2, 2])
    assert b.values["scale"].dtype == np.float32 and b.field_locations == {}
    assert pyafx.scene.node.nodes_equal(a, ref)


@pytest.mark.parametrize("id_bits", range(1, 9))
def test_vector_runs_at_every_bit_offset(id_bits, monkeypatch):
    """An MFFloat vector run starting at each bit offset within a byte (a DEF id of
    1-8 bits shifts it): the numbers written come back, both ways."""
    from pyafx.formats.bifs.descriptors import BifsConfig

    values = np.array([0.5, -2.25, 3.0e7, 1e-3, 7.0, -0.0, 42.0], np.float32)
    bits = "".join([
        "11", "000000", "0", "0",                  # SceneReplace, reserved, useNames 0, no PROTOs
        "0", "100",                                # not a USE, SFTopNode v1 code 4: OrderedGroup
        "1", "0" * id_bits,                        # DEF, node id 0
        "0", "0", "1",                             # list coding; a field; index 1 (order)
        "0", "0", "00011", "111",                  # not reserved, vector mode, 3 count bits, 7 values
        *(format(int(w), "032b") for w in values.view(np.uint32)),
        "1", "0", "0"])                            # end of fields, no ROUTEs, no more commands
    bits += "0" * (-len(bits) % 8)
    au = int(bits, 2).to_bytes(len(bits) // 8, "big")
    got, built = [], []
    real = node_tape.build
    monkeypatch.setattr(node_tape, "build", lambda *a: built.append(1) or real(*a))
    for fast in (False, True):
        monkeypatch.setattr(BifsDecoder, "fast_nodes", fast)
        (cmd,) = BifsDecoder(BifsConfig(node_id_bits=id_bits), "t").decode(au, 0.0, "AU 0")
        got.append(cmd.value[0])
    assert built == [1]                            # the second decode was the kernel's
    for node in got:
        assert node.type_name == "OrderedGroup" and node.def_name == "N0"
        assert node.order.dtype == np.float32 and node.order.tobytes() == values.tobytes()
