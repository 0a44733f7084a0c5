"""Issue 27's small CLI surprises: a folder as the input file, MP4 errors that name the file."""

from __future__ import annotations

import re

import numpy as np
import pytest
from click.testing import CliRunner

from pyafx.cli.main import main
from pyafx.examples import EXAMPLES_DIR

COMMANDS = [["info"], ["validate"], ["render", "-o", "{tmp}/x.png"], ["convert", "{dir}", "{tmp}/x.wrl"],
            ["animate", "-o", "{tmp}/x.gif"], ["morph", "--def", "A", "--weights", "1", "-o", "{tmp}/x.wrl"],
            ["dibr", "make", "-o", "{tmp}/x.bt"], ["dibr", "points", "-o", "{tmp}/x.ply"], ["view", "--no-browser"]]


@pytest.mark.parametrize("args", COMMANDS, ids=lambda a: " ".join(a[:2]))
def test_a_folder_as_the_input_file_is_one_line_and_exit_1(tmp_path, args):
    folder = tmp_path / "scene.bt"
    folder.mkdir()
    words = [a.format(tmp=tmp_path, dir=folder) for a in args]
    if str(folder) not in words:
        words.insert(2 if words[0] in ("dibr",) else 1, str(folder))
    r = CliRunner().invoke(main, words)
    assert r.exit_code == 1, r.output
    lines = r.stderr.strip().splitlines()
    assert lines == [f"pyafx: error: {folder}: is a folder, not a file"]


# ------------------------------------------------------------ MP4 errors name the file
def _frames(path, size):
    from pyafx.media.frames import FrameWriter

    with FrameWriter(path, fps=5) as w:
        w.add(np.zeros((size[1], size[0], 3), np.uint8))


def test_a_too_small_mp4_is_an_error_naming_the_file(tmp_path):
    pytest.importorskip("av")
    from pyafx.base.errors import PyafxError

    out = tmp_path / "tiny.mp4"
    with pytest.raises(PyafxError, match=re.escape(str(out)) + ".*2x2"):
        _frames(out, (1, 1))
    assert not out.exists()
    r = CliRunner().invoke(main, ["animate", str(EXAMPLES_DIR / "ifs.bt"), "-o", str(out), "--duration", "0.2",
                                  "--fps", "5", "--size", "1x1"])
    assert r.exit_code == 1 and r.stderr.strip().splitlines() == [
        f"pyafx: error: {out}: an MP4 frame needs at least 2x2 pixels, got 1x1"]


def test_an_encoder_failure_names_the_file(tmp_path, monkeypatch):
    av = pytest.importorskip("av")
    from pyafx.base.errors import PyafxError

    def broken(*a, **k):
        raise av.error.ValueError(22, "Invalid argument")
    monkeypatch.setattr(av.VideoFrame, "from_ndarray", broken)
    out = tmp_path / "x.mp4"
    with pytest.raises(PyafxError, match=re.escape(str(out)) + ": cannot encode MP4"):
        _frames(out, (8, 8))


def test_without_pyav_the_mp4_errors_name_the_file(tmp_path, monkeypatch):
    import sys

    from pyafx.base.errors import PyafxError
    from pyafx.media import video

    monkeypatch.setitem(sys.modules, "av", None)          # import av raises ImportError
    out = tmp_path / "x.mp4"
    with pytest.raises(PyafxError, match=re.escape(str(out)) + ": writing MP4 needs PyAV"):
        _frames(out, (8, 8))
    movie = tmp_path / "m.mp4"
    movie.write_bytes(b"\0" * 16)
    with pytest.raises(PyafxError, match=re.escape(str(movie)) + ": decoding a video MovieTexture needs PyAV"):
        video._video_info(movie)
