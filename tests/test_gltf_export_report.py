"""tools/gltf_export_report.py: PSNR rows for written .glb files, exclusions with reasons."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]


def _tool():
    if str(ROOT / "tools") not in sys.path:
        sys.path.insert(0, str(ROOT / "tools"))
    import gltf_export_report

    return gltf_export_report


def test_psnr_known_answers():
    t = _tool()
    a = np.zeros((4, 4, 4))
    assert math.isinf(t.psnr(a, a))
    b = a.copy()
    b[..., :3] = 0.01                         # MSE 1e-4 → 40 dB; alpha is not compared
    b[..., 3] = 1.0
    assert t.psnr(a, b) == pytest.approx(40.0, abs=1e-9)


def test_rows_compare_exclude_and_refuse(tmp_path):
    t = _tool()
    (tmp_path / "box.wrl").write_text("#VRML V2.0 utf8\nShape { appearance Appearance { material Material { "
                                      "diffuseColor 1 0 0 } } geometry Box { } }\n")
    (tmp_path / "empty.wrl").write_text('#VRML V2.0 utf8\nWorldInfo { title "x" }\n')
    (tmp_path / "bad.wrl").write_text("#VRML V2.0 utf8\nShape { geometry Box { size 1 } }\n")
    keep = tmp_path / "keep"
    keep.mkdir()
    rows = {p: t.run_one(str(tmp_path / p), 24, str(keep)) for p in ("box.wrl", "empty.wrl", "bad.wrl")}
    assert rows["box.wrl"]["kind"] == "compared" and math.isinf(rows["box.wrl"]["psnr"])
    assert Path(rows["box.wrl"]["glb"]).read_bytes()[:4] == b"glTF"
    assert rows["empty.wrl"] == {**rows["empty.wrl"], "kind": "excluded", "reason": "draws nothing in 3D"}
    assert rows["bad.wrl"]["kind"] == "excluded" and rows["bad.wrl"]["reason"].startswith("does not load")
