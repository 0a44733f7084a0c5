"""MPEG-4 2D scenes drawn flat in front of an orthographic camera (issue 11 item 5).

Expectations are worked by hand from the pixel-metric rule (one unit = one pixel,
origin at the image centre, y up) or the normalised rule (the width spans −1..1),
and from the Material2D colours; none is a captured render.
"""

from pathlib import Path

import numpy as np
import pytest

import pyafx
from pyafx.scene.node import Node
from pyafx.shapes.nodes2d import BEZIER_SEGMENTS, affine_2d, curve_points

from ..conftest import CORPUS

GPAC = CORPUS / "bifs"


def _iod(metric: bool, w: int, h: int) -> str:
    return (f"InitialObjectDescriptor {{ objectDescriptorID 1 esdescr [ ES_Descriptor {{ es_id 1 "
            f"decConfigDescr DecoderConfigDescriptor {{ streamType 3 decSpecificInfo BIFSConfig {{ "
            f"isCommandStream true pixelMetric {'true' if metric else 'false'} pixelWidth {w} pixelHeight {h} "
            f"}} }} }} ] }}\n")


def _shape(geom: str, mat: str = "filled TRUE emissiveColor 1 0 0") -> str:
    return f"Shape {{ appearance Appearance {{ material Material2D {{ {mat} }} }} geometry {geom} }}"


def _render(body: str, metric=True, w=40, h=30, **kw):
    s = pyafx.loads(_iod(metric, w, h) + f"OrderedGroup {{ children [ Background2D {{ backColor 0 0 1 }} {body} ] }}",
                    format="bt")
    return s, np.asarray(pyafx.render(s, **kw))


def _is(img, row, col, rgb):
    return np.allclose(img[row, col, :3], rgb, atol=1e-3)


def test_pixel_metric_puts_one_unit_on_one_pixel_with_y_up():
    # Rectangle 10×6 centred at (5, 3): x 0..10 → columns 20..29; y 0..6 → rows 9..14
    s, img = _render(f"Transform2D {{ translation 5 3 children [ {_shape('Rectangle { size 10 6 }')} ] }}")
    assert img.shape == (30, 40, 4)                      # the BIFSConfig size
    red, blue = (1, 0, 0), (0, 0, 1)
    for r, c in [(9, 20), (14, 29), (12, 25)]:
        assert _is(img, r, c, red), (r, c)
    for r, c in [(8, 25), (15, 25), (12, 19), (12, 30), (20, 10)]:
        assert _is(img, r, c, blue), (r, c)


def test_normalised_metric_spans_the_width_with_two_units():
    # 40×20 image, width 2 units → 20 px per unit; a 0.5×0.5 square → columns 15..24, rows 5..14
    _, img = _render(_shape("Rectangle { size 0.5 0.5 }"), metric=False, w=40, h=20)
    assert img.shape == (20, 40, 4)
    assert _is(img, 5, 15, (1, 0, 0)) and _is(img, 14, 24, (1, 0, 0))
    assert _is(img, 4, 20, (0, 0, 1)) and _is(img, 10, 25, (0, 0, 1)) and _is(img, 10, 14, (0, 0, 1))


def test_a_requested_size_scales_the_declared_scene_to_fit():
    # the 40×30 scene in an 80×60 image: 2 px per unit, the 10×6 rectangle at the centre
    _, img = _render(_shape("Rectangle { size 10 6 }"), size=(80, 60))
    assert _is(img, 24, 30, (1, 0, 0)) and _is(img, 35, 49, (1, 0, 0))
    assert _is(img, 23, 40, (0, 0, 1)) and _is(img, 30, 29, (0, 0, 1))


def test_transform2d_composes_center_rotation_scale_orientation():
    t = Node("Transform2D", center=[1, 0], rotationAngle=np.pi / 2)
    assert np.allclose(affine_2d(t) @ [2, 0, 1], [1, 1, 1], atol=1e-6)        # (2,0) about (1,0) by 90°
    s = Node("Transform2D", scale=[2, 1], scaleOrientation=np.pi / 2)
    assert np.allclose(affine_2d(s) @ [0, 1, 1], [0, 2, 1], atol=1e-6)        # the x scale now acts along y
    assert np.allclose(affine_2d(s) @ [1, 0, 1], [1, 0, 1], atol=1e-6)
    m = Node("TransformMatrix2D", mxx=1, mxy=2, tx=3, myx=4, myy=5, ty=6)
    assert np.allclose(affine_2d(m) @ [1, 1, 1], [6, 15, 1])
    # nested: translate 10 then rotate 90° → a point (1, 0) lands at (10, 1)
    _, img = _render("Transform2D { translation 10 0 children [ Transform2D { rotationAngle 1.5707963 "
                     "children [ Transform2D { translation 1 0 children [ " + _shape("Rectangle { size 2 2 }")
                     + " ] } ] } ] }")
    # square centred at scene (10, 1): columns 29..30, rows 13..14
    assert _is(img, 13, 29, (1, 0, 0)) and _is(img, 14, 30, (1, 0, 0)) and _is(img, 12, 29, (0, 0, 1))


