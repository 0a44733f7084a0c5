"""``pyafx render`` and ``pyafx animate`` through click's CliRunner, with known answers."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from PIL import Image

from pyafx.cli.main import main

EXAMPLES = Path(__file__).resolve().parents[2] / "pyafx" / "examples"


def run(*args, transparent: bool = True) -> str:
    """Invoke the CLI. ``render`` gets ``--background transparent`` unless the test
    names a background (``transparent=False`` keeps the default), because these tests
    read what was drawn from the alpha channel."""
    args = [str(a) for a in args]
    if transparent and args[0] == "render" and "--background" not in args:
        args += ["--background", "transparent"]
    res = CliRunner().invoke(main, args, catch_exceptions=False)
    assert res.exit_code == 0, res.output
    return res.output


def png(path) -> np.ndarray:
    with Image.open(path) as im:
        assert im.format == "PNG"
        return np.asarray(im.convert("RGBA")).astype(np.int16)


@pytest.fixture(scope="module")
def sphere_scene(tmp_path_factory) -> Path:
    """dibr_simple_sphere.bt (orthographic sphere of radius ≈ 1.2 at the origin) with
    two named viewpoints, FRONT on +Z and SIDE on +X looking at it."""
    d = tmp_path_factory.mktemp("sphere")
    for f in ("sphere_color.png", "sphere_depth.png", "sphere_normal.png"):
        shutil.copy(EXAMPLES / f, d / f)
    text = (EXAMPLES / "dibr_simple_sphere.bt").read_text()
    text = text.replace("    WorldInfo {", "    DEF FRONT Viewpoint { position 0 0 6 }\n"
                        "    DEF SIDE Viewpoint { position 6 0 0 orientation 0 1 0 1.5707963 }\n"
                        "    WorldInfo {", 1)
    out = d / "sphere_views.bt"
    out.write_text(text)
    return out


def test_render_size_and_background_where_nothing_is_drawn(tmp_path):
    out = tmp_path / "a.png"
    msg = run("render", EXAMPLES / "dibr_simple_sphere.bt", "-o", out, "--size", "40x30",
              "--background", "#336699")
    assert "40x30" in msg
    img = png(out)
    assert img.shape == (30, 40, 4)
    # the framed sphere is in the middle, the corners show the background
    for corner in (img[0, 0], img[0, -1], img[-1, 0], img[-1, -1]):
        assert corner.tolist() == [0x33, 0x66, 0x99, 255]
    centre = img[15, 20]
    assert centre[3] == 255 and centre[:3].tolist() != [0x33, 0x66, 0x99]


def test_render_background_components_names_and_default_black(tmp_path):
    run("render", EXAMPLES / "dibr_point_sphere.bt", "-o", tmp_path / "a.png", "--size", "24x24",
        "--background", "1 0 0")
    assert png(tmp_path / "a.png")[0, 0].tolist() == [255, 0, 0, 255]
    run("render", EXAMPLES / "dibr_point_sphere.bt", "-o", tmp_path / "b.png", "--size", "24x24",
        transparent=False)
    assert png(tmp_path / "b.png")[0, 0].tolist() == [0, 0, 0, 255]   # no Background node: VRML's black
    run("render", EXAMPLES / "dibr_point_sphere.bt", "-o", tmp_path / "c.png", "--size", "24x24",
        "--background", "transparent")
    assert png(tmp_path / "c.png")[0, 0, 3] == 0
    for name, rgb in (("white", [255, 255, 255]), ("grey", [128, 128, 128]), ("Navy", [0, 0, 128])):
        run("render", EXAMPLES / "dibr_point_sphere.bt", "-o", tmp_path / "n.png", "--size", "24x24",
            "--background", name)
        assert png(tmp_path / "n.png")[0, 0].tolist() == rgb + [255]


def test_unknown_background_colour_is_one_error_line(tmp_path):
    res = CliRunner().invoke(main, ["render", str(EXAMPLES / "dibr_point_sphere.bt"), "-o",
                                    str(tmp_path / "x.png"), "--background", "blurple"])
    assert res.exit_code != 0 and "unknown colour 'blurple'" in res.output
    assert not (tmp_path / "x.png").exists()


def test_gif_and_png_share_the_default_background(tmp_path):
    """A white unlit shape on the scene's Background, else black, in every output."""
    scene = tmp_path / "w.wrl"
    scene.write_text("#VRML V2.0 utf8\nShape { geometry Box { } }\n")
    run("render", scene, "-o", tmp_path / "w.png", "--size", "16x16", transparent=False)
    run("animate", scene, "-o", tmp_path / "w.gif", "--size", "16x16", "--duration", "0.2", "--fps", "5")
    with Image.open(tmp_path / "w.gif") as im:
        gif = np.asarray(im.convert("RGB"))
    assert png(tmp_path / "w.png")[0, 0].tolist() == [0, 0, 0, 255] and gif[0, 0].tolist() == [0, 0, 0]
    assert png(tmp_path / "w.png")[8, 8].tolist() == [255, 255, 255, 255] and gif[8, 8].tolist() == [255] * 3
    scene.write_text("#VRML V2.0 utf8\nBackground { skyColor 0.2 0.4 0.6 }\nShape { geometry Box { } }\n")
    run("render", scene, "-o", tmp_path / "b.png", "--size", "16x16", transparent=False)
    assert png(tmp_path / "b.png")[0, 0].tolist() == [51, 102, 153, 255]


