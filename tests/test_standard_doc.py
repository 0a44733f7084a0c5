"""docs/standard.md is what pyafx does: its worked examples decode to the numbers it
states, those numbers follow its own formulas, and its code tables list the codes in
the order the node tables use."""

from __future__ import annotations

import re

import numpy as np
import pytest

import pyafx
import pyafx.dibr
from pyafx import morph
from pyafx.scene.nodes.texture import FUNCTION_NAMES, MODE_NAMES, SOURCE_NAMES

from .conftest import REPO

DOC = (REPO / "docs" / "standard.md").read_text(encoding="utf-8")


def _section(title: str) -> str:
    start = DOC.index(title)
    nxt = re.search(r"^#{2,3} ", DOC[start + len(title):], re.M)
    return DOC[start: start + len(title) + (nxt.start() if nxt else len(DOC))]


def _code_blocks(text: str) -> list[str]:
    return re.findall(r"```\n(.*?)```", text, re.S)


def _table_rows(text: str) -> list[list[str]]:
    rows = [[c.strip() for c in line.strip().strip("|").split("|")]
            for line in text.splitlines() if line.startswith("| ")]
    return [r for r in rows[1:] if not set(r[0]) <= set("-")]


def _floats(text: str) -> list[float]:
    return [float(x) for x in re.findall(r"[−-]?\d+(?:\.\d+)?", text.replace("−", "-"))]


def test_hand_written_depth_image_decodes_to_the_table(tmp_path):
    sec = _section("### 2.4 A DepthImageV2 written by hand")
    (bt,) = [b for b in _code_blocks(sec) if "DepthImageV2" in b]
    path = tmp_path / "hand.bt"
    path.write_text(bt)
    scene = pyafx.load(path)
    assert pyafx.check(scene).ok
    s = pyafx.dibr.decode(scene)

    colours = {"red": (1, 0, 0), "green": (0, 1, 0), "blue": (0, 0, 1), "white": (1, 1, 1)}
    expected = []
    for row in _table_rows(sec):
        if "empty" in row[3]:
            continue
        expected.append((colours[row[1]], _floats(row[4])))
    assert len(s.positions) == len(expected) == 3
    for k, (rgb, xyz) in enumerate(expected):
        np.testing.assert_allclose(s.colors[k, :3], rgb)
        np.testing.assert_allclose(s.positions[k], xyz, atol=1e-6)
    # one pixel spacing = fieldOfView / size = 1 unit, facing the camera (+Z)
    np.testing.assert_allclose(s.axis_u, [[1, 0, 0]] * 3, atol=1e-6)
    np.testing.assert_allclose(s.axis_v, [[0, 1, 0]] * 3, atol=1e-6)


def test_hand_written_table_follows_the_documented_formulas():
    """The table's numbers recomputed from §2.1's steps (AMD1-2, pixel centres, the
    orthographic mapping), independently of pyafx."""
    sec = _section("### 2.4 A DepthImageV2 written by hand")
    near, far, fov, pos_z, d_max = 1.0, 3.0, 2.0, 10.0, 255
    for row in _table_rows(sec):
        i, j = (int(v) for v in re.findall(r"\d+", row[0])[:2])
        d = int(row[2])
        if d == 0:
            assert "empty" in row[3]
            continue
        dist = near + (1 - (d - 1) / (d_max - 1)) * (far - near)
        u, v = (i + 0.5) / 2, (j + 0.5) / 2
        point = [(u - 0.5) * fov, (v - 0.5) * fov, pos_z - dist]
        assert _floats(row[3])[-1] == pytest.approx(dist)
        assert _floats(row[4]) == pytest.approx(point)


def test_morph_example_matches_its_comment():
    sec = _section("## 1. MorphShape")
    (bt,) = [b for b in _code_blocks(sec) if "DEF FACE" in b]
    shape = morph.evaluate(pyafx.loads(bt).find("FACE"))
    assert shape.geometry.coord.point[1].tolist() == [1.5, 0.0, 0.0]
    assert shape.appearance.material.diffuseColor.tolist() == [0.5, 0.0, 0.5]


def test_multitexture_code_tables_are_the_node_tables_codes():
    sec = _section("## 3. MultiTexture")
    tables = [t for t in re.split(r"\n\n", sec) if t.startswith("| ")]
    modes, sources, functions = (_table_rows(t) for t in tables[:3])
    assert [(int(r[0]), r[1]) for r in modes] == list(enumerate(MODE_NAMES))
    assert [(int(r[0]), r[1].strip("`").strip('"')) for r in sources] == list(enumerate(SOURCE_NAMES))
    assert [(int(r[0]), r[1].strip("`").strip('"')) for r in functions] == list(enumerate(FUNCTION_NAMES))


def test_separate_alpha_example_encodes_as_stated():
    from pyafx.scene.nodes.texture import decode_mode
    assert "`\"SUBTRACT / REPLACE\"` is 7 + 256·2 = 519" in DOC
    assert decode_mode("SUBTRACT / REPLACE") == 519
