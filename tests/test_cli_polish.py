"""Issue 9 item 5: the API and CLI say what they do and never succeed at nothing.

Each test states an expectation found outside the code under test: Python's own
pydoc/inspect, Pillow reading the file back, the scene text's own line:col, the
geometry written into the scene, the GIF as Pillow decodes it.
"""

from __future__ import annotations

import inspect
import json
import pydoc
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import pyafx

from .conftest import TESTDATA

EXAMPLES = Path(pyafx.__file__).parent / "examples"
CUBE = TESTDATA / "gltf-morph" / "AnimatedMorphCube" / "glTF" / "AnimatedMorphCube.gltf"


def cli(*args):
    """Run ``pyafx ARGS`` in this process (stdout and stderr apart, as a terminal shows them)."""
    from click.testing import CliRunner

    from pyafx.cli.main import main

    r = CliRunner().invoke(main, [str(a) for a in args])
    return r.exit_code, r.stdout, r.stderr


# ------------------------------------------------------------------- API
def test_help_of_pyafx_render_shows_the_function():
    sig = inspect.signature(pyafx.render)
    assert list(sig.parameters)[:2] == ["scene", "size"] and "time_s" in sig.parameters
    text = pydoc.render_doc(pyafx.render, renderer=pydoc.plaintext)
    assert "render(scene" in text and "time_s" in text
    assert "Render ``scene`` at ``time_s`` seconds" in text


def test_rendered_image_saves_itself_as_png(tmp_path):
    img = pyafx.render(pyafx.loads("#VRML V2.0 utf8\nShape { geometry Box {} }"), size=(12, 10))
    img.save(tmp_path / "b.png")
    back = np.asarray(Image.open(tmp_path / "b.png").convert("RGBA"))
    assert back.shape == (10, 12, 4)
    np.testing.assert_array_equal(back, np.round(np.clip(np.asarray(img), 0, 1) * 255).astype(np.uint8))


def test_camera_help_gives_units_and_an_example():
    code, out, _ = cli("render", "--help")
    text = " ".join(out.split())
    assert code == 0
    assert "scene units" in text and "radians" in text and 'Example: "' in text


# ----------------------------------------------------- one check, one place
@pytest.fixture
def bad_textures(tmp_path):
    sub = tmp_path / "sub"
    sub.mkdir()
    (sub / "junk.png").write_bytes(b"not an image")
    Image.new("RGB", (2, 2)).save(tmp_path / "outside.png")
    text = ('#VRML V2.0 utf8\n'
            'Shape { appearance Appearance { texture ImageTexture { url "junk.png" } } geometry Box {} }\n'
            'Shape { appearance Appearance { texture ImageTexture { url "../outside.png" } } geometry Sphere {} }\n'
            'Shape { appearance Appearance { texture ImageTexture { url "missing.png" } } geometry Cone {} }\n')
    (sub / "t.wrl").write_text(text)
    return sub / "t.wrl", text


def test_validate_warns_about_the_textures_render_warns_about(bad_textures, tmp_path):
    scene, text = bad_textures
    code_v, out_v, err_v = cli("validate", scene)
    code_r, _, err_r = cli("render", scene, "-o", tmp_path / "x.png", "--size", "8x8")
    assert code_v == 0 and out_v.strip() == "ok" and code_r == 0
    v = [ln for ln in err_v.splitlines() if ln.startswith("warning: ")]
    r = [ln for ln in err_r.splitlines() if ln.startswith("warning: ")]
    assert len(v) == len(r) == 3
    for line_no, (url, wv, wr) in enumerate(zip(["junk.png", "../outside.png", "missing.png"], v, r), start=2):
        col = text.splitlines()[line_no - 1].index("url") + 1
        assert wv.startswith(f"warning: {scene}:{line_no}:{col}: ")          # where the url is written
        assert url in wv and url in wr
        core = wr.split(": ", 2)[2].rsplit("; drawn without", 1)[0]          # the render's reason
        assert core in wv, (core, wv)


def test_validate_and_render_place_one_error_at_the_same_field(tmp_path):
    text = ('#VRML V2.0 utf8\n'
            'DepthImageV2 {\n'
            '  diTexture PointTextureV2 {\n'
            '    width 2 height 2 depthNbBits 5\n'
            '    depth [3 1 7 2 9]\n'
            '  }\n'
            '}\n')
    p = tmp_path / "p.wrl"
    p.write_text(text)
    line = 5
    col = text.splitlines()[line - 1].index("depth") + 1
    _, out_v, _ = cli("validate", p)
    code_r, _, err_r = cli("render", p, "-o", tmp_path / "x.png", "--size", "8x8")
    assert code_r == 1
    assert out_v.startswith(f"{p}:{line}:{col}: ")
    assert err_r.startswith(f"pyafx: error: {p}:{line}:{col}: ")


