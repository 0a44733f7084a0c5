"""The parts of ``pyafx batch`` that need no cluster: globs → outputs, the journal and
its resume rule, one task run in process."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from pyafx.batch.inputs import check_unique, expand, glob_base, output_for
from pyafx.batch.journal import Journal, file_sha256, is_done, options_sha256, read
from pyafx.batch.tasks import check_paths, run_task
from pyafx.base.errors import PyafxError

BOX = '#VRML V2.0 utf8\nShape { geometry Box { } }\n'


def test_outputs_keep_the_path_below_the_glob_base(tmp_path):
    (tmp_path / "a" / "b").mkdir(parents=True)
    for rel in ("x.wrl", "a/x.wrl", "a/b/y.bt", "a/notes.txt"):
        (tmp_path / rel).write_text(BOX)
    found, skipped = expand([str(tmp_path / "**" / "*")], {".wrl", ".bt"})
    rels = sorted(str(r) for _, r in found)
    assert rels == ["a/b/y.bt", "a/x.wrl", "x.wrl"] and skipped == 1
    assert glob_base(str(tmp_path / "**" / "*")) == tmp_path
    outs = {str(r): output_for(r, Path("/o"), ".png") for _, r in found}
    assert outs["a/x.wrl"] == Path("/o/a/x.png") and outs["x.wrl"] == Path("/o/x.png")


def test_two_inputs_writing_one_output_are_refused_by_name():
    with pytest.raises(PyafxError, match="/i/x.bt and /i/x.wrl would both write /o/x.png"):
        check_unique([(Path("/i/x.bt"), Path("/o/x.png")), (Path("/i/x.wrl"), Path("/o/x.png"))])


def test_resume_rule(tmp_path):
    src, out = tmp_path / "a.wrl", tmp_path / "a.x3dv"
    src.write_text(BOX)
    sha, opts = file_sha256(src), options_sha256("convert", {"to": "x3d"})
    rec = {"input": str(src), "output": str(out), "status": "ok", "input_sha256": sha, "options_sha256": opts}
    assert not is_done(rec, sha, opts)                       # the output is missing
    out.write_text("x")
    assert is_done(rec, sha, opts)
    assert not is_done(dict(rec, status="failed"), sha, opts)
    assert not is_done(rec, file_sha256(out), opts)          # another input
    assert not is_done(rec, sha, options_sha256("convert", {"to": "gltf"}))


def test_journal_keeps_one_line_per_input_and_survives_a_torn_line(tmp_path):
    path = tmp_path / "pyafx-batch.jsonl"
    j = Journal(path, {})
    j.add({"input": "a", "status": "failed"})
    j.add({"input": "b", "status": "ok"})
    j.add({"input": "a", "status": "ok"})
    j._fh.write('{"input": "c", "sta')                       # a killed job's last line
    j._fh.flush()
    assert read(path) == {"a": {"input": "a", "status": "ok"}, "b": {"input": "b", "status": "ok"}}
    j.close()
    lines = [json.loads(l) for l in path.read_text().splitlines()]
    assert lines == [{"input": "a", "status": "ok"}, {"input": "b", "status": "ok"}]


def test_a_task_records_its_input_error_with_the_place(tmp_path):
    bad = tmp_path / "bad.wrl"
    bad.write_text("#VRML V2.0 utf8\nShape { geometry Box { size 1 2 } }\n")
    rec = run_task("convert", str(bad), str(tmp_path / "bad.x3dv"), {})
    assert rec["status"] == "failed" and rec["error"].startswith(f"{bad}:2:")
    assert not (tmp_path / "bad.x3dv").exists()
    rec = run_task("validate", str(bad), None, {})
    assert rec["status"] == "failed"


def test_validate_task_reports_rule_problems(tmp_path):
    from tests.conftest import TESTDATA, require_data

    ok = tmp_path / "ok.wrl"
    ok.write_text(BOX)
    assert run_task("validate", str(ok), None, {}) | {"seconds": 0, "worker": ""} == {
        "input": str(ok), "output": None, "status": "ok", "warnings": [], "error": None,
        "seconds": 0, "worker": ""}
    # GPAC's writing of a PointTextureV2 whose depth array is one value short
    bad = require_data(TESTDATA / "bifs" / "bad_pointtexture.gpac.bt")
    rec = run_task("validate", str(bad), None, {})
    assert rec["status"] == "failed"
    assert rec["error"].startswith(f"1 problem(s): {bad}:36:5: ") and "depth array ends early" in rec["error"]


def test_path_check_names_the_path(tmp_path):
    assert check_paths([str(tmp_path / "missing.bt")], None) == \
        [f"cannot read {tmp_path / 'missing.bt'} (no such file there)"]
    assert check_paths([], str(tmp_path / "new" / "out")) == []
