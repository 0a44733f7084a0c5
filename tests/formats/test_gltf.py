"""glTF 2.0 morph-target interchange against the Khronos sample models and the GPAC BT files.

Accessors are read by the small independent reader below (not pyafx's), and the
glTF morph formula is applied here directly.
"""

from __future__ import annotations

import base64
import json
import os
import shutil
import struct
import subprocess
import warnings
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

import pyafx
import pyafx.formats.gltf as gltf
from pyafx import morph
from pyafx.base.errors import AccessError, FormatError
from pyafx.scene.timeline import scene_at, tracks

from ..conftest import TESTDATA, needs_testdata, require_data

KHRONOS = TESTDATA / "gltf-morph"
BT = TESTDATA / "gpac-bt"
MODELS = sorted(p for p in KHRONOS.glob("*/glTF/*.gltf")) if KHRONOS.is_dir() else []
BT_FILES = sorted(BT.glob("morph*.bt")) if BT.is_dir() else []
pytestmark = pytest.mark.filterwarnings("ignore::UserWarning")


# ------------------------------------------------------ independent reader
class Reader:
    """Minimal glTF accessor reader: bufferViews, byteStride, sparse, normalized."""

    DT = {5120: "<i1", 5121: "<u1", 5122: "<i2", 5123: "<u2", 5125: "<u4", 5126: "<f4"}
    N = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4}

    def __init__(self, path: Path):
        raw = path.read_bytes()
        self.bin = None
        if raw[:4] == b"glTF":
            n = struct.unpack_from("<I", raw, 12)[0]
            self.doc = json.loads(raw[20:20 + n])
            if len(raw) > 20 + n:
                m = struct.unpack_from("<I", raw, 20 + n)[0]
                self.bin = raw[28 + n:28 + n + m]
        else:
            self.doc = json.loads(raw)
        self.bufs = []
        for b in self.doc.get("buffers", []):
            uri = b.get("uri")
            if uri is None:
                self.bufs.append(self.bin)
            elif uri.startswith("data:"):
                self.bufs.append(base64.b64decode(uri.split(",", 1)[1]))
            else:
                self.bufs.append((path.parent / uri).read_bytes())

    def _block(self, view, off, count, dt, n, strided=True):
        bv = self.doc["bufferViews"][view]
        buf = self.bufs[bv["buffer"]]
        start = bv.get("byteOffset", 0) + off
        size = np.dtype(dt).itemsize * n
        stride = bv.get("byteStride", size) if strided else size
        rows = [np.frombuffer(buf, dt, n, start + i * stride) for i in range(count)]
        return np.array(rows, np.float64).reshape(count, n)

    def acc(self, i) -> np.ndarray:
        a = self.doc["accessors"][i]
        dt, n = self.DT[a["componentType"]], self.N[a["type"]]
        out = (self._block(a["bufferView"], a.get("byteOffset", 0), a["count"], dt, n)
               if "bufferView" in a else np.zeros((a["count"], n)))
        if "sparse" in a:
            sp = a["sparse"]
            idx = self._block(sp["indices"]["bufferView"], sp["indices"].get("byteOffset", 0), sp["count"],
                              self.DT[sp["indices"]["componentType"]], 1, False)[:, 0].astype(int)
            out[idx] = self._block(sp["values"]["bufferView"], sp["values"].get("byteOffset", 0),
                                   sp["count"], dt, n, False)
        if a.get("normalized"):
            out = np.maximum(out / {5120: 127, 5121: 255, 5122: 32767, 5123: 65535}[a["componentType"]], -1)
        return out


def gltf_morphed(r: Reader, prim: dict, attr: str, weights) -> np.ndarray:
    """glTF morph formula: attribute + Σ wᵢ·targetᵢ (zero where a target omits it)."""
    out = r.acc(prim["attributes"][attr]).copy()
    for w, t in zip(weights, prim.get("targets", [])):
        if attr in t:
            out += w * r.acc(t[attr])
    return out


