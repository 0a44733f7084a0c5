"""glTF import looks like the glTF: materials per glTF 2.0 §3.9, names, placement.

Expectations come from the glTF 2.0 specification (base colour = factor ×
texture; the default material is white and lit), VRML97's lighting equation
(§4.14.4: a headlight of intensity 1 gives diffuse × N·L), the VRML97 grammar
for identifiers (Annex A.1), and the independent accessor reader of
``test_gltf.py``.
"""

from __future__ import annotations

import base64
import json
import struct
from pathlib import Path

import numpy as np
import pytest

import pyafx
from pyafx.formats import gltf
from pyafx.formats.gltf_read import def_name_from

from ..conftest import TESTDATA
from .test_gltf import Reader

KHRONOS = TESTDATA / "gltf-morph"
EXAMPLES = Path(pyafx.__file__).parent / "examples"
pytestmark = pytest.mark.filterwarnings("ignore::UserWarning")


def cli(*args):
    """``pyafx ARGS`` in this process: (exit code, stdout, stderr)."""
    from click.testing import CliRunner

    from pyafx.cli.main import main

    r = CliRunner().invoke(main, [str(a) for a in args])
    return r.exit_code, r.stdout, r.stderr


def _triangle_gltf(positions, material=None) -> bytes:
    """A one-triangle glTF with an embedded buffer (and an optional material)."""
    pts = np.asarray(positions, "<f4")
    doc = {"asset": {"version": "2.0"}, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
           "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
           "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                          "min": pts.min(0).tolist(), "max": pts.max(0).tolist()}],
           "bufferViews": [{"buffer": 0, "byteLength": 36}],
           "buffers": [{"byteLength": 36, "uri": "data:application/octet-stream;base64,"
                        + base64.b64encode(pts.tobytes()).decode()}]}
    if material is not None:
        doc["materials"] = [material]
        doc["meshes"][0]["primitives"][0]["material"] = 0
    return json.dumps(doc).encode()


# A big triangle turned 60° about y: seen from +z its normal makes 60° with the view.
_C, _S = np.cos(np.pi / 3), np.sin(np.pi / 3)
_TILTED = [[-2 * _C, -2, 2 * _S], [2 * _C, -2, -2 * _S], [0, 2, 0]]


def _centre_rgb(scene) -> np.ndarray:
    img = np.asarray(pyafx.render(scene, size=(32, 32), camera="0 0 6 | 0 0 1 0 | 0.8",
                                  background=(0, 0, 0, 1)))
    return img[16, 16, :3]


def test_primitive_without_material_is_lit_white():
    # glTF §3.9.6 default material: base colour 1 1 1, lit. With the headlight
    # (intensity 1, direction = view) VRML's diffuse term is 1 × cos 60° = 0.5;
    # VRML's own default (no Appearance) would be unlit 1.0.
    rgb = _centre_rgb(gltf.loads(_triangle_gltf(_TILTED)))
    np.testing.assert_allclose(rgb, 0.5, atol=0.03)


def test_base_color_factor_alone_is_the_diffuse_colour():
    rgb = _centre_rgb(gltf.loads(_triangle_gltf(
        _TILTED, {"pbrMetallicRoughness": {"baseColorFactor": [1, 0.5, 0.25, 1]}})))
    np.testing.assert_allclose(rgb, 0.5 * np.array([1, 0.5, 0.25]), atol=0.03)


def test_points_and_lines_without_material_stay_unlit():
    doc = json.loads(_triangle_gltf(_TILTED))
    doc["meshes"][0]["primitives"][0]["mode"] = 0
    s = gltf.loads(json.dumps(doc).encode())
    shape = next(n for n in s.nodes() if n.decl.name == "Shape")
    assert shape.get("appearance") is None      # VRML PointSet: unlit, like glTF points


def test_base_color_factor_multiplies_the_texture():
    # MorphPrimitivesTest: one texture, a red (1 0 0) and a green (0 1 0) factor. Seen
    # from above, the red primitive's pixels have no green or blue and the green one's
    # no red or blue; the checker texture (grey shades) shows through as dark and light.
    path = KHRONOS / "MorphPrimitivesTest/glTF/MorphPrimitivesTest.gltf"
    s = pyafx.load(path)
    img = np.asarray(pyafx.render(s, size=(64, 64), camera="0 2 0 | 1 0 0 -1.5707963 | 0.6",
                                  background=(0, 0, 0, 0)))
    covered = img[..., 3] > 0.99
    rgb = img[..., :3][covered]
    assert covered.sum() > 1000
    red = rgb[:, 0] > rgb[:, 1]
    assert 0.2 < red.mean() < 0.9                                  # both primitives visible
    for k, other in ((0, [1, 2]), (1, [0, 2])):
        part = rgb[red] if k == 0 else rgb[~red]
        assert part[:, other].max() < 0.02, "the factor's zero channels stay zero"
        assert part[:, k].mean() > 0.15, "lit, not black"
        assert part[:, k].std() > 0.02, "the texture shows through (its checker)"