def test_camera_away_from_the_object_draws_nothing(tmp_path):
    out = tmp_path / "a.png"
    # at the origin's +Z side looking along +Z (rotated by pi): the sphere is behind
    run("render", EXAMPLES / "dibr_simple_sphere.bt", "-o", out, "--size", "32x32",
        "--camera", "0 0 6 | 0 1 0 3.14159265 | 0.8", "--background", "0 0 0 1")
    img = png(out)
    assert (img == [0, 0, 0, 255]).all()
    run("render", EXAMPLES / "dibr_simple_sphere.bt", "-o", out, "--size", "32x32",
        "--camera", "0 0 6 | 0 1 0 0 | 0.8", "--background", "0 0 0 1")
    img = png(out)
    assert (img[16, 16, :3] > 0).any()
    assert img[0, 0].tolist() == [0, 0, 0, 255]


def test_viewpoint_picks_the_named_one(tmp_path, sphere_scene):
    side = tmp_path / "side.png"
    cam = tmp_path / "cam.png"
    front = tmp_path / "front.png"
    run("render", sphere_scene, "-o", side, "--size", "32x32", "--viewpoint", "SIDE")
    run("render", sphere_scene, "-o", cam, "--size", "32x32",
        "--camera", "6 0 0 | 0 1 0 1.5707963 | 0.785398")
    run("render", sphere_scene, "-o", front, "--size", "32x32", "--viewpoint", "FRONT")
    a, b, c = png(side), png(cam), png(front)
    assert np.array_equal(a, b)
    # the one-sided reference image of the sphere faces +Z: seen from +X it is a
    # narrower shape than from the front
    assert (c[..., 3] > 0).sum() > (a[..., 3] > 0).sum() > 0


def test_default_view_is_the_first_viewpoint(tmp_path, sphere_scene):
    run("render", sphere_scene, "-o", tmp_path / "d.png", "--size", "32x32")
    run("render", sphere_scene, "-o", tmp_path / "f.png", "--size", "32x32", "--viewpoint", "FRONT")
    assert np.array_equal(png(tmp_path / "d.png"), png(tmp_path / "f.png"))


def test_quality_basic_differs_from_ewa_on_the_same_pixels(tmp_path):
    scene = EXAMPLES / "dibr_boxtexture_torus.bt"
    run("render", scene, "-o", tmp_path / "e.png", "--size", "48x48", "--quality", "ewa")
    run("render", scene, "-o", tmp_path / "b.png", "--size", "48x48", "--quality", "basic")
    e, b = png(tmp_path / "e.png"), png(tmp_path / "b.png")
    cover_e, cover_b = e[..., 3] > 0, b[..., 3] > 0
    assert cover_e.sum() > 200 and cover_b.sum() > 200
    assert (cover_e ^ cover_b).mean() < 0.05                 # same object, same place
    assert not np.array_equal(e, b)


def test_supersample_keeps_the_size_and_smooths_edges(tmp_path):
    scene = EXAMPLES / "mixed_mesh_dibr.bt"
    run("render", scene, "-o", tmp_path / "1.png", "--size", "40x32")
    run("render", scene, "-o", tmp_path / "3.png", "--size", "40x32", "--supersample", "3")
    one, three = png(tmp_path / "1.png"), png(tmp_path / "3.png")
    assert one.shape == three.shape == (32, 40, 4)
    # box-filtered 3×3 blocks hold values between the extremes: more distinct colours
    # along edges, and the picture agrees on the whole
    assert len(np.unique(three.reshape(-1, 4), axis=0)) > len(np.unique(one.reshape(-1, 4), axis=0))
    assert np.abs(one - three).mean() < 20