def sampler_value(r: Reader, sampler: dict, t: float) -> np.ndarray:
    """glTF LINEAR / STEP weights at t, written out independently."""
    times = r.acc(sampler["input"])[:, 0]
    vals = r.acc(sampler["output"])[:, 0].reshape(len(times), -1)
    if t <= times[0]:
        return vals[0]
    if t >= times[-1]:
        return vals[-1]
    k = np.nonzero(times <= t)[0][-1]
    if sampler.get("interpolation", "LINEAR") == "STEP":
        return vals[k]
    s = (t - times[k]) / (times[k + 1] - times[k])
    return vals[k] + s * (vals[k + 1] - vals[k])


def morph_shapes(scene) -> list:
    return [n for n in scene.nodes() if n.decl.name == "MorphShape"]


def primitives(r: Reader) -> list[tuple[int, dict]]:
    """(mesh index, primitive) in the order the importer creates MorphShapes (scene node order)."""
    out, seen = [], set()

    def visit(ni):
        node = r.doc["nodes"][ni]
        if "mesh" in node and node["mesh"] not in seen:
            seen.add(node["mesh"])
            out.extend((node["mesh"], p) for p in r.doc["meshes"][node["mesh"]]["primitives"]
                       if p.get("targets"))
        for c in node.get("children", []):
            visit(c)

    for ni in r.doc["scenes"][r.doc.get("scene", 0)]["nodes"]:
        visit(ni)
    return out


# ---------------------------------------------------------- Khronos models
@pytest.mark.parametrize("path", MODELS, ids=[p.stem for p in MODELS])
def test_import_evaluates_like_the_gltf_formula(path):
    r = Reader(path)
    s = gltf.load(path)
    shapes = morph_shapes(s)
    prims = primitives(r)
    assert len(shapes) == len(prims)
    rng = np.random.default_rng(4)
    for m, (mi, prim) in zip(shapes, prims):
        n = len(prim["targets"])
        mesh_w = r.doc["meshes"][mi].get("weights", [0] * n)
        np.testing.assert_allclose(m.weights, mesh_w)
        for w in [np.zeros(n), np.ones(n), np.eye(n)[n - 1], rng.uniform(-0.5, 1.5, n), np.asarray(mesh_w)]:
            out = morph.evaluate(m, w)
            geo = out.geometry
            np.testing.assert_allclose(geo.coord.point, gltf_morphed(r, prim, "POSITION", w), atol=1e-6)
            if "NORMAL" in prim["attributes"]:
                np.testing.assert_allclose(geo.normal.vector, gltf_morphed(r, prim, "NORMAL", w), atol=1e-6)
            if "TEXCOORD_0" in prim["attributes"]:
                uv = gltf_morphed(r, prim, "TEXCOORD_0", w)
                np.testing.assert_allclose(geo.texCoord.point, np.c_[uv[:, 0], 1 - uv[:, 1]], atol=1e-6)
            idx = r.acc(prim["indices"])[:, 0].astype(int) if "indices" in prim else np.arange(len(geo.coord.point))
            ci = geo.coordIndex.reshape(-1, 4)
            assert (ci[:, 3] == -1).all() and ci[:, :3].reshape(-1).tolist() == idx.tolist()


@pytest.mark.parametrize("path", [p for p in MODELS if "animations" in json.loads(p.read_text())],
                         ids=lambda p: p.stem)
def test_import_animation_matches_sampler(path):
    r = Reader(path)
    s = gltf.load(path)
    anim = r.doc["animations"][0]
    ch = anim["channels"][0]
    samp = anim["samplers"][ch["sampler"]]
    times = r.acc(samp["input"])[:, 0]
    shapes = morph_shapes(s)
    prim = primitives(r)[-1][1]
    for t in np.linspace(times[0] - 0.5, times[-1] + 0.5, 9):
        w = sampler_value(r, samp, t)
        st = scene_at(s, t)
        m = st.find(shapes[-1].def_name)
        np.testing.assert_allclose(m.weights, w, atol=1e-6)
        np.testing.assert_allclose(morph.evaluate(m).geometry.coord.point,
                                   gltf_morphed(r, prim, "POSITION", w), atol=1e-6)


