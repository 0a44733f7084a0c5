"""Shared fixtures: where the project's shared test data lives."""

from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
#: ../shared/testdata next to the repository (also in CI's fresh clone).
TESTDATA = REPO.parent / "shared" / "testdata"


def require_data(path: Path) -> Path:
    """``path`` (under :data:`TESTDATA`), failing the calling test when it is missing:
    the shared data is part of every checkout, so its absence is a broken setup to
    report, never a reason to skip silently."""
    if not path.exists():
        pytest.fail(f"shared test data not found at {path}")
    return path


#: Mark for tests that read the shared data: fails them (via :func:`testdata`) if it is missing.
needs_testdata = pytest.mark.usefixtures("testdata")


@pytest.fixture(scope="session")
def testdata() -> Path:
    if not TESTDATA.is_dir():
        pytest.fail(f"shared test data not found at {TESTDATA}")
    return TESTDATA
