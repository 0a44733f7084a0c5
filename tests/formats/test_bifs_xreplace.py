"""GPAC's extended replace (BT ``XREPLACE``, BIFS extended update 7) end to end, and the
GPAC BT syntax ``bifs-all.bt`` needs around it (``#define``/``#if``, ``AT D<ms>``,
``$RRGGBBAA`` colours, PROTOs and ROUTEs inside ``REPLACE SCENE BY``).

Oracles: ``tests/data/bifs/xreplace.mp4`` is MP4Box's encoding of ``src/xreplace.bt``
(every XREPLACE form); pyafx decodes it to the commands the BT reader makes of the source,
and pyafx's own encoding of the source is byte-identical to it, access unit by access
unit. GPAC's decoder cannot read most of these forms back (see docs/bifs.md), so
``MP4Box -bt`` is the oracle only for the forms it reads.
"""

from __future__ import annotations

import shutil
import subprocess

import numpy as np
import pytest

import pyafx
from pyafx.base.errors import ParseError
from pyafx.formats import bifs_write
from pyafx.formats.bt_preprocess import preprocess
from pyafx.formats.mp4 import loads_movie
from pyafx.scene.node import walk
from pyafx.scene.scene import Command, commands_equal
from pyafx.scene.timeline import scene_at
from tests.conftest import CORPUS, TESTDATA
from tests.formats.test_mp4box import mp4box  # noqa: F401  (the fixture)

DATA = TESTDATA / "bifs"
SRC = DATA / "src" / "xreplace.bt"
HEAD = SRC.read_text().split("AT 500")[0]


def _scene_aus(data: bytes) -> list[bytes]:
    return [s.data for t in loads_movie(data).tracks if t.handler == "sdsm" for s in t.samples]


def _xr(s) -> list[Command]:
    return [c for b in s.commands for c in b.commands]


def _defs(roots) -> dict:
    return {n.def_name: n for n in walk(roots) if n.def_name}


def test_bt_reader_gives_each_form_its_data():
    s = pyafx.load(SRC)
    got = [(c.target.def_name, c.field, c.index, c.index_from and (c.index_from[0].def_name, c.index_from[1]),
            c.child_field, c.value_from and (c.value_from[0].def_name, c.value_from[1])) for c in _xr(s)]
    assert got == [
        ("M1", "emissiveColor", None, None, None, None),
        ("M2", "emissiveColor", None, None, None, ("M1", "emissiveColor")),
        ("P", "point", 1, None, None, None),
        ("P", "point", -1, None, None, None),              # [LAST]
        ("P", "point", 0, None, None, None),               # [first]
        ("P", "point", None, ("SW", "whichChoice"), None, None),
        ("TR", "children", None, ("SW", "whichChoice"), "enabled", None),
        ("TR", "children", 0, None, "enabled", None),
        ("P", "point", 2, None, None, ("TX", "translation")),
        ("TX", "translation", None, None, None, ("TX", "scale")),
        ("P", "point", None, None, None, None),
        ("SH", "geometry", None, None, None, None),
        ("TR", "children", 2, None, "appearance", None),
        ("TR", "children", 2, None, None, None),
    ]
    assert all(c.kind == "xreplace" for c in _xr(s))
    np.testing.assert_array_equal(_xr(s)[0].value, [0, 1, 0])
    assert _xr(s)[6].value is False and _xr(s)[12].value is None
    np.testing.assert_array_equal(_xr(s)[10].value, [[1, 1], [2, 2]])
    assert _xr(s)[11].value.type_name == "Circle" and _xr(s)[13].value.type_name == "Shape"


def test_bt_writer_round_trip():
    s = pyafx.load(SRC)
    text = pyafx.dumps(s, format="bt")
    assert "XREPLACE TR.children[SW.whichChoice].enabled BY FALSE" in text
    assert "XREPLACE P.point[LAST] BY 7 7" in text and "XREPLACE M2.emissiveColor BY M1.emissiveColor" in text
    back = pyafx.loads(text, format="bt")
    assert len(_xr(back)) == len(_xr(s)) and all(commands_equal(a, b) for a, b in zip(_xr(s), _xr(back)))


def test_commands_equal_sees_each_part():
    a = _xr(pyafx.load(SRC))
    assert not commands_equal(a[5], a[4])                 # run-time index against a fixed one
    assert not commands_equal(a[6], a[7])                 # same child field, other index
    assert not commands_equal(a[1], a[0])                 # value from a node against a value
    b = pyafx.load(SRC)
    _xr(b)[8].value_from = (_xr(b)[8].value_from[0], "scale")
    assert not commands_equal(a[8], _xr(b)[8])


def test_mp4box_encoding_decodes_to_the_source():
    src, mp4 = pyafx.load(SRC), pyafx.load(DATA / "xreplace.mp4")
    assert len(_xr(mp4)) == len(_xr(src))
    assert all(commands_equal(a, b) for a, b in zip(_xr(src), _xr(mp4)))


