"""Bad and extreme input to the renderer: nothing crashes, errors are one clear line."""

from __future__ import annotations

import tracemalloc
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

import pyafx
from pyafx.cli.main import main
from pyafx.drawables import Surfels
from pyafx.base.errors import RenderError
from pyafx.draw.camera import Camera
from pyafx.draw.framebuffer import Framebuffer
from pyafx.reference.splat import splat_reference
from pyafx.pipeline.render_scene import render
from pyafx.draw.splat import splat

EXAMPLES = Path(__file__).resolve().parents[2] / "pyafx" / "examples"
BG = (0.25, 0.5, 0.75, 1.0)


def both(surfels, cam, **kw):
    """Render with the fast kernel and its twin; both framebuffers and stats."""
    out = []
    for fn in (splat, splat_reference):
        fb = Framebuffer.create(cam.width_px, cam.height_px, BG)
        w = np.zeros((cam.height_px, cam.width_px), np.float32)
        st = fn(surfels, cam, fb, weight_out=w, **kw)
        out.append((fb, w, st))
    return out


def assert_agree(results):
    (fa, wa, sa), (fb, wb, sb) = results
    assert (sa.n_splats, sa.n_culled, sa.n_invalid, sa.n_fragments) == \
        (sb.n_splats, sb.n_culled, sb.n_invalid, sb.n_fragments)
    assert np.isfinite(fa.color).all() and np.isfinite(fb.color).all()
    assert np.abs(fa.color - fb.color).max() <= 1e-4
    assert np.abs(wa - wb).max() <= 1e-4
    drawn = np.isfinite(fb.depth)
    assert np.array_equal(np.isfinite(fa.depth), drawn)
    if drawn.any():
        assert np.abs(fa.depth[drawn] - fb.depth[drawn]).max() <= 1e-4 * fb.depth[drawn].max()


GOOD = ([0.0, 0.0, 0.0], [1, 0, 0, 1], [0.4, 0, 0], [0, 0.4, 0], [0, 0, 1])


def surfels_with(*bad):
    """One good surfel at the origin followed by ``bad`` (pos, col, u, v, normal) rows."""
    rows = [GOOD, *bad]
    return Surfels(*(np.array([r[i] for r in rows], np.float64) for i in range(5)))


@pytest.mark.parametrize("quality", ["ewa", "basic"])
@pytest.mark.parametrize("field,value", [
    (0, [np.nan, 0, 0]), (0, [0, np.inf, 0]), (1, [np.nan, 0, 0, 1]), (2, [-np.inf, 0, 0]),
    (3, [0, np.nan, 0]), (4, [0, 0, np.nan]),
    (2, [0, 0, 0]), (3, [0, 0, 0]),                      # zero-length axes
    (3, [0.8, 0, 0]), (3, [-0.4, 1e-9, 0]),              # parallel, anti-parallel axes
])
def test_invalid_surfels_are_skipped_and_counted(quality, field, value):
    bad = [list(v) for v in GOOD]
    bad[0] = [0.3, 0.2, 0.1] if field else value
    bad[field] = value
    s = surfels_with(bad)
    cam = Camera(position=(0, 0, 4), width_px=24, height_px=24)
    # one isolated good splat: opaque only without coverage alpha (edge_alpha reads a
    # lone splat as a sparsely sampled surface and fades it)
    results = both(s, cam, quality=quality, **({"edge_alpha": False} if quality == "ewa" else {}))
    assert_agree(results)
    fa, _, sa = results[0]
    assert (sa.n_splats, sa.n_invalid) == (1, 1)
    assert fa.color[12, 12].tolist() == [1.0, 0.0, 0.0, 1.0]


@pytest.mark.parametrize("quality", ["ewa", "basic"])
def test_splats_behind_the_camera_and_across_the_near_plane(quality):
    cam = Camera(position=(0, 0, 4), width_px=32, height_px=32, near=0.5, far=20)
    s = Surfels(
        [[0, 0, 0], [0, 0, 5], [0.2, 0, 4.0], [0, 0.1, 3.6], [0.3, -0.2, 3.4], [0, 0, -30]],
        [[1, 0, 0, 1], [0, 1, 0, 1], [0, 0, 1, 1], [1, 1, 0, 1], [0, 1, 1, 1], [1, 1, 1, 1]],
        # behind the eye; in the eye's plane; centre in front of near but the
        # ellipse tilted through it; large and tilted through it; beyond far
        [[0.5, 0, 0], [0.5, 0, 0], [0.5, 0, 0], [0, 1.0, 1.0], [2.0, 0, 0.5], [1, 0, 0]],
        [[0, 0.5, 0], [0, 0.5, 0], [0, 0.5, 0], [-1.0, 0, 0], [0, 2.0, 0.2], [0, 1, 0]],
        [[0, 0, 1], [0, 0, 1], [0, 0, 1], [0, -0.7071, 0.7071], [-0.24, -0.1, 0.97], [0, 0, 1]])
    results = both(s, cam, quality=quality, two_sided=True)
    assert_agree(results)
    fa, _, sa = results[0]
    assert sa.n_culled >= 3                          # behind, at the eye, beyond far
    drawn = np.isfinite(fa.depth)
    assert drawn.any() and fa.depth[drawn].min() >= cam.near


