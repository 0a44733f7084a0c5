"""Malformed input: a clear error with its place, no hang, no crash, bounded memory."""

import tracemalloc

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import pyafx
from pyafx.base.errors import ParseError

from ..conftest import TESTDATA


@pytest.mark.parametrize("text, message, line_col", [
    ("Group { children [ Shape {", "file ends inside Shape", "1:20"),
    ("Group { children [ ] } }", "expected a node or statement, found '}'", "1:24"),
    ("Box { size 1 two 3 }", "SFVec3f needs 3 numbers, found 'two'", "1:14"),
    ("Box { sise 1 2 3 }", "Box has no field 'sise'", "1:7"),
    ("Group { children [ Teapot { } ] }", "unknown node type 'Teapot'", "1:20"),
    ("Group { children [ USE NOPE ] }", "USE of 'NOPE', which no DEF before it defines", "1:24"),
    ("DEF A Group { children [ USE A ] }", "USE A inside the definition of A", "1:30"),
    ("Shape { geometry Box { } geometry 3 }", "expected a node, found '3'", "1:35"),
    ("IndexedFaceSet { coordIndex [0 1 2.5] }", "expected an integer, found '2.5'", "1:34"),
    ("Coordinate { point [0 0 0, 1 1] }", "MFVec3f needs a multiple of 3 numbers, found 5", "1:20"),
    ("WorldInfo { title 3 }", "expected a string", "1:19"),
    ("PixelTexture { image 100000 100000 3 0 }", "over the limit", "1:16"),
    ("PixelTexture { image 2 2 1 0 0 0 }", "needs 4 pixel values, found 3", None),
    ('WorldInfo { title "open string }', "unexpected character", "1:19"),
    ("Group { children [ Shape { } ", "unterminated '[' of a node list", "1:18"),
])
def test_malformed_text_names_its_place(text, message, line_col):
    with pytest.raises(ParseError) as ei:
        pyafx.loads(text, "bt", filename="bad.bt")
    msg = str(ei.value)
    assert message in msg
    assert msg.startswith("bad.bt:")
    if line_col:
        assert msg.startswith(f"bad.bt:{line_col}:"), msg


def test_deep_nesting_is_refused_quickly():
    depth = 10_000
    text = "Group { children [ " * depth + "] }" * depth
    with pytest.raises(ParseError, match="nested deeper than"):
        pyafx.loads(text, "bt")


def test_huge_claims_do_not_allocate():
    tracemalloc.start()
    with pytest.raises(ParseError):
        pyafx.loads("PixelTexture { image 100000 100000 4 0 }", "bt")
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 10e6


@settings(max_examples=300, deadline=None)
@given(st.text(alphabet='{}[]",#.0123456789 \nDEFUSEGroupchildrenShapeBoxsizeTRUEAT', max_size=80))
def test_random_text_only_ever_raises_parse_errors(text):
    try:
        pyafx.loads(text, "bt")
    except ParseError:
        pass


def test_every_truncation_of_a_real_file_is_handled():
    text = (TESTDATA / "gpac-bt" / "morph_anim.bt").read_text()
    for cut in range(0, len(text), 7):
        try:
            pyafx.loads(text[:cut], "bt")
        except ParseError as e:
            assert e.location is not None and e.location.line is not None