def test_encoding_is_mp4box_s_bit_for_bit():
    ours = _scene_aus(bifs_write.dumps(pyafx.load(SRC), use_names=False))
    theirs = _scene_aus((DATA / "xreplace.mp4").read_bytes())
    assert len(ours) == len(theirs) == 3
    assert ours == theirs


def test_pyafx_encoding_reads_back():
    s = pyafx.load(SRC)
    back = pyafx.loads(bifs_write.dumps(s), format="mp4")
    assert all(commands_equal(a, b) for a, b in zip(_xr(s), _xr(back)))


def test_scene_at_applies_each_form_in_order():
    d = _defs(scene_at(pyafx.load(SRC), 0.7).roots)
    np.testing.assert_array_equal(d["M1"].get("emissiveColor"), [0, 1, 0])
    np.testing.assert_array_equal(d["M2"].get("emissiveColor"), [0, 1, 0])     # M1's, as replaced before
    # [0 0, 10 10, 20 0] -> [1]=5 5, [LAST]=7 7, [first]=3 3, [whichChoice=1]=4 4, [2]=TX.translation
    np.testing.assert_array_equal(d["P"].get("point"), [[3, 3], [4, 4], [1, 2]])
    np.testing.assert_array_equal(d["TX"].get("translation"), [1, 1])          # TX.scale
    assert d["TS1"].get("enabled") is False and d["TS2"].get("enabled") is False
    kids = _defs(scene_at(pyafx.load(SRC), 1.2).roots)["TR"].get("children")
    assert kids[2].type_name == "Shape" and kids[2].get("geometry").get("radius") == 2
    whole = pyafx.loads(HEAD + "AT 500 { XREPLACE P.point BY [1 1, 2 2] XREPLACE P.point[9] BY 8 8 }", format="bt")
    np.testing.assert_array_equal(_defs(scene_at(whole, 1).roots)["P"].get("point"), [[1, 1], [8, 8]])


@pytest.mark.parametrize("line,msg", [
    ("XREPLACE M1.emissiveColor[0] BY 1 1 1", "has no index"),
    ("XREPLACE P.point[0].x BY 1", "only an MFNode child has fields"),
    ("XREPLACE TR.children[7].enabled BY TRUE", "no child at index 7"),
    ("XREPLACE TR.children[0].nosuch BY TRUE", "has no field 'nosuch'"),
    ("XREPLACE P.point[NOPE.whichChoice] BY 1 1", "'NOPE' is no DEF name"),
    ("XREPLACE M1.emissiveColor BY TX.translation", "is an SFVec2f, the field replaced an SFColor"),
    ("XREPLACE M1.emissiveColor TO 0 0 0", "expected 'BY'"),
])
def test_bad_xreplace_is_refused_at_its_place(line, msg):
    with pytest.raises(ParseError, match=msg) as e:
        pyafx.loads(HEAD + "AT 500 {\n" + line + "\n}\n", format="bt")
    assert e.value.location.line == HEAD.count("\n") + 2


def test_xmt_writes_the_extended_forms_and_reads_them_back():
    s = pyafx.load(SRC)
    x = pyafx.dumps(s, format="xmt")
    assert 'atIndexNode="SW" atIndexField="whichChoice" atChildField="enabled" value="false"' in x
    assert 'fromNode="M1" fromField="emissiveColor"' in x
    back = pyafx.loads(x, format="xmt")
    pairs = list(zip(_xr(s), _xr(back)))
    extended = [(a, b) for a, b in pairs if a.index_from or a.child_field or a.value_from]
    assert len(extended) == 7 and all(commands_equal(a, b) for a, b in extended)
    # a fixed index and a plain value have no XMT-A spelling of their own: the Replace it acts as
    assert [b.kind for a, b in pairs[:5]] == ["replace_field", "xreplace", "replace_indexed",
                                              "replace_indexed", "replace_indexed"]


# ------------------------------------------------------------- GPAC's BT around it
def test_preprocessor_follows_gpac():
    text = ("#define S CylinderSensor\n#define OFF 0\n#if OF\nA\n#else\nB S\n#endif\n"
            "#if 0\nC\n#endif\nS{} XS S,\n")
    # #if OF: a prefix of the symbol OFF (GPAC compares the condition's length); its value 0.
    # Replacement is GPAC's: the first occurrence of a name, when a delimiter follows it; once
    # the value itself holds the name ("CylinderSensor" has an S before 'e'), nothing more.
    assert preprocess(text).split("\n") == ["", "", "", "", "", "B CylinderSensor", "", "", "", "",
                                            "CylinderSensor{} XS S,", ""]
    assert preprocess("# no directive\nBox {}") == "# no directive\nBox {}"


