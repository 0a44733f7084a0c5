"""pyafx against Castle Game Engine's MultiTexture screenshots (tools/castle_table.py).

Every textured region must agree with Castle's screenshot within 6/255 (mean
colour per channel), except the documented disagreements
(``KNOWN_DISAGREEMENTS``: the reference contradicts docs/standard.md or its own caption, or a
texture is missing) and the documented Castle-only ambient term on two-sided
IndexedFaceSets (see docs/castle-conformance.md).
"""

import importlib.util
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
spec = importlib.util.spec_from_file_location("castle_table", ROOT / "tools" / "castle_table.py")
castle = importlib.util.module_from_spec(spec)
sys.modules["castle_table"] = castle   # dataclasses look their module up there
spec.loader.exec_module(castle)

from ..conftest import needs_testdata  # noqa: E402

pytestmark = needs_testdata


@pytest.mark.filterwarnings("ignore::UserWarning")
@pytest.mark.parametrize("name", castle.scene_names() if castle.DATA.is_dir() else [])
def test_scene_agrees_with_castle(name):
    results, _, _ = castle.compare_scene(name)
    assert results, "no textured regions found"
    bad = [(r.quad, r.mode, r.ours.round(1).tolist(), r.theirs.round(1).tolist())
           for r in results if r.verdict == "DISAGREE"]
    assert not bad
    # the known disagreements are real ones (else the list is stale)
    for r in results:
        if (r.scene, r.quad) in castle.KNOWN_DISAGREEMENTS and (r.scene, r.quad) != ("modes_blend", 1):
            assert r.difference > castle.TOLERANCE


def test_every_scene_is_compared():
    names = castle.scene_names()
    assert len(names) == 13