@pytest.mark.parametrize("ext", [".gltf", ".glb"])
@pytest.mark.parametrize("path", MODELS, ids=[p.stem for p in MODELS])
def test_export_back_keeps_accessor_data(path, ext, tmp_path):
    r0 = Reader(path)
    out = tmp_path / ("x" + ext)
    gltf.dump(gltf.load(path), out)
    r1 = Reader(out)
    p0, p1 = primitives(r0), primitives(r1)
    assert len(p0) == len(p1)
    for (m0, a), (m1, b) in zip(p0, p1):
        for attr in ("POSITION", "NORMAL"):
            if attr in a["attributes"]:
                x0 = r0.acc(a["attributes"][attr])
                x1 = r1.acc(b["attributes"][attr])
                if attr == "NORMAL":
                    x0 = x0 / np.linalg.norm(x0, axis=1, keepdims=True)
                np.testing.assert_allclose(x1, x0, atol=1e-6)
        for ta, tb in zip(a["targets"], b["targets"]):
            np.testing.assert_allclose(r1.acc(tb["POSITION"]), r0.acc(ta["POSITION"]), atol=1e-6)
            acc = r1.doc["accessors"][tb["POSITION"]]
            d = r1.acc(tb["POSITION"])
            assert acc["min"] == pytest.approx(d.min(0).tolist()) and acc["max"] == pytest.approx(d.max(0).tolist())
        ia = r0.acc(a["indices"])[:, 0] if "indices" in a else np.arange(len(r0.acc(a["attributes"]["POSITION"])))
        np.testing.assert_array_equal(r1.acc(b["indices"])[:, 0], ia)
        assert r1.doc["meshes"][m1].get("weights") == pytest.approx(r0.doc["meshes"][m0].get("weights"))
    names0 = (r0.doc["meshes"][0].get("extras") or {}).get("targetNames")
    if names0:
        assert r1.doc["meshes"][0]["extras"]["targetNames"][: len(names0)] == \
            [n.replace(" ", "_") for n in names0]
    for a0, a1 in zip(r0.doc.get("animations", []), r1.doc.get("animations", [])):
        s0, s1 = a0["samplers"][0], a1["samplers"][0]
        np.testing.assert_allclose(r1.acc(s1["input"]), r0.acc(s0["input"]), atol=1e-6)
        np.testing.assert_allclose(r1.acc(s1["output"]), r0.acc(s0["output"]), atol=1e-6)
        assert s1["interpolation"] == s0.get("interpolation", "LINEAR")


def test_sparse_accessors_are_written_when_few_vertices_move(tmp_path):
    path = KHRONOS / "MorphStressTest/glTF/MorphStressTest.gltf"
    require_data(path)
    gltf.dump(gltf.load(path), tmp_path / "s.gltf")
    doc = json.loads((tmp_path / "s.gltf").read_text())
    sparse = [a for a in doc["accessors"] if "sparse" in a]
    assert sparse and all(a["sparse"]["count"] < a["count"] / 3 for a in sparse)


# ----------------------------------------------------- BT → glTF → BT
def independent_bt_eval(m, w):
    """Coordinate / Color / Material of a MorphShape by ADM1-1 written out here."""
    def get(shape, path):
        n = shape
        for p in path:
            n = n.get(p) if n is not None else None
        return n

    out = {}
    for key, path, clamp in (("point", ("geometry", "coord", "point"), False),
                             ("color", ("geometry", "color", "color"), True),
                             ("diffuse", ("appearance", "material", "diffuseColor"), True)):
        b = get(m.baseShape, path)
        if b is None:
            continue
        v = np.asarray(b, np.float64).copy()
        for wi, t in zip(w, m.targetShapes):
            tv = get(t, path)
            if tv is not None:
                v += wi * (np.asarray(tv, np.float64) - b)
        out[key] = np.clip(v, 0, 1) if clamp else v
    return out


