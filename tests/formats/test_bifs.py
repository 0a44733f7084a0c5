"""BIFS in MP4: GPAC-encoded files decode to the scenes of their BT sources.

The corpus in tests/data/bifs was encoded by GPAC's MP4Box (see its README); each
``NAME.gpac.bt`` is MP4Box's own decode of ``NAME.mp4``.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import pyafx
from pyafx.formats import bifs
from pyafx.scene.node import walk
from tests import conftest

DATA = Path(__file__).resolve().parents[1] / "data" / "bifs"
GPAC_FILES = ["dibr_point", "dibr_simple", "ifs", "morph", "morph_anim", "mt2", "multitex"]
CORPUS = sorted(p.stem for p in DATA.glob("*.mp4"))
QUANTISED = [n for n in CORPUS if n.startswith(("qp_", "qp2d_"))]
#: od_url.bt: od:N URLs are resolved, so differ from the source (test_od_urls_...).
#: efficient_floats.bt: useEfficientCoding floats are lossy by design (test_efficient_floats).
#: qplocal_8.bt: an isLocal QP (test_local_qp_applies_to_the_next_node_only).
#: extended.bt: MULTIPLEREPLACE's order is not kept by the coding (test_extended_updates).
#: xreplace: GPAC cannot decode it (no .gpac.bt; tests/formats/test_bifs_xreplace.py).
#: proto, script, od_image: compared with MP4Box's decode (tests/formats/test_bifs_v2.py):
#: the coding rewrites PROTO names, Script text layout and the OD descriptors.
PLAIN = [n for n in CORPUS if n not in QUANTISED
         and n not in ("od_url", "efficient_floats", "qplocal_8", "extended", "proto", "script", "od_image",
                       "xreplace")]


def source_of(name: str) -> Path:
    return DATA / "src" / f"{'defs' if name == 'defs_names' else name}.bt"


@conftest.needs_testdata
@pytest.mark.parametrize("name", GPAC_FILES)
def test_gpac_encoded_file_equals_its_bt_source(name):
    d = conftest.TESTDATA / "gpac-bt"
    decoded = bifs.load(conftest.require_data(d / f"{name}.gpac-encoded.mp4"))
    assert decoded == pyafx.load(d / f"{name}.bt")
    assert not decoded.warnings


@pytest.mark.parametrize("name", PLAIN)
def test_unquantised_corpus_decodes_exactly(name):
    decoded = pyafx.load(DATA / f"{name}.mp4")
    assert decoded == pyafx.load(source_of(name))
    assert decoded == pyafx.load(DATA / f"{name}.gpac.bt")   # and as GPAC decodes it


def _field_values(*scenes):
    """(node type, field, value in each scene) for every numeric field set in any of
    the scenes (walked in parallel: they have the same graph)."""
    walks = [list(walk(s.roots)) for s in scenes]
    assert len({tuple(n.type_name for n in w) for w in walks}) == 1
    for nodes in zip(*walks):
        for f, fd in nodes[0].decl.fields.items():
            if fd.is_event or not fd.type.numeric or not any(n.is_set(f) for n in nodes):
                continue
            yield (nodes[0].type_name, f) + tuple(np.asarray(n.get(f), np.float64) for n in nodes)


#: Fields quantised as unit vectors: GPAC's encoder maps every vector to the cube's
#: corner and its decoder reads a negative tangent through an unsigned sign, so
#: MP4Box is no reference for them; test_normal_and_rotation_codes checks our decoding.
UNIT_VECTOR_FIELDS = {("Normal", "vector"), ("DirectionalLight", "direction"),
                      ("Transform", "rotation"), ("OrientationInterpolator", "keyValue"),
                      ("Viewpoint", "orientation")}


@pytest.mark.parametrize("name", QUANTISED)
def test_quantised_corpus_agrees_with_mp4box_and_source(name):
    nbits = int(name.split("_")[1])
    decoded = pyafx.load(DATA / f"{name}.mp4")
    gpac = pyafx.load(DATA / f"{name}.gpac.bt")
    src = pyafx.load(source_of(name))
    qp = next(n for n in walk(src.roots) if n.type_name == "QuantizationParameter")
    # Width of each field's quantisation interval in the QPs of tools/make_bifs_corpus.py.
    ranges = {"translation": 20, "point": 20, "keyValue": 20, "position": 20, "center": 10,
              "diffuseColor": 1, "shininess": 1, "transparency": 1, "color": 1, "intensity": 1,
              "emissiveColor": 1, "scale": 10, "size": 20, "height": 20, "radius": 20,
              "creaseAngle": 2 * np.pi, "rotation": 2 * np.pi, "rotationAngle": 2 * np.pi,
              "fieldOfView": 2 * np.pi, "key": 1, "order": 100}
    in_2d = {("TextureTransform", "center"), ("TextureTransform", "translation"),
             ("Transform2D", "translation"), ("Transform2D", "center"), ("Coordinate2D", "point")}
    checked = 0
    for t, f, va, vg, vs in _field_values(decoded, gpac, src):
        if (t, f) in UNIT_VECTOR_FIELDS:
            continue
        # GPAC prints 9 significant digits: the same float32 values.
        np.testing.assert_allclose(va, vg, rtol=2e-9, atol=1e-30, err_msg=f"{t}.{f} vs MP4Box")
        if t in ("QuantizationParameter", "MorphShape", "IndexedFaceSet", "IndexedFaceSet2D", "Curve2D") \
                and f != "creaseAngle" or (t, f) == ("Material2D", "filled"):
            np.testing.assert_array_equal(va, vs, err_msg=f"{t}.{f} (not quantised / integer)")
            continue
        step = (10 if (t, f) in in_2d else ranges[f]) / (2 ** nbits - 1)
        assert np.max(np.abs(va - vs)) <= step * 1.0001, f"{t}.{f}: {va} vs source {vs}, step {step}"
        checked += 1
    assert checked >= (15 if name.startswith("qp_") else 6)
    assert qp.get("position2DNbBits") == nbits


def test_efficient_floats():
    """useEfficientCoding: floats coded as a short mantissa and exponent (14496-11
    §8.8.3.3): GPAC's decode exactly, and close to the source."""
    decoded = pyafx.load(DATA / "efficient_floats.mp4")
    assert decoded == pyafx.load(DATA / "efficient_floats.gpac.bt")
    src = pyafx.load(source_of("efficient_floats"))
    checked = 0
    for t, f, va, vs in _field_values(decoded, src):
        if t != "QuantizationParameter":
            np.testing.assert_allclose(va, vs, rtol=1e-4, err_msg=f"{t}.{f}")
            checked += 1
    assert checked >= 5


