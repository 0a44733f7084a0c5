"""The one preparation path (pyafx/pipeline/prepare.py) and the one texture cache."""

from __future__ import annotations

import builtins
import warnings
from pathlib import Path

import numpy as np
import pytest

import pyafx
from pyafx.examples import EXAMPLES_DIR
from pyafx.pipeline.prepare import choose_camera, prepare

TORUS = EXAMPLES_DIR / "dibr_boxtexture_torus.bt"


@pytest.fixture
def png_opens(monkeypatch):
    """Counts every opening of a .png file (Pillow and our own readers use open())."""
    opened: list[str] = []
    real_open, real_path_open = builtins.open, Path.open

    def counting(file, *a, **k):
        if str(file).lower().endswith(".png"):
            opened.append(Path(str(file)).name)
        return real_open(file, *a, **k)

    def counting_path(self, *a, **k):
        if self.suffix.lower() == ".png":
            opened.append(self.name)
        return real_path_open(self, *a, **k)

    monkeypatch.setattr(builtins, "open", counting)
    monkeypatch.setattr(Path, "open", counting_path)
    return opened


def test_a_shared_texture_cache_reads_the_torus_pngs_once(png_opens):
    scene = pyafx.load(TORUS)
    n_files = len(list(EXAMPLES_DIR.glob("torus_*.png")))
    assert n_files == 18
    cache: dict = {}
    first = pyafx.render(scene, size=(24, 24), texture_cache=cache)
    assert sorted(set(png_opens)) == sorted(p.name for p in EXAMPLES_DIR.glob("torus_*.png"))
    png_opens.clear()
    second = pyafx.render(scene, size=(24, 24), time_s=0.5, texture_cache=cache)
    assert png_opens == []                       # the second frame opens no PNG at all
    np.testing.assert_array_equal(first, second)  # nothing in the torus moves
    png_opens.clear()
    pyafx.render(scene, size=(24, 24), texture_cache={})
    assert len(png_opens) >= n_files              # a fresh cache reads them all again


def test_an_orbit_animation_reads_the_pngs_only_for_its_first_preparation(png_opens, tmp_path):
    from pyafx.pipeline.animation import animate

    scene = pyafx.load(TORUS)
    pyafx.render(scene, size=(16, 16), texture_cache={})
    one_frame = list(png_opens)              # header reads + decodes of the 18 files, once
    png_opens.clear()
    n = animate(scene, tmp_path / "o.gif", duration_s=0.25, fps=12, orbit=True, size=(16, 16))
    assert n == 3
    # the orbit's camera and bounds and all three frames come through one cache, so the
    # whole animation reads what one frame reads (before prepare.py the orbit decoded
    # the DIBR a second and a third time, and every frame re-read the 18 PNGs)
    assert sorted(png_opens) == sorted(one_frame)
    assert set(one_frame) == {p.name for p in EXAMPLES_DIR.glob("torus_*.png")}


def test_prepare_bounds_and_camera_match_an_independent_decode():
    scene = pyafx.load(TORUS)
    p = prepare(scene, 0.0, size=(40, 30))
    surfels = pyafx.dibr.decode(scene)             # the public decoder, on its own
    np.testing.assert_allclose(p.bounds[0], surfels.positions.min(axis=0), rtol=1e-6)
    np.testing.assert_allclose(p.bounds[1], surfels.positions.max(axis=0), rtol=1e-6)
    assert sum(len(s) for s in p.surfels) == len(surfels)
    assert p.meshes == [] and (p.camera.width_px, p.camera.height_px) == (40, 30)
    # no Viewpoint: the camera frames the bounds from +Z, centred on them
    centre = (p.bounds[0] + p.bounds[1]) / 2
    np.testing.assert_allclose(p.camera.position[:2], centre[:2], atol=1e-6)
    assert p.camera.position[2] > p.bounds[1][2]
    assert choose_camera(scene, (40, 30)) == p.camera


def test_prepare_collects_lights_background_and_viewpoint():
    s = pyafx.loads("#VRML V2.0 utf8\n"
                    "Background { skyColor 0.2 0.3 0.4 }\n"
                    "NavigationInfo { headlight FALSE }\n"
                    "DirectionalLight { direction 0 0 -2 }\n"
                    "Transform { translation 0 0 1 children Viewpoint { position 0 0 9 } }\n"
                    "Shape { geometry Box { } }")
    p = prepare(s, 0.0, size=(8, 8))
    assert p.background == (pytest.approx(0.2), pytest.approx(0.3), pytest.approx(0.4), 1.0)
    assert p.headlight is False and len(p.lights) == 1
    assert p.lights[0].direction == pytest.approx((0.0, 0.0, -1.0))
    assert p.camera.position == pytest.approx((0.0, 0.0, 10.0))


def test_unreadable_dibr_images_are_left_out_with_a_warning(tmp_path):
    (tmp_path / "s.bt").write_text(
        "DepthImageV2 { diTexture SimpleTextureV2 { depth ImageTexture { url \"nope.png\" } } }\n"
        "Shape { geometry Box { } }")
    scene = pyafx.load(tmp_path / "s.bt")
    with warnings.catch_warnings(record=True):
        warnings.simplefilter("always")
        p = prepare(scene, 0.0, size=(8, 8))
    assert p.surfels == [] and len(p.meshes) == 1
    assert any("nope.png" in w and "not drawn" in w for w in p.warnings)


@pytest.mark.parametrize("old,new", [
    ("pyafx.render.scene.render", "pyafx.pipeline.render_scene.render"),
    ("pyafx.render.scene.choose_camera", "pyafx.pipeline.prepare.choose_camera"),
    ("pyafx.render.scene.collect", "pyafx.pipeline.prepare.collect"),
    ("pyafx.render.scene.RenderedImage", "pyafx.pipeline.render_scene.RenderedImage"),
    ("pyafx.pipeline.animation.animate", "pyafx.pipeline.animation.animate"),
    ("pyafx.scene.timeline.morph_at", "pyafx.morph.morph_at"),
    ("pyafx.morph.dense_reference", "pyafx.reference.morph.dense_reference"),
    ("pyafx.reference.splat.splat_reference", "pyafx.reference.splat.splat_reference"),
    ("pyafx.reference.raster.rasterize_triangles_ref", "pyafx.reference.raster.rasterize_triangles_ref"),
])
def test_moved_names_keep_working_with_a_deprecation(old, new):
    import importlib

    def resolve(dotted):
        mod, name = dotted.rsplit(".", 1)
        return getattr(importlib.import_module(mod), name)

    with pytest.warns(DeprecationWarning, match=new.rsplit(".", 1)[0].replace(".", r"\.")):
        assert resolve(old) is resolve(new)


def test_pyafx_render_is_still_callable():
    s = pyafx.loads("#VRML V2.0 utf8\nShape { geometry Box { } }")
    img = pyafx.render(s, size=(8, 6))
    assert img.shape == (6, 8, 4) and float(img[3, 4, 3]) == 1.0
