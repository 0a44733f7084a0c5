"""The pyafx command: exit codes, one-line errors, no tracebacks."""

import json
import subprocess
import sys

import pytest
from click.testing import CliRunner

import pyafx
from pyafx.cli.main import main

from .conftest import TESTDATA


def run(*args):
    r = CliRunner().invoke(main, list(map(str, args)))
    return r.exit_code, r.stdout, r.stderr


def test_help_on_every_command():
    code, out, _ = run("--help")
    assert code == 0
    for cmd in main.commands:
        c, o, _ = run(cmd, "--help")
        assert c == 0 and "Usage:" in o, cmd


def test_info_json():
    code, out, _ = run("info", TESTDATA / "gpac-bt" / "morph_anim.bt", "--json")
    assert code == 0
    d = json.loads(out)
    assert d["format"] == "bt" and d["nodes"]["MorphShape"] == 1 and d["defs"] == ["FACE"]
    assert d["command_times_ms"] == [1000, 2000, 3000]
    (m,) = d["afx"]
    assert m["morphID"] == 7 and m["targets"] == 2
    # bounds over the weights the commands set (each weight 0..1): the first target
    # lifts the square to z = 1, the second doubles it in x and y at z = -1
    assert d["bounds"] == [[0, 0, -1], [2, 2, 1]]


def test_info_table():
    code, out, _ = run("info", TESTDATA / "gpac-bt" / "dibr_simple.bt")
    assert code == 0 and "DepthImageV2" in out and "perspective" in out


def test_validate_ok_and_problems():
    code, out, _ = run("validate", TESTDATA / "gpac-bt" / "morph.bt")
    assert code == 0 and out.strip() == "ok"
    code, out, err = run("validate", TESTDATA / "gpac-bt" / "dibr_point.bt")
    assert code == 1 and "dibr_point.bt:32:5:" in out and "PointTextureV2.depth" in out


def test_convert(tmp_path):
    out = tmp_path / "x.x3dv"
    code, o, _ = run("convert", TESTDATA / "gpac-bt" / "multitex.bt", out)
    assert code == 0 and out.read_text().startswith("#X3D V3.0 utf8")


def test_convert_refuses_unknown_output_before_work(tmp_path):
    code, _, err = run("convert", TESTDATA / "gpac-bt" / "morph.bt", tmp_path / "x.docx")
    assert code == 1 and "unknown file type '.docx'" in err
    assert not (tmp_path / "x.docx").exists()


@pytest.mark.parametrize("content", ["Group { children [ ", "Box { size 1 2 }"])
def test_errors_are_one_line_without_traceback(tmp_path, content):
    f = tmp_path / "bad.bt"
    f.write_text(content)
    r = subprocess.run([sys.executable, "-m", "pyafx.cli.main", "validate", str(f)], capture_output=True, text=True)
    assert r.returncode == 1
    assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert r.stderr.startswith(f"pyafx: error: {f}:1:")


def test_debug_shows_traceback(tmp_path):
    f = tmp_path / "bad.bt"
    f.write_text("Box { size 1 2 }")
    r = subprocess.run([sys.executable, "-m", "pyafx.cli.main", "--debug", "info", str(f)], capture_output=True, text=True)
    assert r.returncode == 1 and "Traceback" in r.stderr


def test_missing_file():
    code, _, err = run("info", "/no/such/file.bt")
    assert code == 1 and "no such file" in err


def test_demo(tmp_path):
    code, out, err = run("demo", "-o", tmp_path / "d")
    assert code == 0, err
    written = {p.name for p in (tmp_path / "d").iterdir()}
    assert {"morph_anim.bt", "morph_anim.wrl", "morph_anim.x3dv", "dibr_point_sphere.bt",
            "gallery_dibr_made_khronos.png"} <= written
    # the binary examples too, under their own names (morph_anim.mp4 beside morph_anim.bt)
    assert {"morph_anim_mp4.bt", "morph_blob_glb.x3dv"} <= written
    # every example written as MP4 by pyafx's BIFS writer too, and read back equal
    assert {"morph_anim.mp4", "morph_anim_mp4.mp4", "dibr_point_sphere.mp4", "morph_blob_glb.mp4"} <= written
    from pyafx.examples import EXAMPLES_DIR
    assert pyafx.load(tmp_path / "d" / "morph_anim.mp4") == pyafx.load(EXAMPLES_DIR / "morph_anim.bt")
    assert pyafx.load(tmp_path / "d" / "morph_anim_mp4.bt") == pyafx.load(tmp_path / "d" / "morph_anim.bt")
    # a log (not a terminal) gets every example's full name
    assert "multitexture_modes_x3d.x3dv" in out and "morph_blob.glb" in out
