"""X3D → MPEG-4 conversions, one top node, useNames, and weight tracks in BT / XMT-A."""

import subprocess
import sys
import warnings

import numpy as np
import pytest

import pyafx
from pyafx.formats.mpeg4_export import ROOTS_DEF, ConversionError, linear_keys, prepare
from pyafx.morph import evaluate
from pyafx.scene.node import Node
from pyafx.scene.scene import Scene
from pyafx.scene.timeline import WeightTrack, scene_at
from tests.conftest import TESTDATA

KHRONOS = sorted((TESTDATA / "gltf-morph").glob("*/glTF/*.gltf"))


def _bt(scene, **kw):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        text = pyafx.dumps(scene, "bt", **kw)
    return text, [str(w.message) for w in caught]


def test_several_roots_are_one_top_group_and_read_back_as_they_were():
    s = Scene(roots=[Node("Shape"), Node("Transform", translation=[1, 2, 3])])
    text, _ = _bt(s)
    assert text.count(f"DEF {ROOTS_DEF} Group") == 1 and "useNames true" in text
    again = pyafx.loads(text, "bt")
    assert [r.type_name for r in again.roots] == ["Shape", "Transform"] and again == s
    # one Group root stays as it is
    g = Scene(roots=[Node("Group", children=[Node("Shape")])])
    assert ROOTS_DEF not in _bt(g)[0] and "useNames" not in _bt(g)[0]


def test_indexed_quad_set_becomes_an_exact_indexed_face_set():
    pts = np.arange(24, dtype=np.float32).reshape(8, 3)
    iqs = Node("IndexedQuadSet", index=[0, 1, 2, 3, 4, 5, 6, 7, 1], solid=False,
               coord=Node("Coordinate", point=pts))
    out, warns = prepare(Scene(roots=[Node("Shape", geometry=iqs)]))
    ifs = out.roots[0].children[0].geometry
    assert ifs.type_name == "IndexedFaceSet" and warns == []
    assert ifs.coordIndex.tolist() == [0, 1, 2, 3, -1, 4, 5, 6, 7, -1]   # trailing partial quad ignored
    assert ifs.solid is False and np.array_equal(ifs.coord.point, pts)


def test_lossy_conversions_warn_naming_node_and_field():
    tt = [Node("TextureTransform", scale=[2, 2]), Node("TextureTransform", scale=[2, 2])]
    app = Node("Appearance", textureTransform=Node("MultiTextureTransform", textureTransform=tt),
               texture=Node("MultiTexture"), alphaMode="BLEND")
    geo = Node("IndexedFaceSet", color=Node("ColorRGBA", color=[[1, 0, 0, 0.5]]), coordIndex=[0, 1, 2, -1],
               coord=Node("Coordinate", point=np.eye(3)),
               texCoord=Node("MultiTextureCoordinate", texCoord=[
                   Node("TextureCoordinate", point=[[0, 0], [1, 0], [1, 1]]),
                   Node("TextureCoordinate", point=[[0, 0], [2, 0], [2, 2]])]))
    out, warns = prepare(Scene(roots=[Node("Shape", appearance=app, geometry=geo)]))
    shape = out.roots[0].children[0]
    assert shape.appearance.textureTransform.type_name == "TextureTransform"   # equal entries: exact
    assert shape.appearance.texture.transparent is True                        # alphaMode BLEND
    assert shape.geometry.color.type_name == "Color" and shape.geometry.color.color.tolist() == [[1, 0, 0]]
    assert shape.geometry.texCoord.point.tolist() == [[0, 0], [1, 0], [1, 1]]
    assert len(warns) == 2, warns
    assert any("IndexedFaceSet.color/ColorRGBA" in w and "alpha dropped" in w for w in warns)
    assert any("IndexedFaceSet.texCoord/MultiTextureCoordinate" in w and "first" in w for w in warns)


def test_parts_without_mpeg4_form_are_refused_with_a_list_unless_lossy(tmp_path):
    s = Scene(roots=[Node("Shape", geometry=Node("Box", solid=False), appearance=Node(
        "Appearance", alphaMode="MASK")),
        Node("Shape", geometry=Node("IndexedFaceSet", texCoord=Node("TextureCoordinateGenerator")))],
        format="x3d")
    with pytest.raises(ConversionError) as e:
        pyafx.dumps(s, "bt")
    assert len(e.value.problems) == 2
    assert "Shape.geometry/Box.solid" in str(e.value) and "TextureCoordinateGenerator has no MPEG-4 form" in str(e.value)
    text, warns = _bt(s, lossy=True)
    assert "solid" not in text and "TextureCoordinateGenerator" not in text
    assert any("alphaMode 'MASK'" in w for w in warns) and any("dropped" in w for w in warns)
    src = tmp_path / "s.x3dv"
    pyafx.dump(s, src)
    cmd = [sys.executable, "-m", "pyafx.cli.main", "convert", str(src), str(tmp_path / "o.bt")]
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 1 and "Traceback" not in r.stderr and "--lossy" in r.stderr and "Box.solid" in r.stderr
    r = subprocess.run(cmd + ["--lossy"], capture_output=True, text=True)
    assert r.returncode == 0 and (tmp_path / "o.bt").exists() and "warning:" in r.stderr


