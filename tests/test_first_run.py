"""The first run's notice and numba's cache folder (pyafx.base.numba_cache, commands.compile_notice)."""

from __future__ import annotations

import io
import os
import subprocess
import sys
from pathlib import Path

import pyafx
from pyafx.base import numba_cache
from pyafx.cli.commands.compile_notice import MESSAGE, compile_notice, kernel_modules

REPO = Path(__file__).resolve().parents[1]


def test_cache_goes_to_the_user_folder_when_the_package_is_read_only(tmp_path):
    env = {"HOME": str(tmp_path)}
    got = numba_cache.choose_cache_dir(Path("/opt/x"), environ=env, writable=lambda p: False)
    assert got == tmp_path / ".cache" / "pyafx" / "numba"
    env["XDG_CACHE_HOME"] = str(tmp_path / "xdg")
    assert numba_cache.choose_cache_dir(Path("/opt/x"), environ=env, writable=lambda p: False) \
        == tmp_path / "xdg" / "pyafx" / "numba"
    # the user's own setting and a writable package keep numba's choice
    assert numba_cache.choose_cache_dir(Path("/opt/x"), environ={"NUMBA_CACHE_DIR": "/c"},
                                        writable=lambda p: False) is None
    assert numba_cache.choose_cache_dir(Path("/opt/x"), environ=env, writable=lambda p: True) is None


def test_importing_pyafx_sets_the_cache_before_numba_loads(tmp_path):
    """configure() runs first in pyafx/__init__: with the package made to look read-only
    (the check replaced before pyafx runs it), numba's config names the user folder."""
    code = (
        "import sys\n"
        "import pyafx.base.numba_cache as m\n"
        "m._package_writable = lambda p: False\n"
        "assert 'numba' not in sys.modules\n"
        "m.configure()\n"
        "import numba.core.config as c\n"
        "print(c.CACHE_DIR)\n")
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env.update(HOME=str(tmp_path), XDG_CACHE_HOME="")
    r = subprocess.run([sys.executable, "-c", code], cwd=REPO, env=env, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == str(tmp_path / ".cache" / "pyafx" / "numba")
    src = (REPO / "pyafx" / "__init__.py").read_text()
    assert src.index("_numba_cache.configure()") < src.index("from .errors import")


def test_kernels_needed_follow_the_scene():
    mesh = pyafx.loads("#VRML V2.0 utf8\nShape { geometry Box { } }")
    dibr = pyafx.loads("DepthImageV2 { diTexture SimpleTextureV2 { depth PixelTexture { image 1 1 1 0xFF } } }")
    assert kernel_modules(mesh) == ["pyafx.draw.raster", "pyafx.draw.mesh_draw", "pyafx.drawables.texture"]
    assert kernel_modules(dibr) == ["pyafx.dibr.samples", "pyafx.draw.splat"]
    assert kernel_modules(dibr, render=False) == ["pyafx.dibr.samples"]


def test_notice_on_the_first_run_only(tmp_path):
    """With an empty numba cache the notice shows; once numba has written the kernels'
    cache index files (as it does after compiling), it does not. The index files are
    created here at the paths numba itself reports, instead of compiling (which takes
    most of a minute on a cold cache; benchmarks/bench_cold_start.py measures that)."""
    code = (
        "import io, pathlib\n"
        "import pyafx.scene.dibr_rules as layout\n"
        "from pyafx.cli.commands.compile_notice import compile_notice, _kernel_indexes\n"
        "def notice():\n"
        "    err = io.StringIO()\n"
        "    with compile_notice(['pyafx.scene.dibr_rules'], stream=err):\n"
        "        pass\n"
        "    return err.getvalue()\n"
        "print(repr(notice()))\n"
        "paths = _kernel_indexes(layout)\n"
        "assert paths and all(p.startswith(%r) for p in paths), paths\n"
        "for p in paths:\n"
        "    pathlib.Path(p).parent.mkdir(parents=True, exist_ok=True); pathlib.Path(p).touch()\n"
        "print(repr(notice()))\n") % str(tmp_path / "cache")
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    r = subprocess.run([sys.executable, "-c", code], cwd=REPO, env=env, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    first, second = r.stdout.splitlines()
    assert MESSAGE in first and second == "''"


def test_notice_is_silent_when_cached():
    err = io.StringIO()
    with compile_notice([], stream=err):
        pass
    assert err.getvalue() == ""
