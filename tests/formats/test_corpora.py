"""Optional: a sample of the two public corpora loads (read in place from ../shared;
skipped without it). The full reports are docs/corpus-*.md (tools/corpus.py)."""

from __future__ import annotations

import signal
import warnings
from pathlib import Path

import pytest

import pyafx

SHARED = Path(__file__).resolve().parents[2].parent / "shared" / "testdata"
SUFFIXES = (".bt", ".wrl", ".x3dv", ".x3d")


def _sample(folder: Path, every: int) -> list[Path]:
    files = sorted(p for p in folder.rglob("*") if p.is_file() and p.name.lower().endswith(SUFFIXES))
    return files[::every]


def _load_all(files: list[Path]) -> tuple[int, list[str]]:
    """Files loaded, and every failure that is not pyafx's own error (an internal error)."""
    def timeout(*_):
        raise TimeoutError("over 60 s")

    old = signal.signal(signal.SIGALRM, timeout)
    loaded, internal = 0, []
    try:
        for f in files:
            signal.alarm(60)
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    pyafx.load(f)
                loaded += 1
            except pyafx.PyafxError:
                pass
            except Exception as e:  # noqa: BLE001 -- the assertion lists them
                internal.append(f"{f.name}: {type(e).__name__}: {e}")
            finally:
                signal.alarm(0)
    finally:
        signal.signal(signal.SIGALRM, old)
    return loaded, internal


@pytest.mark.parametrize("name, every, floor", [("titania", 40, 0.95), ("gpac-testsuite", 8, 0.95)])
def test_corpus_sample_loads(name, every, floor):
    folder = SHARED / name
    if not folder.is_dir():
        pytest.skip(f"{folder} is not there (an optional corpus)")
    files = _sample(folder, every)
    loaded, internal = _load_all(files)
    assert internal == []
    assert loaded >= floor * len(files), f"{loaded} of {len(files)} loaded"