# --------------------------------------------- nothing written is not success
def test_dibr_scene_without_its_images_is_a_render_error(tmp_path):
    (tmp_path / "s.bt").write_text((EXAMPLES / "dibr_simple_sphere.bt").read_text())
    code, _, err = cli("render", tmp_path / "s.bt", "-o", tmp_path / "x.png", "--size", "16x16")
    assert code == 1 and "sphere_color.png" in err and err.count("\n") == 1
    assert not (tmp_path / "x.png").exists()
    # the error names the file position of the texture node whose url failed
    import re
    assert re.match(r"pyafx: error: .*s\.bt:\d+:\d+: .*SimpleTextureV2\.texture: cannot load", err), err
    code, out, err = cli("validate", tmp_path / "s.bt")
    assert re.search(r"s\.bt:\d+:\d+: .*SimpleTextureV2\.texture: image not checked", out + err)


@pytest.mark.parametrize("command", [
    ["render", EXAMPLES / "ifs.bt", "-o", "{out}/x.png", "--size", "8x8"],
    ["convert", EXAMPLES / "ifs.bt", "{out}/x.wrl"],
    ["animate", EXAMPLES / "ifs.bt", "-o", "{out}/x.gif", "--size", "8x8", "--duration", "0.25", "--fps", "4"],
    ["morph", EXAMPLES / "morph_anim.bt", "--def", "FACE", "-o", "{out}/x.wrl"],
    ["dibr", "points", EXAMPLES / "dibr_point_sphere.bt", "-o", "{out}/x.ply"],
    ["dibr", "make", EXAMPLES / "ifs.bt", "-o", "{out}/x.bt", "--resolution", "8"],
])
def test_missing_output_folder_is_an_error_unless_parents(tmp_path, command):
    out = tmp_path / "not" / "there"
    args = [str(a).replace("{out}", str(out)) for a in command]
    code, _, err = cli(*args)
    assert code == 1 and "does not exist" in err and "--parents" in err
    assert not (tmp_path / "not").exists()
    code, _, err = cli(*args, "--parents")
    assert code == 0, err
    target = Path(args[args.index("-o") + 1] if "-o" in args else args[-1])
    assert target.is_file()
    assert all(p.name == target.name or p.suffix == ".png" for p in out.iterdir())   # dibr make: + images


# --------------------------------------------------------------- info
def test_info_bounds_of_dibr_come_from_the_view_volumes():
    # the PointTexture sphere (radius 1 about the origin) is seen by an orthographic
    # camera at z = 10, fieldOfView 2.4 x 2.4, near 8, far 12: its view volume is
    # x, y in [-1.2, 1.2], z in [-2, 2] — found without decoding (issue 25), and it
    # holds the sphere
    code, out, _ = cli("info", EXAMPLES / "dibr_point_sphere.bt", "--json")
    assert code == 0
    lo, hi = json.loads(out)["bounds"]
    np.testing.assert_allclose(lo, [-1.2, -1.2, -2.0])
    np.testing.assert_allclose(hi, [1.2, 1.2, 2.0])


def test_info_morph_bounds_cover_the_weights_range(tmp_path):
    # z of the moving vertex is 2·w; the weights are 0, then 1.5 (AT 1000), then -0.5 (AT 2000)
    (tmp_path / "m.bt").write_text('''
DEF M MorphShape {
  baseShape Shape { geometry IndexedFaceSet {
    coord Coordinate { point [0 0 0, 1 0 0, 0 1 0] } coordIndex [0 1 2 -1] } }
  targetShapes [ Shape { geometry IndexedFaceSet {
    coord Coordinate { point [0 0 2, 1 0 0, 0 1 0] } coordIndex [0 1 2 -1] } } ]
  weights [0]
}
AT 1000 { REPLACE M.weights BY [1.5] }
AT 2000 { REPLACE M.weights BY [-0.5] }
''')
    code, out, err = cli("info", tmp_path / "m.bt", "--json")
    assert code == 0, err
    lo, hi = json.loads(out)["bounds"]
    np.testing.assert_allclose(lo, [0, 0, -1.0])
    np.testing.assert_allclose(hi, [1, 1, 3.0])


# ----------------------------------------------------------- warnings once
@pytest.mark.parametrize("command", [["info", CUBE], ["convert", CUBE, "{tmp}/c.wrl"],
                                     ["render", CUBE, "-o", "{tmp}/c.png", "--size", "8x8"],
                                     ["validate", CUBE]])
def test_each_warning_once(tmp_path, command):
    code, out, err = cli(*[str(a).replace("{tmp}", str(tmp_path)) for a in command])
    assert code == 0, err
    assert (out + err).count("TANGENT has no MPEG-4/VRML field") == 1, out + err


