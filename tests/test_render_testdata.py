"""Every scene of the bundled test data (tests/data) renders (pyafx.render), checked against an
independent projection of its geometry.

For each scene: the drawn pixels' bounding box lies inside the projected bounding
box of the geometry (vertices straight from the node arrays, primitives' boxes,
MorphShapes through M = B + Σ(Tᵢ − B)wᵢ), spans most of it, and every pixel outside
it is the background. Missing textures give a warning naming their URL; the invalid
dibr_point.bt fails with a ValidationError naming the field.
"""

from __future__ import annotations

import re
import warnings

import numpy as np
import pytest

import pyafx
from pyafx.base.errors import RenderError, ValidationError
from pyafx.pipeline.prepare import choose_camera
from pyafx.scene.timeline import scene_at

from .conftest import TESTDATA
from .render.independent import drawn_box, projected_box, world_points

SIZE = (96, 72)
BT = sorted((TESTDATA / "gpac-bt").glob("*.bt"))
X3D = sorted((TESTDATA / "x3d-multitexture").glob("*.x3dv"))
GLTF = sorted(TESTDATA.glob("gltf-morph/*/glTF*/*.gltf"))
INVALID = {"dibr_point.bt", "dibr_point.gpac-written.bt"}   # depth array shorter than its counts say
DIBR_ONLY = {"dibr_simple.bt", "dibr_simple.gpac-written.bt"}  # its tex.png / depth.png are missing


def _ids(paths):
    return [p.parent.name + "/" + p.name for p in paths]


def _missing_urls(path) -> set[str]:
    """URLs of the scene's image / movie files that are not next to it (read from the text)."""
    text = path.read_text(errors="replace")
    urls = set(re.findall(r'url\s*\[?\s*"([^"]+)"', text))
    return {u for u in urls if not (path.parent / u).resolve().is_file()}


def _background(scene) -> np.ndarray:
    for n in scene.nodes():
        if n.type_name == "Background" and len(n.get("skyColor")):
            return np.array([*n.get("skyColor")[0], 1.0], np.float32)
    return np.zeros(4, np.float32)


def _render(path):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        scene = pyafx.load(path)
        img = np.asarray(pyafx.render(scene, size=SIZE))
    return scene, img, [str(w.message) for w in caught]


@pytest.mark.parametrize("path", [p for p in BT + X3D + GLTF if p.name not in INVALID | DIBR_ONLY],
                         ids=_ids([p for p in BT + X3D + GLTF if p.name not in INVALID | DIBR_ONLY]))
def test_scene_renders_inside_its_projected_bounds(path):
    scene, img, msgs = _render(path)
    cam = choose_camera(scene, SIZE)
    bg = _background(scene)
    drawn = np.any(img != bg, axis=2)
    assert drawn.sum() > 0
    # at t = 0 glTF weight tracks already hold (SimpleMorph's first key is not its mesh weights)
    x0, y0, x1, y1 = projected_box(cam, world_points(scene_at(scene, 0.0)))
    dx0, dy0, dx1, dy1 = drawn_box(drawn)
    m = 1.5       # pixel-centre rounding and 1-px lines
    assert x0 - m <= dx0 and dx1 <= x1 + m and y0 - m <= dy0 and dy1 <= y1 + m
    # "roughly": a primitive's box projects larger than the primitive itself
    assert dx1 - dx0 >= 0.6 * (x1 - x0) and dy1 - dy0 >= 0.6 * (y1 - y0)
    outside = np.ones(drawn.shape, bool)
    outside[int(max(y0 - m, 0)):int(np.ceil(y1 + m)), int(max(x0 - m, 0)):int(np.ceil(x1 + m))] = False
    assert not drawn[outside].any()
    for url in _missing_urls(path):
        assert any(url in msg for msg in msgs), f"no warning names {url}"


def test_bt_scenes_with_missing_textures_warn_with_each_url():
    names = {p.name for p in BT if _missing_urls(p)}
    assert {"mt2.bt", "multitex.bt", "dibr_simple.bt"} <= names      # the data is as we think
    _, _, msgs = _render(TESTDATA / "gpac-bt" / "mt2.bt")
    assert any("'a.png'" in m for m in msgs) and any("'b.mp4'" in m for m in msgs)


def test_movie_texture_is_decoded_with_pyav():
    pytest.importorskip("av")
    path = TESTDATA / "x3d-multitexture" / "image_with_movie_multi_texture.x3dv"
    assert "data/test_video.avi" in path.read_text()
    _, img0, msgs = _render(path)
    assert not [m for m in msgs if "test_video" in m]        # loaded, not the fallback
    scene = pyafx.load(path)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        img1 = np.asarray(pyafx.render(scene, size=SIZE, time_s=1.0))
    assert np.abs(img1 - img0).max() > 0.05      # the movie frame changes over time


@pytest.mark.parametrize("name", sorted(DIBR_ONLY))
def test_dibr_scene_with_missing_images_is_an_error(name):
    # nothing else in the scene to draw: an empty picture is no result (issue 9)
    scene = pyafx.load(TESTDATA / "gpac-bt" / name)
    with pytest.raises(RenderError) as e:
        pyafx.render(scene, size=SIZE)
    assert "tex.png" in str(e.value) and "DepthImageV2" in str(e.value)


@pytest.mark.parametrize("name", sorted(INVALID))
def test_invalid_dibr_scene_fails_with_validation_error(name):
    scene = pyafx.load(TESTDATA / "gpac-bt" / name)
    with pytest.raises(ValidationError) as e:
        pyafx.render(scene, size=SIZE)
    msg = str(e.value)
    assert "PointTextureV2.depth" in msg and "depth array" in msg
    assert name in msg                          # file location
    assert any("depth" in str(e) for e in pyafx.check(scene).errors)   # check reports it too
