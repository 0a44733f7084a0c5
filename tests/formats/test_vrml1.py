"""VRML 1.0 read by conversion to VRML97: renders of hand-written files whose pixels
follow from the camera by hand, and the converted node structure."""

from __future__ import annotations

import math

import numpy as np
import pytest

import pyafx
from pyafx.base.errors import ParseError
from tests.conftest import TESTDATA, require_data

DATA = TESTDATA / "vrml1"
H = "#VRML V1.0 ascii\n"


def _col_row(x, y, z, cam_z, size=64, height_angle=0.785398):
    """The pixel a point lands on for a camera on +Z looking down -Z (fov across the image)."""
    k = size / 2 / ((cam_z - z) * math.tan(height_angle / 2))
    return round(size / 2 + x * k - 0.5), round(size / 2 - y * k - 0.5)


def _render(name):
    scene = pyafx.load(require_data(DATA / name))
    return scene, np.asarray(pyafx.render(scene, size=(64, 64)))[..., :3]


def _is(px, rgb, tol=0.2):
    """``px`` has the hue of ``rgb``: the channels ``rgb`` lacks stay dark, the others bright."""
    px = np.asarray(px)
    want = np.asarray(rgb, float)
    return bool(np.all(px[want == 0] < tol) and np.all(px[want > 0] > 0.5))


def test_per_face_material_binding():
    _, img = _render("per_face.wrl")
    c, r = _col_row(-1, 0, 0, 5)
    assert _is(img[r, c], (1, 0, 0)), img[r, c]
    c, r = _col_row(1, 0, 0, 5)
    assert _is(img[r, c], (0, 0, 1)), img[r, c]
    # PER_FACE_INDEXED: materialIndex [1, 0] swaps them on the lower strip
    c, r = _col_row(-1, -1.5, 0, 5)
    assert _is(img[r, c], (0, 0, 1)), img[r, c]
    c, r = _col_row(1, -1.5, 0, 5)
    assert _is(img[r, c], (1, 0, 0)), img[r, c]
    assert img[2, 2].max() < 0.05                        # background


def test_inherited_texture_reaches_the_nested_separator():
    scene, img = _render("inherited_texture.wrl")
    # the left cube (x in [-2.25, -0.25], front at z = 0.05) shows the 4x1 texture:
    # s = 0.25 is red, s = 0.75 blue (its own green Material is replaced by the texture)
    c, r = _col_row(-2.25 + 0.5, 0, 0.05, 6)
    assert _is(img[r, c], (1, 0, 0)), img[r, c]
    c, r = _col_row(-2.25 + 1.5, 0, 0.05, 6)
    assert _is(img[r, c], (0, 0, 1)), img[r, c]
    # the right cube: the empty Texture2 removed the texture, and the nested
    # Separator's green went with it: the default grey material (0.8 0.8 0.8)
    c, r = _col_row(1.25, 0, 0.05, 6)
    px = img[r, c]
    assert px.min() > 0.4 and px.max() - px.min() < 0.05, px
    shapes = [n for n in scene.nodes() if n.type_name == "Shape"]
    assert shapes[0].appearance.texture.type_name == "PixelTexture"
    assert shapes[0].appearance.texture.image.shape == (1, 4, 3)
    assert shapes[1].appearance.texture is None


def test_nested_separator_restores_state():
    _, img = _render("separator_restore.wrl")
    for x, rgb in ((-1.5, (1, 0, 0)), (0, (0, 1, 0)), (1.5, (1, 0, 0))):
        c, r = _col_row(x, 0, 0.5, 6)
        assert _is(img[r, c], rgb), (x, img[r, c])
    # between the cubes: background
    c, r = _col_row(-0.75, 0, 0.5, 6)
    assert img[r, c].max() < 0.05


@pytest.mark.parametrize("name", ["per_face.wrl", "inherited_texture.wrl", "separator_restore.wrl"])
def test_written_back_as_vrml97_renders_the_same(name):
    scene, img = _render(name)
    text = pyafx.dumps(scene, "wrl")
    assert text.startswith("#VRML V2.0 utf8")
    again = pyafx.loads(text, "wrl")
    img2 = np.asarray(pyafx.render(again, size=(64, 64)))[..., :3]
    assert np.abs(img - img2).max() < 1e-5