@pytest.mark.parametrize("command", [["info", CUBE], ["convert", CUBE, "{tmp}/c.wrl"]])
def test_no_python_warning_lines_from_a_real_process(tmp_path, command):
    # Python prints a raw "file:line: UserWarning" only in a real process: run one
    args = [str(a).replace("{tmp}", str(tmp_path)) for a in command]
    r = subprocess.run([sys.executable, "-m", "pyafx.cli.main", *args], capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr
    both = r.stdout + r.stderr
    assert "UserWarning" not in both and "return loader" not in both
    assert both.count("TANGENT has no MPEG-4/VRML field") == 1, both


# ----------------------------------------------------------- animate
def test_animate_message_counts_the_frames_the_gif_holds(tmp_path):
    scene = tmp_path / "still.wrl"
    scene.write_text("#VRML V2.0 utf8\nShape { geometry Box {} }\n")
    out = tmp_path / "still.gif"
    code, msg, err = cli("animate", scene, "-o", out, "--size", "8x8", "--duration", "1", "--fps", "4")
    assert code == 0, err
    held = Image.open(out).n_frames
    assert f"({held} distinct frame" in msg or f"({held} frames)" in msg, msg


def test_render_without_size_keeps_a_2d_scenes_own_size(tmp_path):
    # qp2d_4.bt declares a 400x400 pixel BIFSConfig; a 3D scene gets 512x512
    src = TESTDATA / "bifs" / "src" / "qp2d_4.bt"
    out = tmp_path / "2d.png"
    rc, _, err = cli("render", src, "-o", out)
    assert rc == 0, err
    assert Image.open(out).size == (400, 400)
    rc, _, err = cli("render", TESTDATA / "gpac-bt" / "ifs.bt", "-o", tmp_path / "3d.png")
    assert rc == 0, err
    assert Image.open(tmp_path / "3d.png").size == (512, 512)
    rc, _, err = cli("render", src, "-o", out, "--size", "64x32")
    assert rc == 0, err
    assert Image.open(out).size == (64, 32)


def test_subpackages_are_reachable_after_a_plain_import():
    # docs write pyafx.make_dibr(...) after `import pyafx`; a fresh process must allow it
    code = "import pyafx; print(callable(pyafx.make_dibr), callable(pyafx.morph.evaluate))"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["True", "True"]


@pytest.mark.parametrize("args, fragment", [
    (["render", "IFS", "-o", "x.png", "--background", "purpleish"], "'--background': unknown colour 'purpleish'"),
    (["render", "IFS", "-o", "x.png", "--size", "abc"], "'--size': expected WIDTHxHEIGHT"),
    (["render"], "Missing argument"),
    (["nosuch"], "No such command 'nosuch'"),
])
def test_usage_errors_are_one_line_with_exit_2(args, fragment):
    args = [str(TESTDATA / "gpac-bt" / "ifs.bt") if a == "IFS" else a for a in args]
    r = subprocess.run([sys.executable, "-m", "pyafx.cli.main", *args], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and fragment in lines[0] and "--help" in lines[0], r.stderr


def test_plain_pyafx_shows_the_help():
    r = subprocess.run([sys.executable, "-m", "pyafx.cli.main"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and "Commands:" in r.stdout and not r.stderr


def test_convert_to_another_folder_warns_about_media_and_copies_them_on_request(tmp_path):
    out = tmp_path / "t.bt"
    code, _, err = cli("convert", EXAMPLES / "dibr_simple_sphere.bt", out)
    assert code == 0 and "3 relative URL(s)" in err and "--copy-media" in err
    code, _, _ = cli("render", out, "-o", tmp_path / "a.png", "--size", "16x16")
    assert code == 1                                   # the images are not there
    code, stdout, err = cli("convert", EXAMPLES / "dibr_simple_sphere.bt", out, "--copy-media")
    assert code == 0 and "copied 3 media file(s)" in stdout and not err
    assert (tmp_path / "sphere_depth.png").read_bytes() == (EXAMPLES / "sphere_depth.png").read_bytes()
    code, _, err = cli("render", out, "-o", tmp_path / "a.png", "--size", "16x16")
    assert code == 0, err
    code, _, err = cli("convert", EXAMPLES / "dibr_simple_sphere.bt", tmp_path / "again.wrl")
    assert code == 0 and not err                       # the media are beside it now


def test_morph_blames_the_weights_option_and_refuses_point_outputs(tmp_path):
    r = subprocess.run([sys.executable, "-m", "pyafx.cli.main", "morph", str(EXAMPLES / "morph_anim.bt"),
                        "--def", "FACE", "--weights", "0.3", "-o", str(tmp_path / "x.wrl")],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "'--weights': gives 1 weight(s); MorphShape 'FACE' has 2" in r.stderr
    code, _, err = cli("morph", EXAMPLES / "morph_anim.bt", "--def", "FACE", "-o", tmp_path / "x.ply")
    assert code == 1 and "not .ply" in err


def test_validate_lists_each_missing_texture_once(tmp_path):
    src = TESTDATA / "x3d-multitexture" / "modes_and_sources.x3d"
    code, _, _ = cli("convert", src, tmp_path / "mas.bt")
    assert code == 0
    code, out, err = cli("validate", tmp_path / "mas.bt")
    lines = [ln for ln in err.splitlines() if ln.startswith("warning:")]
    assert code == 0 and len(lines) == 2, err
    assert all("more use(s) of it" in ln for ln in lines)
    assert {"'data/pattern.png'", "'data/squirrel.png'"} == {ln.split("cannot load any URL: ")[1].split(":")[0]
                                                            for ln in lines}
