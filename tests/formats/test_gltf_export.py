"""glTF export keeps what pyafx draws: every geometry kind, textures, lights, cameras.

Each geometry test checks the written accessors against the node's analytic extent
and the read-back file's drawables against the source's; the look tests check the
glTF values against the glTF 2.0 / KHR extension formulas, computed here.
"""

from __future__ import annotations

import io
import json
import math
import struct
import subprocess
import warnings

import numpy as np
import pytest

import pyafx
from pyafx.formats import gltf_read, gltf_write
from pyafx.pipeline.prepare import prepare

from .test_gltf_look import cli


def _glb(text: str, **kw):
    scene = pyafx.loads(text, **kw)
    data = gltf_write.dumps(scene, format="glb")
    doc, blob = _split(data)
    return scene, data, doc, blob


def _split(data: bytes):
    n = struct.unpack_from("<I", data, 12)[0]
    doc = json.loads(data[20:20 + n])
    rest = data[20 + n:]
    blob = rest[8:] if rest else b""
    return doc, blob


def _acc(doc, blob, i):
    a = doc["accessors"][i]
    bv = doc["bufferViews"][a["bufferView"]]
    dt = {5126: "<f4", 5125: "<u4", 5123: "<u2"}[a["componentType"]]
    k = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4}[a["type"]]
    return np.frombuffer(blob, dt, a["count"] * k, bv["byteOffset"] + a.get("byteOffset", 0)).reshape(-1, k)


def _triangles(p):
    """Every drawn triangle as a sorted tuple of rounded corners (order-free comparison)."""
    out = []
    for m in p.meshes:
        t = np.round(m.positions.reshape(-1, 3, 3).astype(np.float64), 4)
        out += [tuple(sorted(map(tuple, tri))) for tri in t]
    return sorted(out)


V = "#VRML V2.0 utf8\n"
X = "#X3D V3.3 utf8\nPROFILE Full\n"
GEOMETRIES = {
    "Box": (V + "Shape { geometry Box { size 2 4 6 } }", 4, ([-1, -2, -3], [1, 2, 3])),
    "Sphere": (V + "Shape { geometry Sphere { radius 1.5 } }", 4, ([-1.5] * 3, [1.5] * 3)),
    "Cone": (V + "Shape { geometry Cone { bottomRadius 1 height 3 } }", 4, ([-1, -1.5, -1], [1, 1.5, 1])),
    "Cylinder": (V + "Shape { geometry Cylinder { radius 0.5 height 2 } }", 4, ([-0.5, -1, -0.5], [0.5, 1, 0.5])),
    "ElevationGrid": (V + "Shape { geometry ElevationGrid { xDimension 3 zDimension 2 xSpacing 1 zSpacing 2 "
                      "height [0 1 0, 0 2 0] } }", 4, ([0, 0, 0], [2, 2, 2])),
    "Extrusion": (V + "Shape { geometry Extrusion { crossSection [-1 -1, 1 -1, 1 1, -1 1, -1 -1] "
                  "spine [0 0 0, 0 3 0] } }", 4, ([-1, 0, -1], [1, 3, 1])),
    "IndexedFaceSet": (V + "Shape { geometry IndexedFaceSet { coord Coordinate { point [0 0 0, 2 0 0, 2 1 0, 0 1 0] }"
                       " coordIndex [0 1 2 3 -1] } }", 4, ([0, 0, 0], [2, 1, 0])),
    "IndexedTriangleSet": (X + "Shape { geometry IndexedTriangleSet { index [0 1 2] "
                           "coord Coordinate { point [0 0 0, 1 0 0, 0 1 0] } } }", 4, ([0, 0, 0], [1, 1, 0])),
    "IndexedQuadSet": (X + "Shape { geometry IndexedQuadSet { index [0 1 2 3] "
                       "coord Coordinate { point [0 0 0, 1 0 0, 1 1 0, 0 1 0] } } }", 4, ([0, 0, 0], [1, 1, 0])),
    "TriangleSet": (X + "Shape { geometry TriangleSet { coord Coordinate { point [0 0 0, 1 0 0, 0 1 0, "
                    "0 0 1, 1 0 1, 0 1 2] } } }", 4, ([0, 0, 0], [1, 1, 2])),
    "TriangleFanSet": (X + "Shape { geometry TriangleFanSet { fanCount [4] coord Coordinate { point "
                       "[0 0 0, 1 0 0, 1 1 0, 0 1 3] } } }", 4, ([0, 0, 0], [1, 1, 3])),
    "TriangleStripSet": (X + "Shape { geometry TriangleStripSet { stripCount [4] coord Coordinate { point "
                         "[0 0 0, 1 0 0, 0 1 0, 1 1 0] } } }", 4, ([0, 0, 0], [1, 1, 0])),
    "IndexedTriangleFanSet": (X + "Shape { geometry IndexedTriangleFanSet { index [0 1 2 3 -1] "
                              "coord Coordinate { point [0 0 0, 2 0 0, 2 1 0, 0 1 0] } } }", 4, ([0, 0, 0], [2, 1, 0])),
    "IndexedTriangleStripSet": (X + "Shape { geometry IndexedTriangleStripSet { index [0 1 3 2] "
                                "coord Coordinate { point [0 0 0, 1 0 0, 1 1 0, 0 1 0] } } }", 4, ([0, 0, 0], [1, 1, 0])),
    "Text": (V + 'Shape { geometry Text { string ["Hi"] } }', 4, None),
    "IndexedLineSet": (V + "Shape { geometry IndexedLineSet { coord Coordinate { point [0 0 0, 1 2 0, 3 0 1] } "
                       "coordIndex [0 1 2 -1] } }", 1, ([0, 0, 0], [3, 2, 1])),
    "PointSet": (V + "Shape { geometry PointSet { coord Coordinate { point [0 0 0, 1 2 3] } "
                 "color Color { color [1 0 0, 0 1 0] } } }", 0, ([0, 0, 0], [1, 2, 3])),
}