def test_dibr_lighting_changes_only_shading(tmp_path):
    scene = EXAMPLES / "mixed_mesh_dibr.bt"
    run("render", scene, "-o", tmp_path / "u.png", "--size", "40x32")
    run("render", scene, "-o", tmp_path / "l.png", "--size", "40x32", "--dibr-lighting")
    u, lit = png(tmp_path / "u.png"), png(tmp_path / "l.png")
    assert np.array_equal(u[..., 3], lit[..., 3])            # same coverage
    changed = (u != lit).any(-1)
    assert 0 < changed.sum() < changed.size / 2                # the DIBR sphere only


def test_time_selects_the_morph_weights(tmp_path):
    scene = EXAMPLES / "morph_anim.bt"
    cam = "0.5 0.5 6 | 0 0 1 0 | 0.5"
    for t in (0, 3.5):
        run("render", scene, "-o", tmp_path / f"t{t}.png", "--size", "32x32", "--time", t,
            "--camera", cam)
    at0, at3 = png(tmp_path / "t0.png"), png(tmp_path / "t3.5.png")
    # t = 0: the base square (corners red, green, blue, white); t = 3.5: weights [0 1],
    # the yellow target square twice the size
    assert (at3[..., 3] > 0).sum() > 2 * (at0[..., 3] > 0).sum()
    inside = at3[at3[..., 3] > 0]
    assert np.all(inside[:, 2] < 60) and np.all(inside[:, 0] > 100)      # yellowish


def test_render_rejects_other_extensions(tmp_path):
    res = CliRunner().invoke(main, ["render", str(EXAMPLES / "morph_anim.bt"), "-o",
                                    str(tmp_path / "a.jpg")])
    assert res.exit_code == 1 and "PNG" in res.output and "Traceback" not in res.output


def gif_frames(path) -> tuple[list[np.ndarray], list[int]]:
    """Frames (RGB) and their durations (ms) as stored in the file."""
    with Image.open(path) as im:
        assert im.format == "GIF"
        frames, durations = [], []
        for i in range(im.n_frames):
            im.seek(i)
            frames.append(np.asarray(im.convert("RGB")).astype(np.int16))
            durations.append(im.info["duration"])
    return frames, durations


def test_animate_gif_timing_and_size(tmp_path):
    out = tmp_path / "a.gif"
    msg = run("animate", EXAMPLES / "morph_anim.bt", "-o", out, "--duration", "2.5", "--fps", "4",
              "--size", "24x16", "--camera", "0.5 0.5 6 | 0 0 1 0 | 0.5")
    assert "3 distinct frames; 10 rendered" in msg
    frames, durations = gif_frames(out)
    assert all(f.shape == (16, 24, 3) for f in frames)
    # the weights change by BIFS commands at t = 1 s and 2 s: frames 0-3, 4-7 and 8-9
    # are equal, and Pillow stores each run as one frame of the summed duration
    assert durations == [1000, 1000, 500]
    assert not np.array_equal(frames[0], frames[1]) and not np.array_equal(frames[1], frames[2])


def test_animate_orbit_frames_differ(tmp_path):
    out = tmp_path / "o.gif"
    run("animate", EXAMPLES / "dibr_point_sphere.bt", "-o", out, "--duration", "1", "--fps", "4",
        "--size", "24x24", "--orbit")
    frames, durations = gif_frames(out)
    assert len(frames) == 4 and durations == [250] * 4
    assert all(f.shape == (24, 24, 3) for f in frames)
    # still scene, moving camera: a quarter turn shows other samples in other places
    for i in range(1, 4):
        assert not np.array_equal(frames[0], frames[i])
    still = tmp_path / "s.gif"
    run("animate", EXAMPLES / "dibr_point_sphere.bt", "-o", still, "--duration", "1", "--fps", "4",
        "--size", "24x24")
    s, durations = gif_frames(still)
    assert len(s) == 1 and durations == [1000]                # 4 equal frames, merged
    assert np.array_equal(s[0], frames[0])                    # angle 0 is the plain view


def test_animate_mp4(tmp_path):
    av = pytest.importorskip("av", reason="writing MP4 needs PyAV")
    out = tmp_path / "a.mp4"
    run("animate", EXAMPLES / "morph_anim.bt", "-o", out, "--duration", "1", "--fps", "5",
        "--size", "32x24")
    with av.open(str(out)) as c:
        frames = list(c.decode(video=0))
    assert len(frames) == 5 and (frames[0].width, frames[0].height) == (32, 24)