def _convert(body: str):
    return pyafx.loads(H + body, "wrl")


def test_cameras_lights_and_groups():
    s = _convert("""
DEF CAM PerspectiveCamera { position 1 2 3 orientation 0 1 0 0.5 heightAngle 0.5 }
OrthographicCamera { height 4 focalDistance 2 }
DirectionalLight { direction 0 -1 0 intensity 0.5 color 1 0 0 }
PointLight { location 0 5 0 on FALSE }
SpotLight { cutOffAngle 0.3 }
Switch { whichChild 1 Cube { } Sphere { } }
LOD { range [ 10 ] Sphere { } Cube { } }
WWWInline { name "part.wrl" bboxSize 1 2 3 }
WWWAnchor { name "http://example.org/" description "there" Cone { parts BOTTOM } }
""")
    types = [n.type_name for n in s.roots]
    assert types == ["Viewpoint", "Viewpoint", "DirectionalLight", "PointLight", "SpotLight",
                     "Switch", "LOD", "Inline", "Anchor"]
    vp, ortho, dl, pl, sl, sw, lod, inl, anc = s.roots
    assert vp.def_name == "CAM" and vp.position.tolist() == [1, 2, 3] and vp.fieldOfView == pytest.approx(0.5)
    assert ortho.fieldOfView == pytest.approx(2 * math.atan(1.0))    # height 4 at distance 2
    assert dl.direction.tolist() == [0, -1, 0] and dl.intensity == 0.5 and dl.color.tolist() == [1, 0, 0]
    assert pl.get("location").tolist() == [0, 5, 0] and pl.on is False
    assert sl.cutOffAngle == pytest.approx(0.3)
    assert sw.whichChoice == 1 and [c.geometry.type_name for c in sw.choice] == ["Box", "Sphere"]
    assert lod.range.tolist() == [10] and [c.geometry.type_name for c in lod.level] == ["Sphere", "Box"]
    assert list(inl.url) == ["part.wrl"] and inl.bboxSize.tolist() == [1, 2, 3]
    assert list(anc.url) == ["http://example.org/"] and anc.description == "there"
    cone = anc.children[0].geometry
    assert cone.bottom is True and cone.side is False


def test_shapes_lines_points_text():
    s = _convert("""
Separator {
  Coordinate3 { point [ 0 0 0, 1 0 0, 1 1 0, 0 1 0 ] }
  Material { diffuseColor 0 1 0 }
  IndexedLineSet { coordIndex [ 0, 1, 2, -1 ] }
  PointSet { startIndex 1 numPoints 2 }
  FontStyle { size 2 family SANS style BOLD }
  AsciiText { string [ "one", "two" ] justification CENTER spacing 1.5 }
  Cylinder { parts (SIDES | TOP) radius 0.5 }
  ShapeHints { vertexOrdering CLOCKWISE shapeType SOLID faceType UNKNOWN_FACE_TYPE creaseAngle 1 }
  IndexedFaceSet { coordIndex [ 0, 1, 2, 3, -1 ] }
}
""")
    ils, ps, text, cyl, ifs = [c for c in s.roots[0].children]
    assert ils.geometry.type_name == "IndexedLineSet"
    assert ils.appearance.material.emissiveColor.tolist() == [0, 1, 0]   # unlit lines in the colour
    assert ps.geometry.coord.point.tolist() == [[1, 0, 0], [1, 1, 0]]
    fs = text.geometry.fontStyle
    assert list(text.geometry.string) == ["one", "two"]
    assert (fs.size, list(fs.family), fs.style, list(fs.justify), fs.spacing) == (2, ["SANS"], "BOLD", ["MIDDLE"], 1.5)
    g = cyl.geometry
    assert (g.side, g.top, g.bottom, g.radius) == (True, True, False, 0.5)
    g = ifs.geometry
    assert (g.ccw, g.solid, g.convex, g.creaseAngle) == (False, True, False, 1.0)