def test_local_qp_applies_to_the_next_node_only():
    """qplocal_8: the QP (isLocal TRUE, 8 bits) quantises the Transform after it and
    nothing else (GPAC's own decoder refuses this file, so the source is the reference)."""
    decoded = pyafx.load(DATA / "qplocal_8.mp4")
    src = pyafx.load(source_of("qplocal_8"))
    transform = decoded.roots[0].children[1]
    assert transform.type_name == "Transform"
    inside = {id(n) for n in walk([transform])}
    quantised = exact = 0
    for nodes in zip(walk(decoded.roots), walk(src.roots)):
        for f, fd in nodes[0].decl.fields.items():
            if fd.is_event or not fd.type.numeric:
                continue
            a, b = (np.asarray(n.get(f), np.float64) for n in nodes)
            if id(nodes[0]) not in inside or nodes[0].type_name == "IndexedFaceSet" and f != "creaseAngle":
                np.testing.assert_array_equal(a, b, err_msg=f"{nodes[0].type_name}.{f} outside the QP's node")
                exact += 1
            elif (nodes[0].type_name, f) not in UNIT_VECTOR_FIELDS and not np.array_equal(a, b):
                assert np.max(np.abs(a - b)) <= 20 / 255, f"{nodes[0].type_name}.{f}"
                quantised += 1
    assert quantised >= 8 and exact >= 20


def test_quantised_values_are_on_the_grid():
    """A quantised coordinate decodes to min + k·(max − min)/(2^n − 1) exactly (float32)."""
    s = pyafx.load(DATA / "qp_8.mp4")
    pts = next(n for n in walk(s.roots) if n.type_name == "Coordinate").point
    k = np.round((pts.astype(np.float64) + 10) / 20 * 255)
    np.testing.assert_array_equal(pts, (np.float32(-10) + np.float32(20) * k.astype(np.float32) / np.float32(255)))


def test_timed_commands_become_at_blocks():
    s = pyafx.load(DATA / "commands.mp4")
    assert [b.time_ms for b in s.commands] == [500, 1000, 1500, 2000, 2500, 3000, 3500, 4000, 4500, 5000, 5500]
    kinds = [c.kind for b in s.commands for c in b.commands]
    assert set(kinds) == {"replace_field", "insert", "replace_node", "replace_indexed", "delete_indexed",
                          "delete", "replace_scene"}
    assert [c.index for c in s.commands[1].commands + s.commands[2].commands] == [0, -1]


