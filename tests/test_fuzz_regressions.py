"""Every input the fuzz campaign found (tests/data/bad/fuzz/) now gets the right,
located PyafxError (issue 26: each crash becomes a regression file and a test)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

import pyafx
from pyafx.base.errors import FormatError, ParseError

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tools"))
from fuzz_harnesses import HARNESSES, has_place  # noqa: E402

BAD = Path(__file__).resolve().parent / "data" / "bad" / "fuzz"

CASES = [
    ("ply_duplicate_property.ply", "ply", FormatError, r"fuzz\.ply: element 'vertex' declares property 'x' more than once"),
    ("xmt_unknown_encoding.xmt", "xmt", ParseError, r"fuzz\.xmt:1:1: malformed XML"),
]


@pytest.mark.parametrize("name, harness, error, message", CASES, ids=[c[0] for c in CASES])
def test_fuzz_find_gets_a_located_error(name, harness, error, message):
    h = HARNESSES[harness]
    p = h.path()
    p.write_bytes((BAD / name).read_bytes())
    with pytest.raises(error, match=message) as e:
        (h.load or pyafx.load)(p)
    assert has_place(e.value)
    assert h.run((BAD / name).read_bytes(), render=False) == "refused"


def test_every_regression_file_has_a_case():
    assert sorted(p.name for p in BAD.iterdir() if p.name != "README.md") == sorted(c[0] for c in CASES)
