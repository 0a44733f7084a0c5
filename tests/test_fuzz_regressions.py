"""Every input the fuzz campaign found (tests/data/bad/fuzz/) now gets the right,
located PyafxError (issue 26: each crash becomes a regression file and a test)."""

from __future__ import annotations

import re
import sys
from pathlib import Path

import pytest

import pyafx
from pyafx.base.errors import AccessError, FormatError, ParseError

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tools"))
from fuzz_harnesses import HARNESSES, has_place  # noqa: E402

BAD = Path(__file__).resolve().parent / "data" / "bad" / "fuzz"

CASES = [
    ("ply_duplicate_property.ply", "ply", FormatError, r"fuzz\.ply: element 'vertex' declares property 'x' more than once"),
    ("xmt_unknown_encoding.xmt", "xmt", ParseError, r"fuzz\.xmt:1:1: malformed XML"),
    ("gltf_wrong_json_type.gltf", "gltf", FormatError,
     r"fuzz\.gltf: malformed glTF: a property holds a value of a JSON type the glTF 2\.0 schema does not allow"),
    ("gltf_extensions_required_number.gltf", "gltf", FormatError,
     r"fuzz\.gltf: malformed glTF: .*TypeError: 'int' object is not iterable"),
    ("ply_header_without_newline.ply", "ply", FormatError,
     r"fuzz\.ply: byte 55: end_header is the file's last line \(no newline, no data\)"),
    ("ply_huge_count.ply", "ply", FormatError,
     r"fuzz\.ply: header line 3: element 'vertex' declares 99999999999999999999999 items, more than any file holds"),
    ("vrml1_bad_character.wrl", "vrml", ParseError, r"fuzz\.wrl:4:3: unexpected character '\\x01'"),
    ("gltf_asset_not_object.gltf", "gltf", FormatError, r"fuzz\.gltf: not a glTF 2\.0 file"),
    ("gltf_deep_nesting.gltf", "gltf", FormatError, r"fuzz\.gltf: not glTF JSON \(nested deeper"),
    ("bifs_normal_zero_bits.mp4", "mp4", FormatError,
     r"fuzz\.mp4: track 1 AU 0 \(at 0 ms\): bit 1163: a normal quantised with 0 bits"),
    ("bifs_script_mfimage_field.mp4", "mp4", FormatError,
     r"fuzz\.mp4: track 1 AU 0 \(at 0 ms\): bit 407: Script 'N2'\.on_changed: field type MFImage \(code 41\)"),
    ("gltf_buffer_scheme.gltf", "gltf", AccessError,
     r"fuzz\.gltf: buffers\[0\]\.uri: URL 'tata:application/octet-stream;base64,AAAA' uses the 'tata' scheme"),
]

#: Inputs that load (liberal reading) and then crashed a later stage: the validator, a
#: writer or the render. Now every stage runs, and the scene's warnings or ``check``'s
#: report say what was wrong (the pattern).
LOADED = [
    ("wrong_node_type_coord.wrl", "vrml", r"a Appearance node cannot be a value of coord \(needs SFCoordinateNode\)"),
    ("url_nul_byte.wrl", "vrml", None),
    ("url_name_too_long.wrl", "vrml", None),
    ("descriptor_bare_token.bt", "bt", None),
    ("descriptor_nul_in_value.bt", "bt", None),
    ("descriptor_list_without_brackets.bt", "bt", None),
    ("xmt_empty_node_field.xmt", "xmt", None),
    ("gltf_extras_bad_field.gltf", "gltf", r"materials\[0\]\.extras\.pyafx\.Material: Material has no field 'tranpsarency'; "
                                           r"ignored.*Material\.shininess cannot hold 'shiny'"),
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


@pytest.mark.parametrize("name, harness, said", LOADED, ids=[c[0] for c in LOADED])
def test_fuzz_find_loads_and_goes_through_every_stage(name, harness, said):
    data = (BAD / name).read_bytes()
    h = HARNESSES[harness]
    assert h.run(data, render=True) == "loaded"      # check, every writer, the render: no crash
    if said is not None:
        scene = pyafx.load(h.path())
        text = " ".join(scene.warnings + [str(e) for e in pyafx.check(scene).errors])
        assert re.search(said, text), text


def test_a_nul_in_a_url_is_refused_by_name():
    from pyafx.base.errors import AccessError
    from pyafx.media.images import resolve_url

    with pytest.raises(AccessError, match="holds a NUL character"):
        resolve_url("a\0b.png", BAD)
    with pytest.raises(AccessError, match=r"cannot name a file \(a name over 255 bytes"):
        resolve_url("m" * 300 + ".png", BAD)


def test_a_bare_token_in_a_descriptor_list_is_left_out_of_xmt():
    scene = pyafx.load(BAD / "descriptor_bare_token.bt")
    xmt = pyafx.dumps(scene, "xmt")
    assert "<ES_Descriptor" in xmt and ">X<" not in xmt
    es = pyafx.loads(xmt, "xmt").iod.get("esDescr")
    es = es if isinstance(es, list) else [es]
    assert [d.get("ES_ID") for d in es] == ["1"]      # the descriptor itself is kept


def test_every_regression_file_has_a_case():
    assert sorted(p.name for p in BAD.iterdir() if p.name != "README.md") == \
        sorted(c[0] for c in CASES + LOADED)


def test_a_character_xml_cannot_hold_in_a_descriptor_is_a_writer_refusal():
    scene = pyafx.load(BAD / "descriptor_nul_in_value.bt")
    with pytest.raises(FormatError, match=r"character U\+0000 cannot be written in XML \(use \.bt, \.wrl or \.x3dv\)"):
        pyafx.dumps(scene, "xmt")
    assert '"a\x00.png"' in pyafx.dumps(scene, "bt")       # BT carries it


def test_a_descriptor_list_of_one_without_brackets_is_written_to_xmt():
    scene = pyafx.load(BAD / "descriptor_list_without_brackets.bt")
    back = pyafx.loads(pyafx.dumps(scene, "xmt"), "xmt")
    assert [d.get("ES_ID") for d in back.iod.get("esDescr")] == ["1"]


def test_an_empty_node_field_wrapper_in_xmt_is_null():
    scene = pyafx.load(BAD / "xmt_empty_node_field.xmt")
    assert scene.roots[0].children[0].geometry is None
