"""Bad geometry and appearance input through pyafx.render: skipped, warned about or
refused with a clear error — never a crash.

Known answers: pixel counts against the projected area of the valid faces
(shoelace formula on Camera.project), colours from the VRML97 lighting of a face
seen head-on (headlight: N·L = 1, no ambient).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import pyafx
from pyafx.base.errors import ValidationError
from pyafx.draw.camera import Camera
from pyafx.scene.node import Node

from .independent import polygon_area

HEAD = "#VRML V2.0 utf8\n"
W = H = 64
CAM = Camera(position=(0.0, 0.0, 5.0), fov_rad=0.8, width_px=W, height_px=H)
TRI = np.array([[-1, -1, 0], [1, -1, 0], [0, 1, 0]], float)


def render(scene):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        img = np.asarray(pyafx.render(scene, camera=CAM))
    return img, [str(w.message) for w in caught]


def tri_pixels() -> float:
    return polygon_area(CAM.project(TRI)[:, :2])


def ifs(points, coord_index, **fields) -> Node:
    return Node("Shape", geometry=Node("IndexedFaceSet", coord=Node("Coordinate", point=np.asarray(points, np.float32)),
                                       coordIndex=coord_index, **fields))


def test_degenerate_and_zero_area_faces_are_skipped():
    pts = np.vstack([TRI, [[2, 0, 0], [3, 0, 0]]])       # 3, 4 lie on a line with 1
    faces = [0, 1, 2, -1,            # the one real face
             0, 0, 1, -1,            # repeated corner: zero area
             1, 3, 4, -1,            # collinear: zero area
             2, 3, -1,               # two corners: not a face
             4, -1]                  # one corner
    img, msgs = render(pyafx.Scene(roots=[ifs(pts, faces)]))
    drawn = int((img[..., 3] > 0).sum())
    assert abs(drawn - tri_pixels()) <= 0.05 * tri_pixels()
    assert np.isfinite(img).all()


def test_nan_coordinates_skip_their_faces():
    pts = np.vstack([TRI, [[np.nan, 0, 0], [0, np.inf, 0]]])
    faces = [0, 1, 2, -1, 0, 3, 2, -1, 4, 1, 2, -1]
    scene = pyafx.Scene(roots=[ifs(pts, faces)])
    assert not pyafx.check(scene).ok                   # check says so
    img, _ = render(scene)
    drawn = int((img[..., 3] > 0).sum())
    assert abs(drawn - tri_pixels()) <= 0.05 * tri_pixels()
    assert np.isfinite(img).all()


@pytest.mark.parametrize("geometry, field, pos, value", [
    ("IndexedFaceSet", "coordIndex", 2, 5),
    ("IndexedFaceSet", "coordIndex", 2, -3),            # only -1 separates
    ("IndexedLineSet", "coordIndex", 2, 7),
])
def test_index_out_of_range_is_a_validation_error_naming_node_and_index(geometry, field, pos, value):
    idx = [0, 1, value, -1]
    text = (HEAD + f"Shape {{ geometry DEF BAD {geometry} {{\n coord Coordinate {{ point [0 0 0, 1 0 0, 1 1 0] }}\n"
            f" {field} [{' '.join(map(str, idx))}] }} }}\n")
    scene = pyafx.loads(text)
    reported = [str(e) for e in pyafx.check(scene).errors]
    assert any(f"{field}[{pos}] = {value}" in e or f"value {value}" in e for e in reported)
    with pytest.raises(ValidationError) as e:
        pyafx.render(scene, camera=CAM)
    msg = str(e.value)
    assert f"{geometry} 'BAD'" in msg and f"{field}[{pos}] = {value}" in msg
    assert msg.startswith("<string>:4:")               # the line of the index field


def test_colour_index_out_of_range_names_the_node():
    scene = pyafx.loads(HEAD + "Shape { geometry DEF C IndexedFaceSet { coord Coordinate { point "
                        "[0 0 0, 1 0 0, 1 1 0] } coordIndex [0 1 2] colorPerVertex FALSE "
                        "color Color { color [1 0 0] } colorIndex [4] } }")
    with pytest.raises(ValidationError, match=r"IndexedFaceSet 'C'.*index 4"):
        pyafx.render(scene, camera=CAM)


def test_texture_that_fails_to_load_warns_with_url_and_draws_untextured(tmp_path):
    (tmp_path / "broken.png").write_bytes(b"not a png")
    for url in ("missing_texture.png", "broken.png"):
        path = tmp_path / "s.wrl"
        path.write_text(HEAD + f'Shape {{ appearance Appearance {{ material Material {{ diffuseColor 1 0 0 }}\n'
                        f'texture ImageTexture {{ url "{url}" }} }}\n'
                        'geometry IndexedFaceSet { coord Coordinate { point [-1 -1 0, 1 -1 0, 0 1 0] } '
                        'coordIndex [0 1 2] } }\n')
        img, msgs = render(pyafx.load(path))
        assert any(url in m for m in msgs), msgs
        # untextured, lit head-on by the headlight: exactly the diffuse colour
        np.testing.assert_allclose(img[H // 2, W // 2], [1, 0, 0, 1], atol=1e-3)


def test_multitexture_with_more_modes_than_textures():
    scene = pyafx.loads(HEAD + "Shape { appearance Appearance { texture MultiTexture {\n"
                        " mode [0 4 4] texture [ PixelTexture { image 1 1 3 0xFF0000 } ] } }\n"
                        " geometry IndexedFaceSet { coord Coordinate { point [-1 -1 0, 1 -1 0, 0 1 0] } "
                        "coordIndex [0 1 2] } }\n")
    assert any("mode" in str(e) and "3 entries for 1 texture" in str(e) for e in pyafx.check(scene).errors)
    img, _ = render(scene)
    # stage 0: MODULATE red × unlit white = red; two extra ADD stages (with nothing
    # to add) would have made it white
    np.testing.assert_allclose(img[H // 2, W // 2], [1, 0, 0, 1], atol=1e-3)