#: Triangles each geometry must make (fans and strips: n - 2 per run).
TRIANGLE_COUNTS = {"Box": 12, "IndexedFaceSet": 2, "IndexedTriangleSet": 1, "IndexedQuadSet": 2, "TriangleSet": 2,
                   "TriangleFanSet": 2, "TriangleStripSet": 2, "IndexedTriangleFanSet": 2,
                   "IndexedTriangleStripSet": 2}


@pytest.mark.parametrize("kind", sorted(GEOMETRIES))
def test_every_drawn_geometry_is_written_and_reads_back_the_same(kind):
    text, mode, extent = GEOMETRIES[kind]
    scene, data, doc, blob = _glb(text)
    prim = doc["meshes"][0]["primitives"][0]
    assert prim["mode"] == mode
    pos = doc["accessors"][prim["attributes"]["POSITION"]]
    if extent is not None:
        np.testing.assert_allclose(pos["min"], extent[0], atol=1e-5)
        np.testing.assert_allclose(pos["max"], extent[1], atol=1e-5)
    back = gltf_read.loads(data, filename="x.glb")
    a, b = prepare(scene, size=(16, 16)), prepare(back, size=(16, 16))
    if mode == 4:
        assert _triangles(a) == _triangles(b) and _triangles(a)
        want = TRIANGLE_COUNTS.get(kind)
        assert want is None or sum(m.n_triangles for m in a.meshes) == want
        for m in a.meshes:    # every front face (counter-clockwise) faces its normal
            t = m.positions.reshape(-1, 3, 3).astype(np.float64)
            face = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
            assert np.all(np.einsum("ij,ij->i", face, m.normals[::3]) >= -1e-9)
        for ma, mb in zip(a.meshes, b.meshes):    # normals: the renderer's, carried over
            key = lambda m: np.round(np.column_stack([m.positions, m.normals]), 4).tolist()  # noqa: E731
            assert sorted(map(tuple, key(ma))) == sorted(map(tuple, key(mb)))
    else:
        got = (a.lines if mode == 1 else a.points)[0], (b.lines if mode == 1 else b.points)[0]
        np.testing.assert_allclose(got[0].positions, got[1].positions, atol=1e-6)
        np.testing.assert_allclose(got[0].colors, got[1].colors, atol=1e-6)


