"""Start-up (issue 25): commands that do not draw load no kernels; the numpy paths that
let them avoid numba agree with the compiled kernels."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pyafx.dibr.camera import DepthCamera
from pyafx.base.numba_cache import LazyKernel, njit, prange
from pyafx.reference.dibr_layout import scan_reference, split_reference
from pyafx.scene import dibr_rules

REPO = Path(__file__).resolve().parents[1]
EXAMPLES = REPO / "pyafx" / "examples"


def _random_layout(rng):
    """A count-prefixed PointTexture depth array, valid or broken in one of three ways."""
    n_pixels = int(rng.integers(1, 30))
    arr = []
    for c in rng.integers(0, 4, n_pixels):
        arr += [int(c)] + rng.integers(0, 9, c).tolist()
    arr = np.array(arr, np.int64)
    kind = int(rng.integers(0, 4))
    if kind == 1 and len(arr):
        arr = arr[:-int(rng.integers(1, len(arr) + 1))]          # ends early
    elif kind == 2:
        arr = np.append(arr, rng.integers(0, 9, int(rng.integers(1, 4))))   # left over
    elif kind == 3 and len(arr):
        arr[rng.integers(0, len(arr))] = rng.integers(-3, 6)     # a count may turn negative
    return arr, n_pixels


def test_numpy_layout_check_agrees_with_the_walk():
    rng = np.random.default_rng(7)
    for _ in range(2000):
        arr, n_pixels = _random_layout(rng)
        want = scan_reference(arr, n_pixels)
        assert dibr_rules.layout_is_valid(arr, n_pixels) == (want[0] == 0), (arr.tolist(), n_pixels)
        if want[0] == 0:
            got = dibr_rules._split_numpy(arr, n_pixels, want[1])
            for g, w in zip(got, split_reference(arr, n_pixels)):
                assert g.dtype == w.dtype and g.tolist() == w.tolist()


def test_layout_check_of_empty_and_single_arrays():
    assert not dibr_rules.layout_is_valid(np.zeros(0, np.int64), 1)       # no count at all
    assert dibr_rules.layout_is_valid(np.array([0], np.int64), 1)
    assert not dibr_rules.layout_is_valid(np.array([-1], np.int64), 1)


def test_frustum_corners_perspective():
    # 90° both ways: at distance d the view is 2d wide; near 1, far 3, looking down -Z
    cam = DepthCamera.from_fields(position=(1, 2, 3), orientation=(0, 0, 1, 0), fov=(np.pi / 2,) * 2,
                                  near=1.0, far=3.0, orthographic=False, width_px=8, height_px=8,
                                  d_max=255)
    c = cam.frustum_corners()
    np.testing.assert_allclose(c.min(axis=0), [1 - 3, 2 - 3, 3 - 3], atol=1e-12)
    np.testing.assert_allclose(c.max(axis=0), [1 + 3, 2 + 3, 3 - 1], atol=1e-12)
    # every pixel centre at every depth lies inside
    i, j = np.meshgrid(np.arange(8), np.arange(8))
    for d in (1, 128, 255):
        p = cam.pixel_to_local(i.ravel(), j.ravel(), np.full(64, d))
        assert np.all(p >= c.min(axis=0) - 1e-9) and np.all(p <= c.max(axis=0) + 1e-9)


def test_lazy_kernel_compiles_on_first_call_with_helpers_and_prange():
    @njit(inline="always")
    def twice(x):
        return 2.0 * x

    @njit(parallel=True)
    def total(a):
        s = 0.0
        for i in prange(a.shape[0]):
            s += twice(a[i])
        return s

    assert isinstance(total, LazyKernel)
    assert total.py_func(np.arange(4.0)) == 12.0          # the Python function, as numba's
    assert total(np.arange(5.0)) == 20.0
    assert total.dispatcher.signatures                    # really compiled by numba


_NO_NUMBA = """
import sys, runpy, io, contextlib
sys.argv = ["pyafx", "info", sys.argv[1]]
with contextlib.redirect_stdout(io.StringIO()):
    try:
        runpy.run_module("pyafx", run_name="__main__")
    except SystemExit as e:
        assert not e.code, e.code
print("numba" in sys.modules)
"""


@pytest.mark.parametrize("name", ["ifs.bt", "dibr_boxtexture_torus.bt", "dibr_point_sphere.bt",
                                  "dibr_simple_sphere.bt", "mixed_mesh_dibr.bt", "morph_anim.bt",
                                  "morph_blob.glb", "multitexture_modes.bt", "morph_anim.mp4",
                                  "multitexture_modes_x3d.x3dv"])
def test_info_imports_no_numba(name):
    r = subprocess.run([sys.executable, "-c", _NO_NUMBA, str(EXAMPLES / name)], cwd=REPO,
                       capture_output=True, text=True, env={"PYTHONPATH": str(REPO), "PATH": "/usr/bin:/bin"})
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "False"