def test_later_children_are_on_top_and_order_reorders():
    a = _shape("Rectangle { size 10 10 }", "filled TRUE emissiveColor 1 0 0")
    b = _shape("Rectangle { size 6 6 }", "filled TRUE emissiveColor 0 1 0")
    _, img = _render(f"OrderedGroup {{ children [ {a} {b} ] }}")
    assert _is(img, 15, 20, (0, 1, 0)) and _is(img, 11, 16, (1, 0, 0))
    _, img = _render(f"OrderedGroup {{ order [1 0] children [ {a} {b} ] }}")
    assert _is(img, 15, 20, (1, 0, 0))                  # the big red one is drawn last


def test_unfilled_material2d_outlines_and_line_properties_set_width_and_colour():
    _, img = _render(_shape("Rectangle { size 21 21 }", "filled FALSE emissiveColor 1 1 0"))
    assert _is(img, 15, 20, (0, 0, 1))                  # inside: not filled
    # the top edge y = 10.5, 1 px wide: 10..11 → screen 4..5, row 4 (its centre 4.5)
    assert _is(img, 4, 20, (1, 1, 0)) and _is(img, 5, 20, (0, 0, 1)) and _is(img, 3, 20, (0, 0, 1))
    _, img = _render(_shape("Rectangle { size 20 20 }", "filled TRUE emissiveColor 1 0 0 "
                            "lineProps LineProperties { lineColor 0 1 0 width 4 }"))
    # edge y = 10 widened to 8..12 → rows 3..6; the fill shows inside from row 7
    assert _is(img, 3, 20, (0, 1, 0)) and _is(img, 6, 20, (0, 1, 0))
    assert _is(img, 2, 20, (0, 0, 1)) and _is(img, 8, 20, (1, 0, 0))


def test_transparency_blends_over_what_is_below():
    _, img = _render(_shape("Circle { radius 8 }", "filled TRUE emissiveColor 1 0 0 transparency 0.25"))
    assert np.allclose(img[15, 20, :3], [0.75, 0, 0.25], atol=2e-3)
    assert _is(img, 15, 29, (0, 0, 1))                   # radius 8: column 29 is outside
    assert _is(img, 15, 27, (0.75, 0, 0.25))


def test_indexed_face_set_2d_face_colours_and_point_set():
    ifs = ("IndexedFaceSet2D { coord Coordinate2D { point [-10 -5 0 -5 0 5 -10 5 10 -5 10 5] } "
           "coordIndex [0 1 2 3 -1 1 4 5 2 -1] colorPerVertex FALSE color Color { color [1 1 0 0 1 1] } }")
    _, img = _render(_shape(ifs) + " " + _shape("PointSet2D { coord Coordinate2D { point [-15.5 10.5] } }",
                                                "emissiveColor 1 1 1"))
    assert _is(img, 15, 15, (1, 1, 0)) and _is(img, 15, 25, (0, 1, 1))
    assert _is(img, 4, 4, (1, 1, 1))                     # (-15.5, 10.5) → column 4.5, row 4.5