def test_grouping_nodes_place_their_children_as_drawn():
    text = V + """Switch { whichChoice 1 choice [ Shape { geometry Box { } }
                  Transform { translation 5 0 0 children Shape { geometry Sphere { radius 0.5 } } } ] }
              LOD { range [ 1000 ] level [ Shape { geometry Cone { } } Shape { geometry Box { } } ] }
              Anchor { children Collision { children Transform { scale 2 2 2 children
                  Shape { geometry Cylinder { } } } } }"""
    scene, data, _, _ = _glb(text)
    back = gltf_read.loads(data, filename="x.glb")
    assert _triangles(prepare(scene, size=(16, 16))) == _triangles(prepare(back, size=(16, 16)))


def _png(arr_file_order: np.ndarray) -> bytes:
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(arr_file_order).save(buf, "PNG")
    return buf.getvalue()


def test_textures_are_embedded_with_their_sampler(tmp_path):
    top = np.array([[[255, 0, 0], [0, 255, 0]]], np.uint8)      # file order: row 0 is the top
    bottom = np.array([[[0, 0, 255], [255, 255, 255]]], np.uint8)
    (tmp_path / "t.png").write_bytes(_png(np.concatenate([top, bottom])))
    (tmp_path / "s.wrl").write_text(V + """Shape { appearance Appearance { material Material { }
        texture ImageTexture { url "t.png" repeatS FALSE } } geometry Box { } }""")
    scene = pyafx.load(tmp_path / "s.wrl")
    out = tmp_path / "o.glb"
    gltf_write.dump(scene, out)
    doc, blob = _split(out.read_bytes())
    assert "uri" not in doc["images"][0]                          # embedded: a .glb names no file
    bv = doc["bufferViews"][doc["images"][0]["bufferView"]]
    from PIL import Image

    img = np.asarray(Image.open(io.BytesIO(blob[bv["byteOffset"]:bv["byteOffset"] + bv["byteLength"]])))
    np.testing.assert_array_equal(img, np.concatenate([top, bottom]))
    assert doc["samplers"][0]["wrapS"] == 33071 and doc["samplers"][0]["wrapT"] == 10497
    mat = doc["materials"][doc["meshes"][0]["primitives"][0]["material"]]
    assert mat["pbrMetallicRoughness"]["baseColorTexture"]["index"] == 0
    assert "TEXCOORD_0" in doc["meshes"][0]["primitives"][0]["attributes"]
    (tmp_path / "t.png").unlink()                                  # the .glb needs no file beside it
    back = gltf_read.load(out)
    tex = back.roots[0].appearance.texture if back.roots[0].type_name == "Shape" else None
    tex = tex or next(n for n in back.nodes() if n.type_name == "PixelTexture")
    assert tex.type_name == "PixelTexture" and not tex.get("repeatS") and tex.get("repeatT")
    np.testing.assert_array_equal(tex.get("image"), np.concatenate([bottom, top]))   # VRML order
    assert gltf_read.load(out) is not None


def test_convert_to_glb_does_not_warn_about_relative_urls(tmp_path):
    (tmp_path / "t.png").write_bytes(_png(np.full((2, 2, 3), 128, np.uint8)))
    (tmp_path / "s.wrl").write_text(V + 'Shape { appearance Appearance { texture ImageTexture { url "t.png" } } '
                                    'geometry Box { } }')
    (tmp_path / "out").mkdir()
    code, out, err = cli("convert", tmp_path / "s.wrl", tmp_path / "out" / "s.glb")
    assert code == 0, err
    assert "relative URL" not in err


@pytest.mark.parametrize("fields", ["scale 2 3", "rotation 0.7", "translation 0.25 0.5 center 0.5 0.5 rotation 0.3",
                                    "scale 2 2 rotation 1.1 center 0.2 0.1"])
