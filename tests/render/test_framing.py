"""A scene without a Viewpoint is framed so that its surface is seen and lit (issue 27)."""

from __future__ import annotations

import numpy as np
import pytest

import pyafx
from pyafx.examples import EXAMPLES_DIR

KHRONOS = EXAMPLES_DIR / "khronos" / "MorphPrimitivesTest" / "MorphPrimitivesTest.gltf"


def _quad(a, b, c, d) -> str:
    """One single-sided IndexedFaceSet quad (counter-clockwise seen from its front)."""
    pts = ", ".join(" ".join(str(v) for v in p) for p in (a, b, c, d))
    return ("#VRML V2.0 utf8\nShape { appearance Appearance { material Material { diffuseColor 1 1 1 } }\n"
            f"  geometry IndexedFaceSet {{ coord Coordinate {{ point [ {pts} ] }} coordIndex [ 0 1 2 3 -1 ] }} }}\n")


def _box(x, y, z) -> str:
    return ("#VRML V2.0 utf8\nShape { appearance Appearance { material Material { diffuseColor 1 1 1 } }\n"
            f"  geometry Box {{ size {x} {y} {z} }} }}\n")


def _covered_and_lit(scene, size=64):
    img = pyafx.render(scene, size=(size, size), background=(0, 0, 1, 1))
    drawn = ~np.all(np.isclose(img[..., :3], (0, 0, 1), atol=1e-3), axis=-1)
    lit = drawn & (img[..., :3].max(axis=-1) > 0.3)
    ys, xs = np.nonzero(drawn)
    span = max(np.ptp(xs) + 1, np.ptp(ys) + 1) / size if len(xs) else 0.0
    return drawn.mean(), lit.mean(), span


@pytest.mark.parametrize("text, min_cover", [
    (_quad((-2, 0, -2), (-2, 0, 2), (2, 0, 2), (2, 0, -2)), 0.15),      # a floor facing +Y, flat in y
    (_quad((-2, 0, 2), (-2, 0, -2), (2, 0, -2), (2, 0, 2)), 0.15),      # a ceiling facing -Y: seen from below
    (_box(0.3, 5, 0.3), 0.04),                                          # tall
    (_box(6, 0.3, 0.3), 0.04),                                          # long
    (_box(0.3, 0.3, 6), 0.04),                                          # long in depth
    (_box(4, 0.05, 4), 0.15),                                           # a plate
])
def test_flat_tall_and_long_models_fill_the_frame_lit(text, min_cover):
    cover, lit, span = _covered_and_lit(pyafx.loads(text))
    assert cover >= min_cover
    assert span >= 0.6                       # the longest side reaches across the frame
    assert lit >= 0.8 * cover                # the headlight reaches what is seen


def test_the_bundled_khronos_plate_is_seen_from_above_and_lit():
    scene = pyafx.load(KHRONOS)
    cover, lit, span = _covered_and_lit(scene)
    assert cover > 0.15 and lit > 0.1 and span > 0.75
    from pyafx.pipeline.prepare import choose_camera
    cam = choose_camera(scene, (64, 64))
    assert cam.position[1] > 0.1                                        # above the plate
    assert abs(cam.position[0]) > 0.05 and cam.position[2] > 0.05       # three-quarter, from the front


def test_the_camera_looks_at_the_centre_of_the_bounds():
    from pyafx.pipeline.prepare import prepare

    p = prepare(pyafx.loads("#VRML V2.0 utf8\nTransform { translation 5 -3 2 children "
                            "Shape { geometry Box { size 1 2 3 } } }"), 0.0, size=(48, 32))
    np.testing.assert_allclose(p.camera.project([(5, -3, 2)])[0, :2], (24, 16), atol=1e-6)
    xy = p.camera.project([(x, y, z) for x in (4.5, 5.5) for y in (-4, -2) for z in (0.5, 3.5)])[:, :2]
    assert xy[:, 0].min() >= 0 and xy[:, 0].max() <= 48 and xy[:, 1].min() >= 0 and xy[:, 1].max() <= 32