@pytest.mark.parametrize("ext", [".glb", ".gltf"])
@pytest.mark.parametrize("path", BT_FILES, ids=[p.stem for p in BT_FILES])
def test_bt_gltf_bt_round_trip_preserves_morphed_values(path, ext, tmp_path):
    s0 = pyafx.load(path)
    gltf.dump(s0, tmp_path / ("m" + ext))
    s1 = gltf.load(tmp_path / ("m" + ext))
    pyafx.dump(s1, tmp_path / "back.bt")
    s2 = pyafx.load(tmp_path / "back.bt")
    rng = np.random.default_rng(5)
    for m0 in morph_shapes(s0):
        m2 = s2.find(m0.def_name)
        assert m2.morphID == m0.morphID
        assert [t.def_name for t in m2.targetShapes] == [t.def_name for t in m0.targetShapes]
        n = len(m0.targetShapes)
        for w in [m0.weights, np.zeros(n), np.ones(n), rng.uniform(-1, 2, n)]:
            want = independent_bt_eval(m0, w)
            got = morph.evaluate(m2, w)
            np.testing.assert_allclose(got.geometry.coord.point, want["point"], atol=1e-6)
            if "color" in want:
                np.testing.assert_allclose(got.geometry.color.color, want["color"], atol=1e-6)
            if "diffuse" in want:
                np.testing.assert_allclose(got.appearance.material.diffuseColor, want["diffuse"], atol=1e-6)
        # the command timeline survives as commands (STEP animation in glTF)
        for t in (0, 0.5, 1, 1.5, 2, 2.5, 3, 4):
            w0 = scene_at(s0, t).find(m0.def_name).weights
            np.testing.assert_allclose(scene_at(s2, t).find(m0.def_name).weights, w0, atol=1e-7)


@needs_testdata
def test_bt_command_timeline_becomes_a_step_animation(tmp_path):
    gltf.dump(pyafx.load(BT / "morph_anim.bt"), tmp_path / "a.gltf")
    r = Reader(tmp_path / "a.gltf")
    (anim,) = r.doc["animations"]
    samp = anim["samplers"][0]
    assert samp["interpolation"] == "STEP"
    assert r.acc(samp["input"])[:, 0].tolist() == [0, 1, 2, 3]
    assert r.acc(samp["output"])[:, 0].tolist() == [0, 0, 1, 0, 0.5, 0.5, 0, 1]
    assert r.doc["meshes"][0]["name"] == "FACE" and r.doc["meshes"][0]["weights"] == [0, 0]
    assert r.doc["meshes"][0]["primitives"][0]["extras"]["pyafx"]["morphID"] == 7


def test_weight_tracks_export_with_their_interpolation(tmp_path):
    from pyafx.scene.timeline import WeightTrack, attach

    s = pyafx.loads("""DEF M MorphShape {
      baseShape Shape { geometry PointSet { coord Coordinate { point [0 0 0] } } }
      targetShapes [ Shape { geometry PointSet { coord Coordinate { point [0 0 1] } } } ] weights [0] }""", "bt")
    vals = np.array([[[0.0], [0.0], [1.0]], [[2.0], [1.0], [0.0]]])
    attach(s, "M", WeightTrack([0, 2], vals, "cubicspline"), "spin")
    gltf.dump(s, tmp_path / "t.glb")
    r = Reader(tmp_path / "t.glb")
    samp = r.doc["animations"][0]["samplers"][0]
    assert samp["interpolation"] == "CUBICSPLINE" and r.doc["animations"][0]["name"] == "spin"
    np.testing.assert_allclose(r.acc(samp["output"])[:, 0], vals.reshape(-1))
    s2 = gltf.load(tmp_path / "t.glb")
    (b,) = tracks(s2)
    assert b.track.interpolation == "cubicspline"
    for t in (0.3, 1.0, 1.7):
        np.testing.assert_allclose(b.track(t), tracks(s)[0].track(t), atol=1e-6)


# ------------------------------------------------- synthetic import cases
def _doc(attrs_blob: bytes, accessors, views, **extra) -> dict:
    d = {"asset": {"version": "2.0"}, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
         "accessors": accessors, "bufferViews": views,
         "buffers": [{"byteLength": len(attrs_blob),
                      "uri": "data:application/octet-stream;base64," + base64.b64encode(attrs_blob).decode()}]}
    d.update(extra)
    return d