def test_texture_transform_becomes_khr_texture_transform(fields):
    from pyafx.shapes.appearance import transform_from_node

    text = V + f"""Shape {{ appearance Appearance {{ textureTransform TextureTransform {{ {fields} }}
        texture PixelTexture {{ image 1 1 1 0xFF }} }} geometry Box {{ }} }}"""
    scene, data, doc, _ = _glb(text)
    info = doc["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]
    khr = info["extensions"]["KHR_texture_transform"]
    assert "KHR_texture_transform" in doc["extensionsUsed"]
    # the extension: uv' = T(offset) · R(rotation) · S(scale) · uv, R = [[c, s], [-s, c]]
    c, s = math.cos(khr["rotation"]), math.sin(khr["rotation"])
    A = np.array([[c, s], [-s, c]]) @ np.diag(khr["scale"])
    vrml = transform_from_node(scene.roots[0].appearance.textureTransform)
    for st in ([0.0, 0.0], [1.0, 0.0], [0.3, 0.8]):
        want = vrml @ [st[0], st[1], 1.0]                    # VRML: t up
        uv = np.array([st[0], 1.0 - st[1]])                  # glTF: v = 1 - t
        got = A @ uv + khr["offset"]
        np.testing.assert_allclose(got, [want[0], 1.0 - want[1]], atol=1e-6)


def test_multitexture_is_its_first_stage_for_viewers_and_whole_for_pyafx():
    from pyafx.pipeline.render_scene import render

    text = V + """Shape { appearance Appearance { material Material { }
        texture MultiTexture { texture [ PixelTexture { image 1 1 3 0xFF0000 }
                                         PixelTexture { image 1 1 3 0x00FF00 } ] mode ["MODULATE" "ADD"] } }
        geometry Box { } }"""
    scene = pyafx.loads(text)
    with pytest.warns(UserWarning, match="first image stage"):
        data = gltf_write.dumps(scene, format="glb")
    doc, blob = _split(data)
    mat = doc["materials"][0]
    assert mat["pbrMetallicRoughness"]["baseColorTexture"]["index"] == 0 and len(doc["textures"]) == 2
    multi = mat["extras"]["pyafx"]["texture"]["multi"]
    src_mt = scene.roots[0].appearance.texture
    assert multi["textures"] == [0, 1] and multi["mode"] == np.asarray(src_mt.get("mode")).tolist()
    back = gltf_read.loads(data, filename="x.glb")
    mt = next(n for n in back.nodes() if n.type_name == "MultiTexture")
    assert [t.get("image").reshape(-1).tolist() for t in mt.get("texture")] == [[255, 0, 0], [0, 255, 0]]
    assert np.asarray(mt.get("mode")).tolist() == np.asarray(src_mt.get("mode")).tolist()
    a, b = render(scene, size=(24, 24)), render(back, size=(24, 24))
    np.testing.assert_allclose(np.asarray(b), np.asarray(a), atol=1e-6)


def test_vertex_colours_are_written():
    text = V + """Shape { geometry IndexedFaceSet { coord Coordinate { point [0 0 0, 1 0 0, 0 1 0] }
        color Color { color [1 0 0, 0 1 0, 0 0 1] } coordIndex [0 1 2 -1] } }"""
    _, _, doc, blob = _glb(text)
    prim = doc["meshes"][0]["primitives"][0]
    pos = _acc(doc, blob, prim["attributes"]["POSITION"])
    col = _acc(doc, blob, prim["attributes"]["COLOR_0"])
    want = {(0, 0, 0): (1, 0, 0), (1, 0, 0): (0, 1, 0), (0, 1, 0): (0, 0, 1)}
    assert {tuple(p): tuple(c) for p, c in zip(pos.tolist(), col.tolist())} == want


def _rotate(q, v):
    """Rotate v by the unit quaternion q = (x, y, z, w): v + 2w(u×v) + 2u×(u×v)."""
    u, w = np.asarray(q[:3], np.float64), float(q[3])
    v = np.asarray(v, np.float64)
    return v + 2 * w * np.cross(u, v) + 2 * np.cross(u, np.cross(u, v))


def test_lights_become_khr_lights_punctual_and_read_back():
    text = V + """DirectionalLight { direction 1 0 0 color 1 0.5 0 intensity 0.8 }
        PointLight { location 1 2 3 radius 7 attenuation 1 0.5 0 ambientIntensity 0.3 }
        SpotLight { location 0 4 0 direction 0 -1 0 cutOffAngle 0.6 beamWidth 0.4 }
        Shape { appearance Appearance { material Material { } } geometry Sphere { } }"""
    scene, data, doc, _ = _glb(text)
    lights = doc["extensions"]["KHR_lights_punctual"]["lights"]
    assert [li["type"] for li in lights] == ["directional", "point", "spot"]
    assert lights[0]["color"] == [1.0, 0.5, 0.0] and lights[0]["intensity"] == pytest.approx(0.8)
    assert lights[1]["range"] == 7.0
    assert lights[2]["spot"]["outerConeAngle"] == pytest.approx(0.6)
    assert lights[2]["spot"]["innerConeAngle"] == pytest.approx(0.4)
    holders = {n["extensions"]["KHR_lights_punctual"]["light"]: n for n in doc["nodes"] if "extensions" in n}
    np.testing.assert_allclose(_rotate(holders[0]["rotation"], [0, 0, -1]), [1, 0, 0], atol=1e-7)
    np.testing.assert_allclose(holders[1]["translation"], [1, 2, 3])
    np.testing.assert_allclose(_rotate(holders[2]["rotation"], [0, 0, -1]), [0, -1, 0], atol=1e-7)
    back = gltf_read.loads(data, filename="x.glb")
    a, b = prepare(scene, size=(16, 16)).lights, prepare(back, size=(16, 16)).lights
    assert [type(x).__name__ for x in a] == [type(x).__name__ for x in b]
    for la, lb in zip(a, b):
        for k, va in vars(la).items():
            np.testing.assert_allclose(np.asarray(getattr(lb, k), np.float64), np.asarray(va, np.float64),
                                       atol=1e-6, err_msg=k)


def test_viewpoints_become_cameras_and_read_back():
    text = V + """DEF FRONT Viewpoint { position 1 2 9 orientation 0 1 0 0.4 fieldOfView 0.6 }
        Shape { geometry Box { } }"""
    scene, data, doc, _ = _glb(text)
    cam = doc["cameras"][0]
    assert cam["type"] == "perspective" and cam["perspective"]["yfov"] == pytest.approx(0.6)
    node = next(n for n in doc["nodes"] if "camera" in n)
    assert node["translation"] == [1.0, 2.0, 9.0] and node["name"] == "FRONT"
    np.testing.assert_allclose(_rotate(node["rotation"], [0, 0, -1]), [-math.sin(0.4), 0, -math.cos(0.4)],
                               atol=1e-7)
    back = gltf_read.loads(data, filename="x.glb")
    ca, cb = prepare(scene, size=(32, 32)).camera, prepare(back, size=(32, 32)).camera
    np.testing.assert_allclose(cb.position, ca.position, atol=1e-6)
    np.testing.assert_allclose(cb.view_matrix(), ca.view_matrix(), atol=1e-6)
    assert cb.fov_rad == pytest.approx(ca.fov_rad) == pytest.approx(0.6)


def test_background_fog_and_headlight_travel_in_the_scene_extras():
    text = V + """Background { skyColor 0.1 0.2 0.3 } NavigationInfo { headlight FALSE }
        Fog { color 1 1 1 visibilityRange 20 } Shape { geometry Box { } }"""
    scene, data, doc, _ = _glb(text)
    px = doc["scenes"][0]["extras"]["pyafx"]
    assert px["NavigationInfo"]["headlight"] is False
    back = prepare(gltf_read.loads(data, filename="x.glb"), size=(8, 8))
    assert back.headlight is False and back.background[:3] == pytest.approx((0.1, 0.2, 0.3))
    assert back.fog is not None and back.fog[1] == pytest.approx(20)


def test_unlit_shapes_stay_unlit():
    _, data, doc, _ = _glb(V + "Shape { geometry Box { } }")
    mat = doc["materials"][0]
    assert "KHR_materials_unlit" in mat["extensions"]
    assert prepare(gltf_read.loads(data, filename="x.glb"), size=(8, 8)).meshes[0].material is None


def test_colour_morph_target_leaving_0_1_is_named_with_its_clamp():
    base = struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0)
    col = struct.pack("<9f", *[0.5] * 9)
    delta = struct.pack("<9f", *[0.6, 0, 0] * 3)
    pos_delta = struct.pack("<9f", *[0.0] * 9)
    blob = base + col + delta + pos_delta
    import base64

    acc = lambda off, mn=None: {"bufferView": 0, "byteOffset": off, "componentType": 5126, "count": 3,  # noqa: E731
                                "type": "VEC3", **({"min": mn[0], "max": mn[1]} if mn else {})}
    doc = {"asset": {"version": "2.0"}, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
           "meshes": [{"name": "GLOW", "weights": [1.0], "extras": {"targetNames": ["HOT"]},
                       "primitives": [{"attributes": {"POSITION": 0, "COLOR_0": 1},
                                       "targets": [{"POSITION": 3, "COLOR_0": 2}]}]}],
           "accessors": [acc(0, ([0, 0, 0], [1, 1, 0])), acc(36), acc(72), acc(108, ([0, 0, 0], [0, 0, 0]))],
           "bufferViews": [{"buffer": 0, "byteLength": len(blob)}],
           "buffers": [{"byteLength": len(blob),
                        "uri": "data:application/octet-stream;base64," + base64.b64encode(blob).decode()}]}
    with pytest.warns(UserWarning) as rec:
        gltf_read.loads(json.dumps(doc).encode(), filename="glow.gltf")
    msgs = [str(w.message) for w in rec if "COLOR_0" in str(w.message)]
    assert msgs and "GLOW" in msgs[0] and "HOT" in msgs[0] and "0.1" in msgs[0]