def test_matrix_transform_is_decomposed():
    # row-vector matrix: scale 2, then 90 degrees about +Z, then translate (1 2 3)
    s = _convert("MatrixTransform { matrix 0 2 0 0  -2 0 0 0  0 0 2 0  1 2 3 1 } Sphere { }")
    t = s.roots[0]
    assert t.translation.tolist() == [1, 2, 3]
    assert np.allclose(t.scale, [2, 2, 2])
    axis_angle = t.rotation
    assert np.allclose(axis_angle[:3], [0, 0, 1]) and axis_angle[3] == pytest.approx(math.pi / 2)
    assert t.children[0].geometry.type_name == "Sphere"


def test_use_takes_the_state_where_it_stands():
    s = _convert("""
Separator {
  Material { diffuseColor 1 0 0 }
  DEF BALL Sphere { }
  Material { diffuseColor 0 0 1 }
  USE BALL
}
""")
    a, b = s.roots[0].children
    assert a.def_name == "BALL" and b.def_name is None
    assert a.appearance.material.diffuseColor.tolist() == [1, 0, 0]
    assert b.appearance.material.diffuseColor.tolist() == [0, 0, 1]


def test_unknown_nodes_warn_with_their_place_and_errors_are_located():
    s = _convert("Separator {\n  Frobnicate { x 1 }\n  Cube { }\n}\n")
    assert [c.geometry.type_name for c in s.roots[0].children] == ["Box"]
    assert any(":3:3: VRML 1.0 node Frobnicate" in w for w in s.warnings)
    with pytest.raises(ParseError, match=r":2:1: USE 'NOPE'"):
        _convert("USE NOPE\n")
    with pytest.raises(ParseError, match=r"Coordinate3: expected a multiple of 3 numbers"):
        _convert("Coordinate3 { point [ 0 0 ] }\n")


def test_texture_file_and_wwwinline_of_another_vrml1_file(tmp_path):
    from PIL import Image

    Image.new("RGB", (8, 8), (0, 0, 255)).save(tmp_path / "blue.png")
    (tmp_path / "part.wrl").write_text(H + 'Separator { Texture2 { filename "blue.png" } Cube { } }\n')
    (tmp_path / "main.wrl").write_text(H + 'Separator { PerspectiveCamera { position 0 0 6 } '
                                           'WWWInline { name "part.wrl" } }\n')
    img = np.asarray(pyafx.render(pyafx.load(tmp_path / "main.wrl"), size=(32, 32)))
    assert _is(img[16, 16, :3], (0, 0, 1)), img[16, 16]


def test_deep_nesting_is_refused_with_a_place_not_a_crash():
    assert pyafx.loads(H + "Separator { " * 150 + "Cube { }" + " }" * 150, "wrl").roots
    with pytest.raises(ParseError, match="nested deeper than"):
        pyafx.loads(H + "Separator { " * 160 + " }" * 160, "wrl")


@pytest.mark.parametrize("turn, rgb", [(0.0, (1, 0, 0)), (1.5707963, (0, 0, 1)), (-1.5707963, (1, 1, 0))])
def test_cube_per_face_material_in_vrml1_face_order(turn, rgb):
    # VRML 1.0 order: front, back, left, right, top, bottom; a quarter turn about +Y
    # brings the left face (-X) to the front, the opposite turn the right face
    s = _convert(f"""Separator {{
  PerspectiveCamera {{ position 0 0 6 }}
  Material {{ diffuseColor [ 1 0 0, 0 1 0, 0 0 1, 1 1 0, 1 0 1, 0 1 1 ] }}
  MaterialBinding {{ value PER_FACE }}
  Rotation {{ rotation 0 1 0 {turn} }}
  Cube {{ }}
}}""")
    img = np.asarray(pyafx.render(s, size=(32, 32)))[..., :3]
    assert _is(img[16, 16], rgb), img[16, 16]
