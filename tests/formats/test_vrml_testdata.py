"""Every real file in tests/data loads, validates (or fails for a stated reason)
and round-trips through our writer with identical values."""

from pathlib import Path

import numpy as np
import pytest

import pyafx
from pyafx.scene.validate import check

from ..conftest import TESTDATA

BT = sorted((TESTDATA / "gpac-bt").glob("*.bt"))
X3DV = sorted((TESTDATA / "x3d-multitexture").glob("*.x3dv"))
# Files that must fail validation, with the reason (GPAC accepts them; the standard does not).
EXPECTED_INVALID = {
    "dibr_point.bt": "depth array ends early",
    "dibr_point.gpac-written.bt": "depth array ends early",
}


@pytest.mark.parametrize("path", BT + X3DV, ids=lambda p: p.name)
def test_loads_validates_and_round_trips(path: Path):
    scene = pyafx.load(path)
    rep = check(scene)
    if path.name in EXPECTED_INVALID:
        assert any(EXPECTED_INVALID[path.name] in str(e) for e in rep.errors), rep.errors
    else:
        assert rep.ok, [str(e) for e in rep.errors]
    for fmt in ("bt", "wrl", "x3dv"):
        if scene.commands and fmt != "bt":
            continue
        if fmt == "bt" and path.suffix == ".x3dv":
            continue  # X3D → MPEG-4 conversions change the scene: tests/formats/test_mpeg4_export.py
        again = pyafx.loads(pyafx.dumps(scene, fmt), fmt, filename=str(path))
        assert again == scene, fmt


@pytest.mark.parametrize("ours", [p for p in BT if ".gpac-written" not in p.name], ids=lambda p: p.name)
def test_gpac_written_file_means_the_same_scene(ours: Path):
    """GPAC's MP4Box read our input and wrote it back: both files must give equal scenes."""
    theirs = ours.with_name(ours.stem + ".gpac-written.bt")
    assert theirs.exists()
    a, b = pyafx.load(ours), pyafx.load(theirs)
    assert a == b


def test_gpac_dibr_values_read_exactly():
    s = pyafx.load(TESTDATA / "gpac-bt" / "dibr_simple.bt")
    di = s.find("DI1")
    assert di.orthographic is False
    np.testing.assert_allclose(di.fieldOfView, [0.5, 0.6])
    np.testing.assert_allclose(di.splatMinMax, [0.2, 0.8])
    assert di.diTexture.texture.url == ["tex.png"]


def test_x3d_multitexture_strings_become_codes():
    s = pyafx.load(TESTDATA / "x3d-multitexture" / "subtract_and_force_alpha.x3dv")
    mts = [n for n in s.nodes() if n.type_name == "MultiTexture"]
    mt = mts[0]
    # "REPLACE", "SUBTRACT / SELECTARG2" (separate alpha: rgb + 256*(alpha+1))
    assert mt.mode.tolist() == [1, 7 + 256 * (18 + 1)]   # SELECTARG2 = 18
    # "", " / FACTOR"
    assert mt.source.tolist() == [0, 0 + 256 * (3 + 1)]
    text = pyafx.dumps(s, "x3dv")
    assert '"SUBTRACT / SELECTARG2"' in text


def test_x3d_header_round_trips():
    s = pyafx.load(TESTDATA / "x3d-multitexture" / "modes_blend.x3dv")
    assert s.x3d_version == "3.0" and s.profile == "Interchange"
    assert ("Texturing", "2") in s.components
    again = pyafx.loads(pyafx.dumps(s, "x3dv"), "x3dv")
    assert again.components == s.components and again.profile == s.profile


def test_proto_instances_are_expanded():
    s = pyafx.load(TESTDATA / "x3d-multitexture" / "modes_blend.x3dv")
    texts = [n for n in s.nodes() if n.type_name == "Text"]
    assert len(texts) == 4
    assert texts[0].string[0] == "BLENDDIFFUSEALPHA"
    assert not any("Text nodes are accepted and ignored" in w for w in s.warnings)   # Text is drawn


def test_shared_nodes_stay_shared():
    s = pyafx.load(TESTDATA / "gpac-bt" / "ifs.bt")
    shapes = [n for n in s.nodes() if n.type_name == "IndexedFaceSet"]
    assert shapes[0].coord is shapes[1].coord
    again = pyafx.loads(pyafx.dumps(s, "bt"), "bt")
    shapes2 = [n for n in again.nodes() if n.type_name == "IndexedFaceSet"]
    assert shapes2[0].coord is shapes2[1].coord


def test_timed_commands_are_read():
    s = pyafx.load(TESTDATA / "gpac-bt" / "morph_anim.bt")
    assert [b.time_ms for b in s.commands] == [1000, 2000, 3000]
    c = s.commands[1].commands[0]
    assert c.kind == "replace_field" and c.target is s.find("FACE") and c.field == "weights"
    np.testing.assert_array_equal(c.value, [0.5, 0.5])


def test_iod_is_kept_for_bt():
    s = pyafx.load(TESTDATA / "gpac-bt" / "morph.bt")
    assert s.iod.type_name == "InitialObjectDescriptor"
    assert s.iod.get("objectDescriptorID") == "1"
    text = pyafx.dumps(s, "bt")
    assert text.startswith("InitialObjectDescriptor {") and "BIFSConfig" in text