def test_a_scene_of_every_kind_passes_the_khronos_validator(tmp_path):
    from .test_gltf import RUNNER, _validator

    pkg = _validator()
    (tmp_path / "t.png").write_bytes(_png(np.full((4, 4, 4), 200, np.uint8)))
    body = "\n".join(t.split("\n", 1)[1] for k, (t, _, _) in GEOMETRIES.items() if not t.startswith("#X3D"))
    (tmp_path / "s.wrl").write_text(V + body + """
        DirectionalLight { direction 0 -1 0 } SpotLight { } Viewpoint { position 0 0 12 }
        Shape { appearance Appearance { material Material { transparency 0.5 }
            textureTransform TextureTransform { rotation 0.5 }
            texture ImageTexture { url "t.png" } } geometry Sphere { } }""")
    runner = tmp_path / "run.js"
    runner.write_text(RUNNER)
    for ext in (".glb", ".gltf"):
        out = tmp_path / ("s" + ext)
        gltf_write.dump(pyafx.load(tmp_path / "s.wrl"), out)
        res = subprocess.run(["node", str(runner), str(pkg), str(out)], capture_output=True, text=True, timeout=120)
        assert res.returncode == 0, res.stderr
        issues = json.loads(res.stdout)
        assert issues["numErrors"] == 0, [m for m in issues["messages"] if m["severity"] == 0][:5]