def test_relative_times_colours_and_scene_replace_protos_and_routes():
    s = pyafx.loads(HEAD.split("OrderedGroup")[0] + """
RAP AT 0 { REPLACE SCENE BY PROTO P [ exposedField SFColor c 1 1 1 ] { Material2D { emissiveColor IS c } }
  OrderedGroup { children [ DEF TS TouchSensor {} DEF CO Conditional { buffer { REPLACE LATER.enabled BY FALSE } }
    DEF LATER TouchSensor {} Background2D { backColor $FFAA00FF } ] }
  ROUTE TS.isOver TO CO.activate
  DEF R1 ROUTE TS.isActive TO CO.reverseActivate
}
AT 100 { REPLACE TS.enabled BY FALSE }
AT D200 { REPLACE TS.enabled BY TRUE }
""", format="bt")
    assert [b.time_ms for b in s.commands] == [0, 100, 300]
    assert [(r.to_field, r.name) for r in s.routes] == [("activate", None), ("reverseActivate", "R1")]
    roots = s.commands[0].commands[0].value
    bg = next(n for n in walk(roots) if n.type_name == "Background2D")
    np.testing.assert_allclose(bg.get("backColor"), [0xAA / 255, 0, 1], rtol=1e-6)   # the low 24 bits
    text = pyafx.dumps(s, format="bt")          # the ROUTEs written back inside the REPLACE SCENE block
    assert text.index("DEF R1 ROUTE TS.isActive TO CO.reverseActivate") > text.index("REPLACE SCENE BY")
    assert pyafx.loads(text, format="bt") == s


def test_buffer_in_a_proto_body_names_a_later_def():
    s = pyafx.loads(HEAD.split("OrderedGroup")[0] + """
PROTO P [ ] { Group { children [
  DEF A Conditional { buffer { REPLACE B.activate BY TRUE } }
  DEF B Conditional { } ] } }
Group { children [ P { } ] }
""", format="bt")
    inst = s.roots[0].get("children")[0]
    a, b = inst.get("children")
    cmd = a.get("buffer")[0]
    assert cmd.target is b and cmd.field == "activate"


def test_gpac_testsuite_bifs_all_reads_and_its_xreplaces_decode(tmp_path, mp4box):  # noqa: F811
    folder = CORPUS / "bifs"
    if not folder.is_dir():
        pytest.skip(f"{folder} is not there (an optional corpus)")
    d = tmp_path / "bifs"
    d.mkdir()
    (tmp_path / "auxiliary_files").symlink_to(CORPUS / "auxiliary_files")
    shutil.copy(folder / "bifs-all.bt", d)
    src = pyafx.load(d / "bifs-all.bt", allow_outside=True)
    assert pyafx.loads(pyafx.dumps(src, format="bt"), format="bt") == src
    assert pyafx.load(folder / "bifs-all-utf16.bt").commands
    subprocess.run([mp4box, "-mp4", "bifs-all.bt"], cwd=d, capture_output=True, timeout=300)
    mp4 = pyafx.load(d / "bifs-all.mp4", allow_outside=True)
    a = [c for c in _xr(src) if c.kind == "xreplace"]
    b = [c for c in _xr(mp4) if c.kind == "xreplace"]
    assert len(a) == len(b) == 2 and all(commands_equal(x, y) for x, y in zip(a, b))
    assert a[0].index_from[0].def_name == "SW" and a[0].child_field == "activate"
    assert a[1].value_from[0].def_name == "MYMAT"


def test_mp4box_reads_back_the_forms_its_decoder_handles(tmp_path, mp4box):  # noqa: F811
    """GPAC's decoder reads an XREPLACE with a fixed index and a value (it mis-reads the
    others: docs/bifs.md); pyafx's encoding of those gives the commands back."""
    text = HEAD + "AT 500 {\n XREPLACE P.point[1] BY 5 5\n XREPLACE P.point[first] BY 3 3\n}\n"
    (tmp_path / "x.mp4").write_bytes(bifs_write.dumps(pyafx.loads(text, format="bt")))
    r = subprocess.run([mp4box, "-bt", "x.mp4"], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    dump = (tmp_path / "x.bt").read_text()
    assert "XREPLACE P.point[1] BY 5 5" in dump and "XREPLACE P.point[0] BY 3 3" in dump
    back = pyafx.load(tmp_path / "x.bt")
    assert all(commands_equal(x, y) for x, y in zip(_xr(pyafx.loads(text, format="bt")), _xr(back)))


def test_encoder_refuses_what_it_cannot_code():
    from pyafx.formats.bifs.encoder import EncodeError

    s = pyafx.load(SRC)
    d = _defs(s.roots)
    s.commands[0].commands = [Command("xreplace", d["TR"], "children", 7, child_field="enabled", value=False)]
    with pytest.raises(EncodeError, match=r"command 0 \(xreplace\).*no child at index 7"):
        bifs_write.dumps(s)
    proto = pyafx.loads(HEAD.split("OrderedGroup")[0] + """
PROTO P [ exposedField SFBool on TRUE ] { TouchSensor { enabled IS on } }
OrderedGroup { children [ DEF I P { } ] }
AT 10 { XREPLACE I.on BY FALSE }
""", format="bt")
    with pytest.raises(EncodeError, match="PROTO instance's field is not coded"):
        bifs_write.dumps(proto)