def test_route_commands():
    """src/routes.bt: a named ROUTE, then INSERT ROUTE, REPLACE ROUTE and DELETE ROUTE."""
    s = pyafx.load(DATA / "routes.mp4")
    ts, ts2 = s.roots[0].children
    assert ts.cycleInterval == 2 and not ts2.is_set("cycleInterval")
    (r,) = s.routes
    assert (r.from_node, r.from_field, r.to_node, r.to_field) == (ts, "isActive", ts2, "enabled")
    got = [(b.time_ms, c.kind, c.route_name) for b in s.commands for c in b.commands]
    assert got == [(500, "insert_route", None), (1000, "replace_route", "R0"), (1500, "delete_route", "R0")]
    for c in (s.commands[0].commands[0], s.commands[1].commands[0]):
        assert (c.value.from_node, c.value.from_field, c.value.to_node, c.value.to_field) == \
            (ts, "isActive", ts2, "loop")
    # GPAC names the route R0 too, and writes the same commands.
    text = (DATA / "routes.gpac.bt").read_text()
    assert "REPLACE ROUTE R0 BY N0.isActive TO N1.loop" in text and "DELETE ROUTE R0" in text


def test_od_urls_resolve_through_the_od_stream():
    """src/od_url.bt: ImageTexture url "od:10", and OD 10 carries URLstring "tex.png"."""
    s = pyafx.load(DATA / "od_url.mp4")
    (tex,) = [n for n in walk(s.roots) if n.type_name == "ImageTexture"]
    assert tex.url == ["tex.png"]
    kinds = [st["kind"] for st in s.container["streams"]]
    assert kinds == ["BIFS scene", "object descriptors"] and s.container["object_descriptors"] == [10]
    # The rest is the BT source's scene: the UPDATE OD block at 0 (from the OD stream) and
    # the timed commands, times kept as authored (MP4Box -bt writes them the same way).
    src = pyafx.load(source_of("od_url"))
    (src_tex,) = [n for n in walk(src.roots) if n.type_name == "ImageTexture"]
    assert src_tex.url == ["od:10"]
    src_tex.url = ["tex.png"]
    # The OD stream has no sync-sample table (its AU is a random access point); the scene
    # stream's table lists only its first AU: MP4Box's decode writes RAP AT 0 (OD),
    # RAP AT 0 (the scene), then AT 2000 and AT 2500, and so do we.
    gpac = (DATA / "od_url.gpac.bt").read_text()
    assert [b.rap for b in s.commands] == [True, False, False] and gpac.count("RAP AT") == 2
    src.commands[0].rap = True
    # An MP4 file's OD with a URL keeps its MP4 tag: MP4Box's decode names it so too.
    assert "MP4ObjectDescriptor {" in gpac
    src.commands[0].commands[0].value[0].type_name = "MP4ObjectDescriptor"
    assert s == src
    assert "REPLACE N0.startTime BY 5" in gpac


def test_extended_updates():
    """src/extended.bt: MULTIPLEREPLACE, MULTIPLEINDREPLACE, XDELETE, GLOBALQP decode to
    the BT reader's commands; the QP quantises the command after it."""
    s = pyafx.load(DATA / "extended.mp4")
    src = pyafx.load(source_of("extended"))
    # MULTIPLEREPLACE is coded field by field in the node's DEF order, not the text's:
    # compare its block as a set, the rest exactly.
    key = lambda c: c.field
    for a, b in zip(s.commands, src.commands):
        a.commands.sort(key=key), b.commands.sort(key=key)
    last = s.commands[-1].commands[0]
    src.commands[-1].commands[0].value = last.value       # compared with MP4Box below
    assert s == src
    assert [c.kind for b in s.commands for c in b.commands][4:6] == ["delete_ex", "global_qp"]
    # 6-bit position3D over [-10, 10]: the grid point nearest 1.3 2.7 3.1, as MP4Box decodes it.
    text = (DATA / "extended.gpac.bt").read_text()
    gpac = [float(v) for v in text.split("REPLACE N0.translation BY")[1].split()[:3]]
    np.testing.assert_allclose(last.value, gpac, rtol=2e-9)
    assert np.max(np.abs(last.value - [1.3, 2.7, 3.1])) <= 20 / 63


