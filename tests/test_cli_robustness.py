"""``pyafx <command>`` with bad inputs: one error line, non-zero exit, nothing written.

Each test names the exact failure it provokes; a success where a failure is due
(exit 0, an output file) fails the test.
"""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

from pyafx.cli.main import main

EXAMPLES = Path(__file__).resolve().parents[1] / "pyafx" / "examples"


def run(*args):
    r = CliRunner().invoke(main, list(map(str, args)))
    return r.exit_code, r.stdout, r.stderr


def _no_traceback(err: str) -> None:
    assert "Traceback" not in err and "UserWarning" not in err, err


@pytest.fixture
def dibr_scene(tmp_path):
    """The bundled DIBR sphere (three 8-bit images) copied into tmp_path."""
    for f in ("dibr_simple_sphere.bt", "sphere_color.png", "sphere_depth.png", "sphere_normal.png"):
        shutil.copy(EXAMPLES / f, tmp_path / f)
    return tmp_path / "dibr_simple_sphere.bt"


@pytest.fixture
def mesh_scene(tmp_path):
    p = tmp_path / "box.wrl"
    p.write_text("#VRML V2.0 utf8\nShape { geometry Box {} }\n")
    return p


# --------------------------------------------------------------- dibr points
@pytest.mark.parametrize("t", ["nan", "inf", "-inf"])
def test_dibr_points_refuses_non_finite_time(dibr_scene, tmp_path, t):
    out = tmp_path / "p.ply"
    code, _, err = run("dibr", "points", dibr_scene, "-o", out, "--time", t)
    assert code != 0 and "time" in err
    assert not out.exists()
    _no_traceback(err)


def test_dibr_points_refuses_a_non_ply_output(dibr_scene, tmp_path):
    out = tmp_path / "p.txt"
    code, _, err = run("dibr", "points", dibr_scene, "-o", out)
    assert code != 0 and ".ply" in err
    assert not out.exists()


def test_dibr_points_without_dibr_samples_is_an_error(mesh_scene, tmp_path):
    out = tmp_path / "p.ply"
    code, _, err = run("dibr", "points", mesh_scene, "-o", out)
    assert code == 1 and "no DIBR samples" in err
    assert not out.exists()


# ----------------------------------------------------- --allow-outside honoured
def test_convert_to_ply_honours_allow_outside(dibr_scene, tmp_path):
    """A scene in sub/ whose images lie one folder up: refused by default, read with
    --allow-outside -- by `convert ... .ply` exactly as by `dibr points`."""
    sub = tmp_path / "sub"
    sub.mkdir()
    text = dibr_scene.read_text().replace('"sphere_', '"../sphere_')
    assert text.count('"../sphere_') == 3
    (sub / "s.bt").write_text(text)
    out = tmp_path / "o.ply"
    code, _, err = run("convert", sub / "s.bt", out)
    assert code == 1 and "outside" in err and not out.exists()
    code, _, err = run("convert", "--allow-outside", sub / "s.bt", out)
    assert code == 0, err
    code, _, err = run("dibr", "points", "--allow-outside", sub / "s.bt", "-o", tmp_path / "p.ply")
    assert code == 0, err
    assert out.read_bytes() == (tmp_path / "p.ply").read_bytes()


def test_validate_honours_allow_outside(dibr_scene, tmp_path):
    """With --allow-outside, validate reads the images one folder up and finds their sizes
    differ (a 1x1 normal map beside 64x64 colour/depth images) -- not 'image not checked'."""
    from PIL import Image

    Image.new("RGB", (1, 1)).save(tmp_path / "sphere_normal.png")
    sub = tmp_path / "sub"
    sub.mkdir()
    (sub / "s.bt").write_text(dibr_scene.read_text().replace('"sphere_', '"../sphere_'))
    code, out, err = run("validate", "--allow-outside", sub / "s.bt")
    assert code == 1 and "image not checked" not in err, err
    assert "images must all have the same size" in out and "normal 1x1" in out, out
    code, out, err = run("validate", sub / "s.bt")          # without: not read, only warned
    assert code == 0 and err.count("image not checked") == 3, err


# ------------------------------------------------------------ unwritable output
@pytest.mark.parametrize("cmd", [
    lambda scene, out: ("convert", scene, out / "x.wrl"),
    lambda scene, out: ("render", scene, "-o", out / "x.png", "--size", "8x8"),
    lambda scene, out: ("dibr", "points", scene, "-o", out / "x.ply"),
])
def test_output_below_a_file_is_one_line_naming_the_output(dibr_scene, tmp_path, cmd):
    blocker = tmp_path / "not_a_folder"
    blocker.write_text("a file, not a folder")
    args = cmd(dibr_scene, blocker)
    code, _, err = run(*args)
    assert code == 1
    assert err.count("\n") == 1 and "not_a_folder" in err and "cannot write" in err, err
    assert blocker.read_text() == "a file, not a folder"
    _no_traceback(err)


# -------------------------------------------------------------------- warnings
# In a subprocess: under pytest, Python warnings are captured by pytest and never
# reach the command's stderr, so a CliRunner test could not see the duplicates.
def run_process(*args):
    r = subprocess.run([sys.executable, "-m", "pyafx.cli.main", *map(str, args)], capture_output=True,
                       text=True, timeout=300)
    return r.returncode, r.stdout, r.stderr


@pytest.fixture
def junk_texture_scene(tmp_path):
    """A Box whose ImageTexture file is not an image: rendered untextured, with a warning."""
    (tmp_path / "junk.png").write_bytes(b"not an image at all")
    scene = tmp_path / "t.wrl"
    scene.write_text('#VRML V2.0 utf8\nShape { appearance Appearance { texture ImageTexture '
                     '{ url "junk.png" } } geometry Box {} }\n')
    return scene


def test_render_prints_each_warning_once_without_python_warning_noise(junk_texture_scene, tmp_path):
    scene = junk_texture_scene
    out = tmp_path / "x.png"
    code, _, err = run_process("render", scene, "-o", out, "--size", "8x8")
    assert code == 0 and out.exists()
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("warning: ") and "junk.png" in lines[0], err
    _no_traceback(err)


def test_animate_prints_each_warning_once(junk_texture_scene, tmp_path):
    scene = junk_texture_scene
    out = tmp_path / "x.gif"
    code, _, err = run_process("animate", scene, "-o", out, "--size", "8x8", "--duration", "0.25",
                       "--fps", "8")
    assert code == 0 and out.exists()
    warned = [ln for ln in err.splitlines() if "junk.png" in ln]
    assert len(warned) == 1 and warned[0].startswith("warning: "), err
    _no_traceback(err)
