"""Shared fixtures: where the test data lives.

Every third-party file a test reads is copied into ``tests/data/`` (sources and
licences in ``tests/data/README.md``), so a fresh clone with nothing beside it runs
the whole suite. Only optional checks look outside the repository, through
:data:`CORPUS`, and they skip with a message when it is absent.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
#: The test data bundled with the repository: ``gltf-morph/``, ``x3d-multitexture/``,
#: ``gpac-bt/`` (see ``tests/data/README.md``).
TESTDATA = REPO / "tests" / "data"
#: GPAC's conformance corpus, which the project may read but not redistribute: an
#: optional extra for corpus reports (env ``PYAFX_CORPUS``, else the project's
#: shared folder beside the repository). Tests using it skip when it is absent.
CORPUS = Path(os.environ.get("PYAFX_CORPUS",
                             REPO.parent / "shared" / "testdata" / "gpac-testsuite"))


def require_data(path: Path) -> Path:
    """``path`` (under :data:`TESTDATA`), failing the calling test when it is missing:
    the data is part of the repository, so its absence is a broken checkout to
    report, never a reason to skip silently."""
    if not path.exists():
        pytest.fail(f"bundled test data not found at {path} (tests/data is part of the repository)")
    return path


def require_corpus() -> Path:
    """:data:`CORPUS`, skipping the calling test (with the reason) when it is absent."""
    if not CORPUS.is_dir():
        pytest.skip(f"optional GPAC testsuite corpus not found at {CORPUS} (set PYAFX_CORPUS)")
    return CORPUS


#: Mark for tests that read the bundled data: fails them (via :func:`testdata`) if it is missing.
needs_testdata = pytest.mark.usefixtures("testdata")


@pytest.fixture(scope="session")
def testdata() -> Path:
    if not TESTDATA.is_dir():
        pytest.fail(f"bundled test data not found at {TESTDATA} (tests/data is part of the repository)")
    return TESTDATA