def test_a_scale_along_turned_axes_keeps_its_shear():
    # T·C·R·SR·S·SR⁻¹·C⁻¹ with a non-uniform S has no T·R·S form: nested nodes hold it
    text = V + """Transform { translation 1 2 3 rotation 0 1 0 0.3 center 0.5 0 0 scale 0.5 2 1
        scaleOrientation 1 0 0 0.4 children Shape { geometry Box { } } }"""
    scene, data, doc, _ = _glb(text)
    assert len(doc["nodes"]) == 4
    back = gltf_read.loads(data, filename="x.glb")
    assert _triangles(prepare(scene, size=(16, 16))) == _triangles(prepare(back, size=(16, 16)))



def test_foreign_unlit_material_draws_its_base_colour_unlit():
    from pyafx.pipeline.render_scene import render

    # turned 0.7 rad, so a lit face would be darker (cos 0.7 = 0.76) than the base colour
    _, data, doc, blob = _glb(V + "Transform { rotation 0 1 0 0.7 children Shape { appearance Appearance { "
                                  "material Material { diffuseColor 0.2 0.6 0.4 } } geometry Box { } } }")
    doc["materials"][0] = {"pbrMetallicRoughness": {"baseColorFactor": [0.2, 0.6, 0.4, 1.0]},
                           "extensions": {"KHR_materials_unlit": {}}}
    doc["extensionsUsed"] = ["KHR_materials_unlit"]
    doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + __import__("base64").b64encode(blob).decode()
    img = np.asarray(render(gltf_read.loads(json.dumps(doc).encode(), filename="u.gltf"), size=(16, 16)))
    np.testing.assert_allclose(img[8, 8, :3], [0.2, 0.6, 0.4], atol=2 / 255)   # lights do not change it


def test_a_bad_embedded_image_is_a_format_error_with_its_place():
    _, data, doc, blob = _glb(V + "Shape { appearance Appearance { texture PixelTexture { image 1 1 1 0x80 } } "
                                  "geometry Box { } }")
    doc["images"][0] = {"uri": "data:image/png;base64,AAAA"}
    doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + __import__("base64").b64encode(blob).decode()
    with pytest.raises(pyafx.base.errors.FormatError, match=r"images\[0\]"):
        gltf_read.loads(json.dumps(doc).encode(), filename="bad.gltf")