def test_curve2d_flattens_cubic_beziers_with_mirrored_next_control():
    p = np.array([[0, 0], [0, 4], [4, 4], [4, 0], [8, -4], [8, 0]], float)
    c = curve_points(p, [2, 3])[0]
    assert np.allclose(c[BEZIER_SEGMENTS // 2], (p[0] + 3 * p[1] + 3 * p[2] + p[3]) / 8)
    c1 = 2 * p[3] - p[2]                                  # mirrored control point (4, -4)
    mid = (p[3] + 3 * c1 + 3 * p[4] + p[5]) / 8
    assert np.allclose(c[BEZIER_SEGMENTS + BEZIER_SEGMENTS // 2], mid)
    assert np.allclose(c[-1], p[5]) and len(c) == 1 + 2 * BEZIER_SEGMENTS
    # moveTo starts a second piece; left-over points are lineTo
    parts = curve_points([[0, 0], [1, 0], [5, 5], [6, 5], [7, 7]], [1, 0])
    assert [q.tolist() for q in parts] == [[[0, 0], [1, 0]], [[5, 5], [6, 5], [7, 7]]]


def test_what_is_not_drawn_is_named_once():
    s, _ = _render("Form { size 10 10 children [ Layer3D { } Layer3D { } ] } "
                   + _shape("Bitmap { }") + " " + _shape("Bitmap { }"))
    w = s.warnings
    assert sum("Layer3D" in m for m in w) == 1 and sum("Bitmap" in m for m in w) == 1
    assert sum("Form" in m and "not laid out" in m for m in w) == 1


def test_text_uses_the_fill_colour():
    _, img = _render(_shape('Text { string ["I"] fontStyle FontStyle { size 24 justify ["MIDDLE" "MIDDLE"] } }',
                            "filled TRUE emissiveColor 1 1 1"), w=60, h=60)
    white = np.all(np.abs(img[..., :3] - 1) < 1e-3, axis=2)
    rows, cols = np.nonzero(white)
    assert white.sum() > 20 and abs(cols.mean() - 30) < 4 and abs(rows.mean() - 30) < 8


def test_a_3d_scene_is_not_taken_for_2d():
    s = pyafx.loads("Group { children [ Shape { geometry Box { } } Transform2D { } ] }", format="bt")
    pyafx.render(s, size=(8, 8))
    assert any("Transform2D" in m and "3D renderer" in m for m in s.warnings)


@pytest.mark.skipif(not GPAC.is_dir(), reason=f"optional GPAC testsuite corpus not found at {CORPUS} (set PYAFX_CORPUS)")
def test_gpac_material2d_scene():
    s = pyafx.load(GPAC / "bifs-2D-painting-material2D.bt")
    img = np.asarray(pyafx.render(s))
    assert img.shape == (200, 600, 4)
    # centre group: a filled 150×100 magenta Rectangle at the origin → pixel (300, 100)
    assert _is(img, 100, 300, (1, 0, 1))
    # left group (translation -180): a filled black 80×80 square inside an unfilled rectangle
    assert _is(img, 100, 120, (0, 0, 0))
    assert _is(img, 100, 60, (1, 1, 1))                  # x = -240: inside the outline, not filled
    # right group (translation 180): magenta at transparency 0.6 over the black square
    # (0.4·magenta + 0.6·black) and, beyond the square, over the white background
    assert np.allclose(img[100, 480, :3], [0.4, 0, 0.4], atol=2e-3)
    assert np.allclose(img[100, 480 + 60, :3], [1, 0.6, 1], atol=2e-3)


@pytest.mark.skipif(not GPAC.is_dir(), reason=f"optional GPAC testsuite corpus not found at {CORPUS} (set PYAFX_CORPUS)")
def test_gpac_shapes_all_draws_every_2d_geometry():
    s = pyafx.load(GPAC / "bifs-2D-shapes-all.bt")
    img = np.asarray(pyafx.render(s))
    assert not [m for m in s.warnings if "not drawn" in m]
    dark = np.all(img[..., :3] < 0.5, axis=2)
    assert 0.01 < dark.mean() < 0.2                      # outlines and text on white, not a blank page


def test_image_texture_covers_the_rectangle_upright(tmp_path):
    from PIL import Image

    im = Image.new("RGB", (8, 8), (255, 255, 255))      # bottom right white
    im.paste((255, 0, 0), (0, 0, 4, 4))                 # top left
    im.paste((0, 255, 0), (4, 0, 8, 4))                 # top right
    im.paste((0, 0, 255), (0, 4, 4, 8))                 # bottom left
    im.save(tmp_path / "quad.png")
    text = _iod(True, 40, 40) + ('OrderedGroup { children [ Shape { appearance Appearance { '
                                 'texture ImageTexture { url "quad.png" } } geometry Rectangle { size 20 20 } } ] }')
    (tmp_path / "t.bt").write_text(text)
    s = pyafx.load(tmp_path / "t.bt")
    img = np.asarray(pyafx.render(s))
    # the rectangle spans columns/rows 10..29; 12 and 27 lie well inside each quadrant
    assert _is(img, 12, 12, (1, 0, 0)) and _is(img, 12, 27, (0, 1, 0))
    assert _is(img, 27, 12, (0, 0, 1)) and _is(img, 27, 27, (1, 1, 1))


def test_bifs_config_without_pixel_metric_is_normalised():
    from pyafx.shapes.scene2d import scene_size_2d

    iod = _iod(True, 40, 20).replace("pixelMetric true ", "")
    s = pyafx.loads(iod + "OrderedGroup { children [ Transform2D { } ] }", format="bt")
    assert scene_size_2d(s) == (False, (40, 20))
    assert scene_size_2d(pyafx.loads("OrderedGroup { children [ Transform2D { } ] }", format="bt")) == (True, None)