def _interleaved_model(**mesh_extra):
    """3 vertices, interleaved POSITION+COLOR_0(ubyte normalized) with byteStride 16,
    and a target whose POSITION is a sparse accessor moving vertex 1 only."""
    pos = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32)
    col = np.array([[255, 0, 0, 255], [0, 128, 0, 255], [0, 0, 255, 255]], np.uint8)
    inter = b"".join(pos[i].tobytes() + col[i].tobytes() for i in range(3))
    sp_idx = np.array([1], np.uint16).tobytes() + b"\0\0"
    sp_val = np.array([0, 0, 2], np.float32).tobytes()
    blob = inter + sp_idx + sp_val
    views = [{"buffer": 0, "byteOffset": 0, "byteLength": 48, "byteStride": 16},
             {"buffer": 0, "byteOffset": 48, "byteLength": 2},
             {"buffer": 0, "byteOffset": 52, "byteLength": 12}]
    accs = [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
             "min": [0, 0, 0], "max": [1, 1, 0]},
            {"bufferView": 0, "byteOffset": 12, "componentType": 5121, "normalized": True,
             "count": 3, "type": "VEC4"},
            {"componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [0, 0, 2],
             "sparse": {"count": 1, "indices": {"bufferView": 1, "componentType": 5123},
                        "values": {"bufferView": 2}}}]
    mesh = {"name": "TRI", "weights": [0.25],
            "primitives": [{"attributes": {"POSITION": 0, "COLOR_0": 1}, "targets": [{"POSITION": 2}]}]}
    mesh.update(mesh_extra)
    return _doc(blob, accs, views, meshes=[mesh])


def test_byte_stride_normalized_and_sparse_import():
    s = gltf.loads(json.dumps(_interleaved_model()).encode())
    m = s.find("TRI")
    out = morph.evaluate(m)
    np.testing.assert_allclose(out.geometry.coord.point, [[0, 0, 0], [1, 0, 0.5], [0, 1, 0]], atol=1e-7)
    np.testing.assert_allclose(out.geometry.color.color, [[1, 0, 0], [0, 128 / 255, 0], [0, 0, 1]], atol=1e-7)


@pytest.mark.parametrize("mutate, match", [
    (lambda d: d["bufferViews"][0].update(byteLength=4000), "run past the end of buffers"),
    (lambda d: d["accessors"][0].update(count=40), "run past the end of bufferViews"),
    (lambda d: d["meshes"][0].update(weights=[0.5, 0.5]), "has 2 weight"),
    (lambda d: d["nodes"][0].update(weights=[0.5, 0.5]), "has 2 weight"),
    (lambda d: d["meshes"][0]["primitives"].append({"attributes": {"POSITION": 0}}),
     "different numbers of morph targets"),
    (lambda d: d["accessors"][2]["sparse"]["indices"].update(componentType=5126), "unsigned integer"),
    (lambda d: d.update(animations=[{"samplers": [{"input": 3, "output": 4}],
                                      "channels": [{"sampler": 0, "target": {"node": 0, "path": "weights"}}]}])
     or d["accessors"].extend([{"bufferView": 2, "byteOffset": 4, "componentType": 5126, "count": 2,
                                "type": "SCALAR", "min": [0], "max": [2]},
                               {"bufferView": 2, "componentType": 5126, "count": 3, "type": "SCALAR"}]),
     "has 3 values; 2 keys × 1 weights"),
])
def test_bad_gltf_is_a_format_error(mutate, match):
    d = _interleaved_model()
    mutate(d)
    with pytest.raises(FormatError, match=match):
        gltf.loads(json.dumps(d).encode(), filename="bad.gltf")


def test_buffer_uris_obey_the_scene_url_rule(tmp_path):
    d = _interleaved_model()
    blob = base64.b64decode(d["buffers"][0]["uri"].split(",", 1)[1])
    (tmp_path / "outside.bin").write_bytes(blob)
    sub = tmp_path / "scene"
    sub.mkdir()
    d["buffers"][0]["uri"] = "../outside.bin"
    (sub / "m.gltf").write_text(json.dumps(d))
    with pytest.raises(AccessError):
        gltf.load(sub / "m.gltf")
    assert morph_shapes(gltf.load(sub / "m.gltf", allow_outside=True))
    d["buffers"][0]["uri"] = "https://example.com/x.bin"
    (sub / "m.gltf").write_text(json.dumps(d))
    with pytest.raises(AccessError):
        gltf.load(sub / "m.gltf")


