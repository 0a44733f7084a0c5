"""Interoperability with GPAC's MP4Box: what pyafx writes as BT / XMT-A encodes to BIFS with
no warning, and MP4Box's decoding of it reads back equal (its patched build prints 9
significant digits, so float32 values survive exactly).

MP4Box is found through ``PYAFX_MP4BOX`` or ``PATH``; without it these tests skip.
"""

import os
import shutil
import stat
import subprocess
import warnings
from pathlib import Path

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import pyafx
from pyafx.examples import EXAMPLES_DIR
from pyafx.formats.mpeg4_export import prepare, restore
from tests.conftest import TESTDATA
from tests.formats.test_roundtrip_property import MPEG4_ROOTS, _node


def _mp4box() -> str | None:
    exe = os.environ.get("PYAFX_MP4BOX") or shutil.which("MP4Box")
    return exe if exe and Path(exe).is_file() else None


@pytest.fixture(scope="module")
def mp4box(tmp_path_factory) -> str:
    exe = _mp4box()
    if exe is None:
        pytest.skip("MP4Box not found (set PYAFX_MP4BOX or put MP4Box on PATH)")
    if not os.access(exe, os.X_OK):  # e.g. a read-only copy: run it from a private one
        copy = tmp_path_factory.mktemp("mp4box") / "MP4Box"
        shutil.copy(exe, copy)
        copy.chmod(copy.stat().st_mode | stat.S_IXUSR)
        exe = str(copy)
    return exe


SCENES = (sorted(p for p in (TESTDATA / "gpac-bt").glob("*.bt") if ".gpac-written" not in p.name)
          + sorted(EXAMPLES_DIR.glob("*.bt")) + sorted(EXAMPLES_DIR.glob("*.x3dv"))
          + sorted((TESTDATA / "x3d-multitexture").glob("*.x3d"))
          + sorted((TESTDATA / "gltf-morph").glob("*/glTF/*.gltf")))
#: XMT-A for a smaller sample (the same writer code serves both but the node encoding).
XMT_SCENES = [p for p in SCENES if p.suffix in (".gltf", ".bt")][::2] + sorted(
    (TESTDATA / "x3d-multitexture").glob("*.x3d"))[:3]


#: Defaults in GPAC's node tables that differ from the standard's (docs/standard.md §2.1).
GPAC_DEFAULTS = {"DepthImageV2": {"fieldOfView": [0.75, 0.75], "splatMinMax": [0.115, 0.975]}}


#: Root types of the random sample: the scene parts pyafx works with. (The whole MPEG-4
#: table also reaches nodes where GPAC itself does not round-trip, e.g. an empty
#: NavigationInfo.type, which it drops.)
SAMPLE_ROOTS = [d for d in MPEG4_ROOTS if d.name in ("Shape", "Transform", "MorphShape", "DepthImageV2")]

#: Nodes GPAC itself does not carry through encode + decode unchanged, left out of the
#: random sample (found by this test): what MP4Box does to each.
GPAC_CHANGES = {
    "BitWrapper": "-bt writes the buffer back as a data: URL",
    "Quadric": "-mp4 refuses it in XMT",
}


def _expected(scene):
    """The original, apart from the listed, warned losses (X3D → MPEG-4 conversions)."""
    return restore(prepare(scene, lossy=True)[0])


def _round_trip(mp4box: str, scene, fmt: str, folder: Path):
    src = folder / f"scene.{fmt}"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        pyafx.dump(scene, src, lossy=True)
    r = subprocess.run([mp4box, "-quiet", "-mp4", src.name], cwd=folder, capture_output=True, text=True,
                       timeout=120)
    out = (r.stdout + r.stderr).strip()
    assert r.returncode == 0, out
    assert "warn" not in out.lower() and "error" not in out.lower(), out
    dec = folder / "decoded"
    dec.mkdir()
    shutil.copy(folder / "scene.mp4", dec / "scene.mp4")   # -bt writes scene.bt beside the .mp4
    r = subprocess.run([mp4box, "-quiet", f"-{fmt}", "scene.mp4"], cwd=dec, capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    back = pyafx.load(dec / f"scene.{fmt}")
    for n in back.nodes():
        # MP4Box omits DepthImageV2 fields equal to GPAC's own defaults (docs/decisions.md)
        for name, value in GPAC_DEFAULTS.get(n.type_name, {}).items():
            if not n.is_set(name):
                n.set(name, value)
    return back


@pytest.mark.parametrize("path", SCENES, ids=lambda p: p.name)
def test_bt_encodes_and_decodes_to_the_same_scene(mp4box, path, tmp_path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        scene = pyafx.load(path)
    back = _round_trip(mp4box, scene, "bt", tmp_path)
    want = _expected(scene)
    assert back == want
    assert [(b.animation, b.track.times_s.tolist()) for b in back.weight_tracks] == \
        [(b.animation, b.track.times_s.tolist()) for b in want.weight_tracks]


@pytest.mark.parametrize("path", XMT_SCENES, ids=lambda p: p.name)
def test_xmt_encodes_and_decodes_to_the_same_scene(mp4box, path, tmp_path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        scene = pyafx.load(path)
    back = _round_trip(mp4box, scene, "xmt", tmp_path)
    assert back == _expected(scene) and len(back.weight_tracks) == len(scene.weight_tracks)


# derandomize: the same examples on every run, so CI cannot fail by drawing a new one
@settings(max_examples=8, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                 HealthCheck.function_scoped_fixture])
@given(st.lists(_node(SAMPLE_ROOTS, mpeg4=True, exclude=frozenset(GPAC_CHANGES)), min_size=1, max_size=2),
       st.sampled_from(["bt", "xmt"]))
def test_random_mpeg4_scenes_survive_mp4box(mp4box, tmp_path_factory, roots, fmt):
    from pyafx.scene.scene import Scene

    scene = Scene(roots=roots, format="bt")
    if fmt == "xmt":
        # GPAC's XMT reader skips empty attributes (an empty list field reads as its
        # default); pyafx warns when it writes one (docs/mpeg4-export.md)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            pyafx.dumps(scene, "xmt", lossy=True)
        assume(not any("empty list field" in str(w.message) for w in caught))
    back = _round_trip(mp4box, scene, fmt, tmp_path_factory.mktemp("h"))
    assert back == scene