def test_texture_with_white_factor_stays_a_plain_image_texture():
    r = Reader(KHRONOS / "MorphPrimitivesTest/glTF/MorphPrimitivesTest.gltf")
    doc = r.doc
    doc["materials"][0]["pbrMetallicRoughness"]["baseColorFactor"] = [1, 1, 1, 1]
    doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64.b64encode(r.bufs[0]).decode()
    s = gltf.loads(json.dumps(doc).encode(), base_dir=KHRONOS / "MorphPrimitivesTest/glTF")
    textures = [n.get("appearance").get("texture") for n in s.nodes()
                if n.decl.name == "Shape" and n.get("appearance") is not None]
    kinds = sorted({t.decl.name for t in textures})
    assert kinds == ["ImageTexture", "MultiTexture"]


@pytest.mark.parametrize("name, expected", [
    ("ルートパート", "ルートパート"),            # any non-ASCII letter is allowed
    ("Ünïcødé_名前", "Ünïcødé_名前"),
    ("a b", "a_b"), ("arm.L", "arm_L"), ('q"#\'', "q___"), ("x[1]{2}", "x_1__2_"), ("a\\b", "a_b"),
    ("1st", "_1st"), ("-x", "_-x"), ("+x", "_+x"), ("x-1+2", "x-1+2"),  # + - digits later are fine
    ("TRUE", "_TRUE"), ("ROUTE", "_ROUTE"),
])
def test_def_names_replace_only_what_the_grammar_forbids(name, expected):
    assert def_name_from(name) == expected


def test_non_ascii_node_names_survive_a_bt_round_trip():
    s = pyafx.load(KHRONOS / "MorphPrimitivesTest/glTF/MorphPrimitivesTest.gltf")
    assert s.find("ルートパート").decl.name == "Transform"
    back = pyafx.loads(pyafx.dumps(s, format="bt"))
    assert back.find("ルートパート").decl.name == "Transform"


def test_file_normals_and_their_deltas_are_kept():
    # AnimatedMorphCube's "angle" target moves normals (deltas up to 0.705): the
    # evaluated normals are the glTF formula's, renormalised, not regenerated ones.
    from pyafx.morph import evaluate

    path = KHRONOS / "AnimatedMorphCube/glTF/AnimatedMorphCube.gltf"
    r = Reader(path)
    prim = r.doc["meshes"][0]["primitives"][0]
    want = r.acc(prim["attributes"]["NORMAL"]) + sum(w * r.acc(t["NORMAL"])
                                                     for w, t in zip([0.3, 0.7], prim["targets"]))
    want /= np.linalg.norm(want, axis=1, keepdims=True)
    got = evaluate(pyafx.load(path).find("Cube"), [0.3, 0.7]).get("geometry").get("normal").get("vector")
    got = got / np.linalg.norm(got, axis=1, keepdims=True)
    np.testing.assert_allclose(got, want, atol=1e-5)


def test_the_sphere_sample_has_per_face_normals():
    # Why AnimatedMorphSphere renders faceted: the file itself gives each face's
    # vertices their own copy with the face normal (coincident vertices, different
    # normals) and all-zero normal deltas, so three.js, which uses NORMAL as given,
    # shows the same facets (KhronosGroup/glTF-Sample-Models#170).
    r = Reader(KHRONOS / "AnimatedMorphSphere/glTF/AnimatedMorphSphere.gltf")
    prim = r.doc["meshes"][0]["primitives"][0]
    pos, nrm = r.acc(prim["attributes"]["POSITION"]), r.acc(prim["attributes"]["NORMAL"])
    _, inv = np.unique(np.round(pos, 6), axis=0, return_inverse=True)
    inv = inv.ravel()
    spread = [np.ptp(nrm[inv == k], axis=0).max() for k in range(20)]
    assert min(spread) > 0.05
    assert all(np.abs(r.acc(t["NORMAL"])).max() == 0 for t in prim["targets"])
    s = pyafx.load(KHRONOS / "AnimatedMorphSphere/glTF/AnimatedMorphSphere.gltf")
    np.testing.assert_allclose(s.find("Sphere").baseShape.geometry.normal.vector, nrm, atol=1e-6)


def _quat_matrix(x, y, z, w):
    """Rotation matrix of a unit quaternion (the textbook formula)."""
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


@pytest.mark.parametrize("local", [False, True])
def test_morph_command_applies_the_parents_transforms(tmp_path, local):
    path = KHRONOS / "AnimatedMorphCube/glTF/AnimatedMorphCube.gltf"
    r = Reader(path)
    node = r.doc["nodes"][0]
    prim = r.doc["meshes"][0]["primitives"][0]
    w = [0.25, 0.5]
    local_pts = r.acc(prim["attributes"]["POSITION"]) + sum(
        wi * r.acc(t["POSITION"]) for wi, t in zip(w, prim["targets"]))
    q = np.asarray(node["rotation"], np.float64)
    R = _quat_matrix(*(q / np.linalg.norm(q)))
    world = (local_pts * node["scale"]) @ R.T                      # glTF node: T·R·S
    out = tmp_path / "cube.wrl"
    code, _, err = cli("morph", path, "--def", "Cube", "--weights", "0.25,0.5", "-o", out,
                       *(["--local"] if local else []))
    assert code == 0, err
    geo = pyafx.load(out).find("Cube").get("geometry")
    want = local_pts if local else world
    np.testing.assert_allclose(geo.get("coord").get("point"), want, atol=1e-5)
    if not local:
        assert np.ptp(want, axis=0).max() > 1.9                    # 2 units wide, not 0.02
        n_local = r.acc(prim["attributes"]["NORMAL"]) + sum(wi * r.acc(t["NORMAL"])
                                                            for wi, t in zip(w, prim["targets"]))
        n_world = n_local @ R.T                                    # uniform scale: R only
        n_world /= np.linalg.norm(n_world, axis=1, keepdims=True)
        got = geo.get("normal").get("vector")
        np.testing.assert_allclose(got / np.linalg.norm(got, axis=1, keepdims=True), n_world, atol=1e-5)