def test_def_names_with_and_without_use_names():
    plain = pyafx.load(DATA / "defs.mp4")
    named = pyafx.load(DATA / "defs_names.mp4")
    assert plain == named
    assert set(named.defs()) >= {"T1", "S1", "A1", "Red", "Box1", "Ball", "Clock", "Mover"}
    assert all(n.startswith("N") and n[1:].isdigit() for n in plain.defs())
    # USE keeps sharing: the same node object twice in the graph.
    g = named.find("G")
    assert g.children[0] is named.find("T1")


def test_info_reports_streams():
    s = pyafx.load(DATA / "commands.mp4")
    c = s.container
    assert c["format"] == "mp4" and c["profiles"]["scene"] == 0xFE
    (st,) = c["streams"]
    assert st["kind"] == "BIFS scene" and st["access_units"] == 12
    assert st["au_times_ms"][:3] == [0, 500, 1000]
    assert st["bifs"]["nodeIDbits"] >= 1


def test_cli_info_validate_convert(tmp_path):
    mp4 = DATA / "example_morph_anim.mp4"
    from click.testing import CliRunner

    from pyafx.cli.main import main

    def run(*a):
        return CliRunner().invoke(main, list(map(str, a)))

    r = run("info", mp4)
    assert r.exit_code == 0 and "BIFS scene" in r.output and "1000, 2000" in r.output
    assert run("validate", mp4).exit_code == 0
    out = tmp_path / "x.bt"
    r = run("convert", mp4, out)
    assert r.exit_code == 0, r.output
    assert pyafx.load(out) == pyafx.load(source_of("example_morph_anim"))
    r = run("convert", mp4, tmp_path / "x.x3dv")
    assert r.exit_code == 0, r.output
    r = run("info", DATA / "commands.mp4", "--json")
    assert r.exit_code == 0 and '"au_times_ms"' in r.output
    # A broken file: one line naming it, non-zero exit, no traceback.
    bad = tmp_path / "bad.mp4"
    bad.write_bytes(mp4.read_bytes()[:300])
    r = run("info", bad)
    assert r.exit_code != 0 and "bad.mp4" in r.output and "Traceback" not in r.output


def _mp4box():
    exe = os.environ.get("PYAFX_MP4BOX") or shutil.which("MP4Box")
    if not exe:
        pytest.skip("MP4Box not found (set PYAFX_MP4BOX or put it on PATH) — GPAC round trip not run")
    return exe


def test_our_bt_output_reencodes_with_mp4box(tmp_path):
    """convert x.mp4 x.bt gives BT that GPAC encodes back to the same scene."""
    exe = _mp4box()
    scene = pyafx.load(DATA / "commands.mp4")
    pyafx.dump(scene, tmp_path / "again.bt")
    r = subprocess.run([exe, "-mp4", "again.bt"], cwd=tmp_path, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[-500:]
    assert pyafx.load(tmp_path / "again.mp4") == scene


@pytest.mark.parametrize("name, time_s", [("example_ifs", 0.0), ("example_morph_anim", 1.5)])
def test_renders_as_its_bt_source(name, time_s):
    """The decoded scene renders pixel-identically to the BT source (timed commands too)."""
    a = np.asarray(pyafx.render(pyafx.load(DATA / f"{name}.mp4"), size=(48, 48), time_s=time_s, background="transparent"))
    b = np.asarray(pyafx.render(pyafx.load(source_of(name)), size=(48, 48), time_s=time_s, background="transparent"))
    assert a.shape == (48, 48, 4) and a[..., 3].max() > 0
    np.testing.assert_array_equal(a, b)
    if name == "example_morph_anim":   # the weights at 1.5 s differ from those at 0 s
        c = np.asarray(pyafx.render(pyafx.load(DATA / f"{name}.mp4"), size=(48, 48), time_s=0.0, background="transparent"))
        assert not np.array_equal(a, c)


def test_bundled_mp4_example_is_its_bt_source_with_names():
    # pyafx/examples/morph_anim.mp4 was encoded by GPAC's MP4Box -def from morph_anim.bt
    import pyafx
    from pyafx.examples import EXAMPLES_DIR

    mp4 = pyafx.load(EXAMPLES_DIR / "morph_anim.mp4")
    assert "FACE" in mp4.defs()
    assert mp4 == pyafx.load(EXAMPLES_DIR / "morph_anim.bt")