# ------------------------------------------------------------------- CLI
@needs_testdata
def test_cli_convert_and_morph(tmp_path):
    from pyafx.cli.main import main

    run = CliRunner().invoke
    res = run(main, ["convert", str(BT / "morph_anim.bt"), str(tmp_path / "a.glb")])
    assert res.exit_code == 0, res.output
    res = run(main, ["convert", str(MODELS[0]), str(tmp_path / "b.bt")])
    assert res.exit_code == 0, res.output
    assert morph_shapes(pyafx.load(tmp_path / "b.bt"))
    res = run(main, ["morph", str(BT / "morph_anim.bt"), "--def", "FACE", "--weights", "0.5,0.5",
                     "-o", str(tmp_path / "m.wrl")])
    assert res.exit_code == 0, res.output
    shape = pyafx.load(tmp_path / "m.wrl").find("FACE")
    np.testing.assert_allclose(shape.geometry.coord.point[1], [1.5, 0, 0], atol=1e-6)
    res = run(main, ["morph", str(BT / "morph_anim.bt"), "--def", "FACE", "--time", "1.5",
                     "-o", str(tmp_path / "t.wrl")])
    assert res.exit_code == 0, res.output
    np.testing.assert_allclose(pyafx.load(tmp_path / "t.wrl").find("FACE").geometry.coord.point[1],
                               [1, 0, 1], atol=1e-6)
    res = run(main, ["morph", str(BT / "morph_anim.bt"), "--def", "FACE", "--weights", "1",
                     "-o", str(tmp_path / "x.wrl")])
    assert res.exit_code == 2 and "'--weights': gives 1 weight(s); MorphShape 'FACE' has 2" in res.output
    assert "Traceback" not in res.output and not (tmp_path / "x.wrl").exists()


# ----------------------------------------------------- Khronos validator
VALIDATOR_DIR = Path(os.environ.get("PYAFX_GLTF_VALIDATOR", Path.home() / ".cache/pyafx-gltf-validator"))
RUNNER = """
const fs = require('fs'), path = require('path');
const v = require(process.argv[2]); const file = process.argv[3];
v.validateBytes(new Uint8Array(fs.readFileSync(file)), {uri: path.basename(file),
  externalResourceFunction: (u) => new Promise((ok, bad) => { try {
    ok(new Uint8Array(fs.readFileSync(path.join(path.dirname(file), decodeURIComponent(u))))); }
    catch (e) { bad(e.toString()); } })
}).then(r => console.log(JSON.stringify(r.issues))).catch(e => { console.error(e); process.exit(2); });
"""


def _validator() -> Path:
    node = shutil.which("node")
    if node is None:
        pytest.skip("Node.js is not installed: glTF-Validator check skipped")
    pkg = VALIDATOR_DIR / "node_modules" / "gltf-validator"
    if not pkg.is_dir():
        npm = shutil.which("npm")
        if npm is None:
            pytest.skip("npm is not installed: cannot install gltf-validator")
        VALIDATOR_DIR.mkdir(parents=True, exist_ok=True)
        try:
            subprocess.run([npm, "install", "--no-audit", "--no-fund", "gltf-validator"], cwd=VALIDATOR_DIR,
                           capture_output=True, timeout=180, check=True)
        except (subprocess.SubprocessError, OSError):
            pytest.skip(f"could not npm-install gltf-validator into {VALIDATOR_DIR}")
    return pkg


@pytest.mark.parametrize("ext", [".gltf", ".glb"])
def test_exports_pass_khronos_gltf_validator(ext, tmp_path):
    pkg = _validator()
    runner = tmp_path / "run.js"
    runner.write_text(RUNNER)
    sources = MODELS + BT_FILES
    if not sources:
        pytest.fail(f"no glTF / BT test files under {TESTDATA}")
    for src in sources:
        s = pyafx.load(src) if src.suffix == ".bt" else gltf.load(src)
        out = tmp_path / (src.stem + ext)
        gltf.dump(s, out)
        res = subprocess.run(["node", str(runner), str(pkg), str(out)], capture_output=True, text=True,
                             timeout=120)
        assert res.returncode == 0, res.stderr
        issues = json.loads(res.stdout)
        bad = [m for m in issues["messages"] if m["severity"] <= 1]
        assert issues["numErrors"] == 0 and issues["numWarnings"] == 0, (src.name, bad)