def test_old_gltf_names_warn_and_still_work(tmp_path):
    path = KHRONOS / "SimpleMorph/glTF/SimpleMorph.gltf"
    with pytest.warns(DeprecationWarning, match="load_gltf"):
        s = gltf.load_gltf(path)
    with pytest.warns(DeprecationWarning, match="loads_gltf"):
        s2 = gltf.loads_gltf(gltf.dumps(s))
    with pytest.warns(DeprecationWarning, match="dump_gltf"):
        gltf.dump_gltf(s2, tmp_path / "a.glb")
    with pytest.warns(DeprecationWarning, match="dumps_gltf"):
        main, blob = gltf.dumps_gltf(s2, bin_name="a.bin")
    assert blob and json.loads(main)["buffers"][0]["uri"] == "a.bin"
    assert len(gltf.load(tmp_path / "a.glb").find("mesh0").targetShapes) == 2


def test_dumps_is_one_self_contained_document():
    s = pyafx.load(KHRONOS / "SimpleMorph/glTF/SimpleMorph.gltf")
    for fmt in ("gltf", "glb"):
        back = gltf.loads(gltf.dumps(s, format=fmt))
        a = next(n for n in s.nodes() if n.decl.name == "MorphShape")
        b = next(n for n in back.nodes() if n.decl.name == "MorphShape")
        np.testing.assert_allclose(b.targetShapes[1].geometry.coord.point, a.targetShapes[1].geometry.coord.point)


def test_dibr_only_scene_becomes_a_points_primitive(tmp_path):
    # What the independent reader finds in the file: one POINTS primitive holding
    # every decoded sample with its colour and normal, in world space.
    from pyafx.dibr import decode

    scene = pyafx.load(EXAMPLES / "dibr_point_sphere.bt")
    want = decode(scene)
    out = tmp_path / "points.gltf"
    code, _, err = cli("convert", EXAMPLES / "dibr_point_sphere.bt", out)
    assert code == 0, err
    r = Reader(out)
    prims = [p for m in r.doc["meshes"] for p in m["primitives"]]
    assert len(prims) == 1 and prims[0]["mode"] == 0
    a = prims[0]["attributes"]
    assert len(want) > 1000
    np.testing.assert_allclose(r.acc(a["POSITION"]), want.positions, atol=1e-6)
    np.testing.assert_allclose(r.acc(a["COLOR_0"]), want.colors, atol=1e-6)
    n = r.acc(a["NORMAL"])
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1, atol=1e-5)
    ref = want.normals / np.linalg.norm(want.normals, axis=1, keepdims=True)
    np.testing.assert_allclose(n, ref, atol=1e-5)


def test_scene_with_nothing_for_gltf_is_an_error(tmp_path):
    src = tmp_path / "box.wrl"
    src.write_text("#VRML V2.0 utf8\nShape { geometry Box {} }\n")
    code, _, err = cli("convert", src, tmp_path / "b.gltf")
    assert code == 1
    assert "nothing to write to glTF" in err
    assert not (tmp_path / "b.gltf").exists()


def test_dibr_scene_with_missing_images_is_an_error_for_gltf(tmp_path):
    text = (EXAMPLES / "dibr_simple_sphere.bt").read_text()
    (tmp_path / "s.bt").write_text(text)                     # its images are not beside it
    code, out, err = cli("convert", tmp_path / "s.bt", tmp_path / "s.glb")
    assert code == 1, out
    assert err.count("\n") == 1 and "Traceback" not in err
    assert not (tmp_path / "s.glb").exists()


@pytest.mark.parametrize("src", ["dibr_point_sphere.bt", "morph_blob.glb"])
def test_new_exports_pass_khronos_gltf_validator(src, tmp_path):
    import subprocess

    from .test_gltf import RUNNER, _validator

    pkg = _validator()
    runner = tmp_path / "run.js"
    runner.write_text(RUNNER)
    out = tmp_path / (Path(src).stem + ".glb")
    gltf.dump(pyafx.load(EXAMPLES / src), out)
    res = subprocess.run(["node", str(runner), str(pkg), str(out)], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    issues = json.loads(res.stdout)
    assert issues["numErrors"] == 0 and issues["numWarnings"] == 0, issues["messages"][:5]
