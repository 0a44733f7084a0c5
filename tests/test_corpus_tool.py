"""tools/corpus.py: every file gets a row, failures are classified, hangs become timeouts."""

import gzip
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _corpus():
    # imported by name (not from a spec) so the spawned worker processes can import it too
    if str(ROOT / "tools") not in sys.path:
        sys.path.insert(0, str(ROOT / "tools"))
    import corpus

    return corpus


def test_report_rows_reasons_and_timeouts(tmp_path):
    corpus = _corpus()
    d = tmp_path / "scenes"
    d.mkdir()
    (d / "good.wrl").write_text("#VRML V2.0 utf8\nShape { geometry Box { size 1 2 3 } }\n")
    (d / "zipped.wrl.gz").write_bytes(gzip.compress(b"#VRML V2.0 utf8\nGroup { }\n"))
    (d / "unknown.bt").write_text("Frobnicator { }\n")
    (d / "bad_index.wrl").write_text("#VRML V2.0 utf8\nShape { geometry IndexedFaceSet { "
                                     "coord Coordinate { point [0 0 0] } coordIndex [0 5 0 -1] } }\n")
    (d / "old.wrl").write_text("#VRML V1.0 ascii\nSeparator {\n")   # unclosed
    (d / "notes.txt").write_text("not a scene")
    out, js = tmp_path / "r.md", tmp_path / "r.json"
    assert corpus.main([str(d), "--no-render", "--timeout", "60", "--out", str(out), "--json", str(js)]) == 0
    rows = {Path(r["file"]).name: r for r in json.loads(js.read_text())}
    assert sorted(rows) == ["bad_index.wrl", "good.wrl", "old.wrl", "unknown.bt", "zipped.wrl.gz"]
    assert corpus.outcome(rows["good.wrl"]) == "ok" and corpus.outcome(rows["zipped.wrl.gz"]) == "ok"
    assert corpus.outcome(rows["unknown.bt"]) == "validate"   # read liberally: kept, and an error
    assert corpus.outcome(rows["bad_index.wrl"]) == "validate"
    assert "not closed" in rows["old.wrl"]["stages"]["load"]
    assert not any(r.get("crash") for r in rows.values())
    text = out.read_text()
    assert "| load | 4 (80.0%) |" in text
    assert "unknown node type 'Frobnicator' (kept as written, not drawn)" in text
    assert "## Warnings by kind" in text and "unknown node type 'Frobnicator': kept as written" in text


def test_a_file_over_the_time_limit_is_a_timeout_row(tmp_path):
    corpus = _corpus()
    big = tmp_path / "big.bt"
    big.write_text("WorldInfo { info [" + ' "a"' * 400_000 + " ] }\n")
    runner = corpus.Runner(timeout_s=0.05, render=False)
    try:
        row = runner.run(big)
        assert row.get("timeout") and corpus.outcome(row) == "load"
        good = tmp_path / "g.bt"
        good.write_text("Group { }")
        runner.timeout_s = 60
        assert corpus.outcome(runner.run(good)) == "ok"   # a fresh worker carries on
    finally:
        runner.close()
