"""The GPAC-accepted scenes dibr_*.bt (their images are generated next to a copy)."""

from __future__ import annotations

import shutil

import numpy as np
import pytest

import pyafx
import pyafx.dibr
from pyafx.base.errors import ValidationError
from pyafx.media.images import save_image

from .analytic import Cam, encode_depth, hit_sphere

from ..conftest import TESTDATA, needs_testdata

GPAC = TESTDATA / "gpac-bt"
pytestmark = needs_testdata


def test_dibr_simple_decodes_with_generated_images(tmp_path):
    shutil.copy(GPAC / "dibr_simple.bt", tmp_path)
    # the scene's camera: position 0 0 20, orientation 0 1 0 0.5, fov 0.5 0.6, planes 1..50
    cam = Cam((0, 0, 20), (0, 1, 0), 0.5, (0.5, 0.6), 1.0, 50.0, False, 40, 48)
    o, d = cam.rays()
    centre = (-20 * np.sin(0.5) * 0.8, 0.0, 20 - 20 * np.cos(0.5) * 0.8)   # on the view axis
    t, _ = hit_sphere(o, d, centre, 2.5)
    depth = encode_depth(t, cam, 255, np.uint8)[..., None]
    save_image(tmp_path / "depth.png", depth)
    save_image(tmp_path / "tex.png", np.full((cam.H, cam.W, 3), (200, 100, 50), np.uint8))
    scene = pyafx.load(tmp_path / "dibr_simple.bt")
    objects = pyafx.dibr.decode_objects(scene)
    assert [g for g, _ in objects] == ["Group"]
    s = objects[0][1]
    assert len(s) == int((depth > 0).sum()) > 100
    err = np.abs(np.linalg.norm(s.positions - np.asarray(centre), axis=1) - 2.5)
    assert err.max() <= cam.quantum(255) + 1e-4
    np.testing.assert_allclose(s.colors[0], [200 / 255, 100 / 255, 50 / 255, 1], atol=1e-6)
    info = pyafx.dibr.describe_depth_image(scene.find("DI1"), scene)
    assert info["resolution"] == "40x48" and info["valid_samples"] == len(s)


def test_dibr_simple_without_images_names_the_field(tmp_path):
    shutil.copy(GPAC / "dibr_simple.bt", tmp_path)
    scene = pyafx.load(tmp_path / "dibr_simple.bt")
    with pytest.raises(pyafx.PyafxError, match="tex.png") as e:
        pyafx.dibr.decode(scene)
    assert e.value.path == "Group.children[0]/DepthImageV2 'DI1'.diTexture/SimpleTextureV2.texture"
    info = pyafx.dibr.describe_depth_image(scene.find("DI1"), scene)
    assert "tex.png" in info["decode_error"]


def test_dibr_point_depth_array_inconsistent_is_rejected():
    scene = pyafx.load(GPAC / "dibr_point.bt")
    with pytest.raises(ValidationError) as e:
        pyafx.dibr.decode(scene)
    assert e.value.path == "Group.children[0]/DepthImageV2.diTexture/PointTextureV2.depth"
    assert "ends early: pixel (1, 0) of 2x2" in e.value.message
