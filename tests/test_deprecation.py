"""Old names (issue 10) keep working for a release, each with a DeprecationWarning,
and give the same answers as the new ones."""

from __future__ import annotations

import importlib
import subprocess
import sys

import numpy as np
import pytest

import pyafx
import pyafx.dibr
from pyafx.examples import EXAMPLES_DIR
from pyafx.scene.timeline import scene_at


def test_time_keyword_is_time_s_and_time_still_works():
    s = pyafx.load(EXAMPLES_DIR / "morph_anim.bt")
    new = np.asarray(pyafx.render(s, size=(24, 16), time_s=1.5))
    with pytest.warns(DeprecationWarning, match="time_s"):
        old = np.asarray(pyafx.render(s, size=(24, 16), time=1.5))
    assert np.array_equal(new, old)
    assert not np.array_equal(new, np.asarray(pyafx.render(s, size=(24, 16), time_s=0.0)))


def test_both_spellings_or_a_typo_are_errors():
    s = pyafx.load(EXAMPLES_DIR / "ifs.bt")
    with pytest.raises(TypeError, match="not both"):
        pyafx.dibr.decode(s, time_s=1.0, time=2.0)
    with pytest.raises(TypeError, match="unexpected keyword"):
        pyafx.dibr.decode(s, tme_s=1.0)


def test_scene_at_t_s_and_decode_time():
    s = pyafx.load(EXAMPLES_DIR / "morph_anim.bt")
    with pytest.warns(DeprecationWarning):
        old = scene_at(s, t_s=1.5)
    assert old.find("FACE").weights.tolist() == scene_at(s, time_s=1.5).find("FACE").weights.tolist() == [1.0, 0.0]
    d = pyafx.load(EXAMPLES_DIR / "dibr_simple_sphere.bt")
    with pytest.warns(DeprecationWarning):
        old = pyafx.dibr.decode(d, time=0.0)
    assert np.array_equal(old.positions, pyafx.dibr.decode(d, time_s=0.0).positions)


@pytest.mark.parametrize("old, new, name", [
    ("pyafx.shapes.tessellate", "pyafx.shapes.tessellate", "tessellate"),
    ("pyafx.shapes.appearance", "pyafx.shapes.appearance", "resolve_appearance"),
    ("pyafx.shapes.drawables_from_nodes", "pyafx.shapes.drawables_from_nodes", "shape_drawables"),
    ("pyafx.media.video", "pyafx.media.video", "movie_frame"),
    ("pyafx.formats.vrml_lexer", "pyafx.formats.vrml_lexer", "Lexer"),
    ("pyafx.cli.commands.summary", "pyafx.cli.commands.summary", "summarize"),
    ("pyafx.cli.commands.demo", "pyafx.cli.commands.demo", "run_demo"),
])
def test_moved_modules_warn_and_forward(old, new, name):
    sys.modules.pop(old, None)
    with pytest.warns(DeprecationWarning, match=new):
        mod = importlib.import_module(old)
    assert getattr(mod, name) is getattr(importlib.import_module(new), name)


def test_vrml_parse_and_ply_load_aliases(tmp_path):
    from pyafx.formats import ply, vrml
    from pyafx.drawables import Surfels

    with pytest.warns(DeprecationWarning):
        s = vrml.parse("#VRML V2.0 utf8\nDEF B Box { size 1 2 3 }")
    assert s.find("B").size.tolist() == [1.0, 2.0, 3.0]
    surf = Surfels([[1, 2, 3]], [[1, 0, 0, 1]], [[0.1, 0, 0]], [[0, 0.1, 0]])
    with pytest.warns(DeprecationWarning):
        ply.dump(surf, tmp_path / "s.ply")
    with pytest.warns(DeprecationWarning):
        cols = ply.load(tmp_path / "s.ply")
    assert cols["x"].tolist() == [1.0] and ply.load_vertices(tmp_path / "s.ply")["z"].tolist() == [3.0]


def test_python_m_pyafx_and_help_without_numba():
    code = ("import sys, runpy; sys.argv = ['pyafx', '--help']\n"
            "try:\n    runpy.run_module('pyafx', run_name='__main__')\n"
            "except SystemExit as e:\n    assert e.code == 0, e.code\n"
            "assert 'numba' not in sys.modules, 'pyafx --help imported numba'\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "Commands:" in r.stdout and "validate" in r.stdout