def test_cubicspline_is_resampled_within_tolerance():
    rng = np.random.default_rng(1)
    t = np.array([0, 0.3, 1.0, 1.2])
    tr = WeightTrack(t, rng.normal(0, 2, (4, 3, 2)), "cubicspline")
    times, vals = linear_keys(tr)
    dense = np.linspace(0, 1.2, 4001)
    lin = np.stack([np.interp(dense, times, vals[:, j]) for j in range(2)], axis=1)
    ref = np.array([tr(x) for x in dense])
    assert np.max(np.abs(lin - ref)) <= 1e-4 and len(times) < 400


def test_timeline_evaluates_the_valuator_chain():
    text = """Group { children [
      DEF M MorphShape { targetShapes [ Shape {} Shape {} ] weights [0 0] }
      DEF T TimeSensor { cycleInterval 2 }
      DEF C CoordinateInterpolator { key [0 1] keyValue [0 0 0, 1 5 5, 2 0 0, 4 5 5] }
      DEF V Valuator { Factor1 0.5 Offset1 1 }
    ] }
    ROUTE T.fraction_changed TO C.set_fraction
    ROUTE C.value_changed TO V.inMFVec3f
    ROUTE V.outMFFloat TO M.weights"""
    s = pyafx.loads(text, "bt")
    assert not s.weight_tracks   # not a chain pyafx wrote: kept as nodes, evaluated
    # t = 0.5 s: fraction 0.25 -> x = (0 + 0.25·2, 1 + 0.25·3) = (0.5, 1.75) -> 0.5 x + 1
    assert scene_at(s, 0.5).find("M").weights.tolist() == [1.25, 1.875]
    assert scene_at(s, 9).find("M").weights.tolist() == [2.0, 3.0]


@pytest.mark.parametrize("path", KHRONOS, ids=lambda p: p.stem)
@pytest.mark.parametrize("fmt", ["bt", "xmt"])
def test_gltf_to_mpeg4_to_gltf_keeps_every_animation(path, fmt, tmp_path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        src = pyafx.load(path)
        mid = tmp_path / f"x.{fmt}"
        pyafx.dump(src, mid)
        back = pyafx.load(mid)
        out = tmp_path / "y.gltf"
        pyafx.dump(back, out)
        again = pyafx.load(out)
    assert back == src
    for s in (back, again):
        assert len(s.weight_tracks) == len(src.weight_tracks)
        for a, b in zip(src.weight_tracks, s.weight_tracks):
            assert a.animation == b.animation and a.target.def_name == b.target.def_name
            assert np.array_equal(a.track.times_s, b.track.times_s)
            assert np.array_equal(a.track.values.astype(np.float32), b.track.values.astype(np.float32))
    # morphed positions at times between keys, evaluated through the MPEG-4 nodes in the file
    chain = pyafx.loads(mid.read_text().replace("PYAFX_W", "KEPT_W"), fmt)
    assert not chain.weight_tracks
    names = [b.target.def_name for b in src.weight_tracks if b.animation == src.weight_tracks[0].animation]
    if src.weight_tracks:
        assert len(chain.routes) == 3 * len(src.weight_tracks)
    end = max([b.track.duration_s for b in src.weight_tracks], default=1.0)
    for t_s in np.linspace(0, end * 1.1, 7) + 0.0123:
        for name in names:
            p_ref = evaluate(scene_at(src, t_s).find(name)).geometry.coord.point
            p_mp4 = evaluate(scene_at(chain, t_s).find(name)).geometry.coord.point
            assert np.max(np.abs(p_ref - p_mp4)) <= 2e-4


def test_fractional_command_times_are_written_exactly_with_a_warning():
    s = pyafx.loads("Group { children [ DEF M MorphShape { targetShapes [Shape {}] weights [0] } ] }\n"
                    "AT 41.5 { REPLACE M.weights BY [1] }", "bt")
    text, warns = _bt(s)
    assert "AT 41.5" in text and any("not whole milliseconds" in w for w in warns)
    assert pyafx.loads(text, "bt").commands[0].time_ms == 41.5


def test_commands_on_parts_without_mpeg4_form_are_listed_too():
    from pyafx.scene.scene import Command, CommandBlock

    s = pyafx.loads("#X3D V3.0 utf8\nTransform { children Shape { geometry DEF Q IndexedQuadSet { index [0 1 2 3] } } }",
                    "x3d")
    q = s.roots[0].children[0].geometry
    s.commands = [CommandBlock(10.0, [Command("replace_field", q, "index", None, np.array([0, 1, 2, 3]))])]
    with pytest.raises(ConversionError, match="AT 10: replace_field IndexedQuadSet 'Q'.index"):
        pyafx.dumps(s, "bt")
    text, warns = _bt(s, lossy=True)
    assert "AT 10" not in text and "coordIndex [0 1 2 3 -1]" in text and len(warns) == 1