def test_one_pixel_image():
    s = pyafx.load(EXAMPLES / "dibr_point_sphere.bt")
    img = np.asarray(render(s, size=(1, 1), background=BG))
    assert img.shape == (1, 1, 4)
    assert img[0, 0, 3] == 1.0 and np.isfinite(img).all()


def test_huge_request_is_refused_before_allocating():
    s = pyafx.load(EXAMPLES / "dibr_point_sphere.bt")
    tracemalloc.start()
    try:
        with pytest.raises(RenderError, match=r"16384x16384.*pixels"):
            render(s, size=(16384, 16384))
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 64 * 2 ** 20                       # a 16384² RGBA f32 buffer is 4 GiB
    # the limit is configurable, and counts supersampled pixels
    with pytest.raises(RenderError, match="max_pixels"):
        render(s, size=(64, 64), max_pixels=64 * 64 - 1)
    with pytest.raises(RenderError, match="64x64 with 2x2 supersampling is 16384 pixels, over the limit of 12288"):
        render(s, size=(64, 64), supersample=2, max_pixels=64 * 64 * 3)
    assert np.asarray(render(s, size=(64, 64), max_pixels=64 * 64)).shape == (64, 64, 4)


@pytest.mark.parametrize("size", [(0, 10), (10, -1)])
def test_empty_image_size_is_refused(size):
    with pytest.raises(RenderError, match="must be at least 1 pixel"):
        render(pyafx.loads("#VRML V2.0 utf8\n"), size=size)


def test_empty_scene_is_the_background():
    img = np.asarray(render(pyafx.loads("#VRML V2.0 utf8\n"), size=(8, 6), background=BG))
    assert img.shape == (6, 8, 4)
    assert np.array_equal(img, np.tile(np.float32(BG), (6, 8, 1)))
    img = np.asarray(render(pyafx.loads("#VRML V2.0 utf8\nGroup { }\n"), size=(4, 4)))
    assert (img == 0).all()                          # no Background node: transparent


def cli_error(*args) -> str:
    res = CliRunner().invoke(main, [str(a) for a in args])
    assert res.exit_code == 1, res.output
    assert "Traceback" not in res.output
    lines = res.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("pyafx: error:"), res.output
    return lines[0]


@pytest.mark.parametrize("camera", [
    "", "1 2", "a b c", "0 0 5 | 0 1 0", "0 0 5 | 0 1 0 x", "0 0 5 | 0 1 0 0 | 0",
    "0 0 5 | 0 1 0 0 | 3.2", "0 0 5 | 0 1 0 0 | nan", "0 0 5 | 0 1 0 0 | 0.5 | extra",
    "nan 0 5", "0 0 5 | 0 0 0 1",
])
def test_bad_camera_string_is_one_line(tmp_path, camera):
    line = cli_error("render", EXAMPLES / "dibr_point_sphere.bt", "-o", tmp_path / "a.png",
                     "--size", "8x8", "--camera", camera)
    assert "camera" in line
    assert not (tmp_path / "a.png").exists()


def test_unknown_viewpoint_is_one_line(tmp_path):
    line = cli_error("render", EXAMPLES / "dibr_point_sphere.bt", "-o", tmp_path / "a.png",
                     "--viewpoint", "NOPE")
    assert "NOPE" in line
    line = cli_error("animate", EXAMPLES / "dibr_point_sphere.bt", "-o", tmp_path / "a.gif",
                     "--viewpoint", "NOPE", "--duration", "0.5")
    assert "NOPE" in line


def test_huge_size_on_the_cli_is_one_line(tmp_path):
    line = cli_error("render", EXAMPLES / "dibr_point_sphere.bt", "-o", tmp_path / "a.png",
                     "--size", "16384x16384")
    assert "16384x16384" in line
