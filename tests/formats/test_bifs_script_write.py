"""BIFS Script encoding (SFScript, ``pyafx/formats/bifs/script_write.py``): known bit
strings built by hand from the coding, GPAC's expression split, GPAC's own encodings
(``tests/data/bifs/script.mp4``; with MP4Box, scripts encoded by it bit for bit), the
decoder reading every encoding back, and the refusals of what the coding cannot say."""

from __future__ import annotations

import subprocess

import pytest

import pyafx
from pyafx.formats import bifs, bifs_write
from pyafx.formats.bifs.bits import BitReader
from pyafx.formats.bifs.bitwriter import BitWriter
from pyafx.formats.bifs.encoder import EncodeError
from pyafx.formats.bifs.script import script_text
from pyafx.formats.bifs.script_write import ScriptSyntaxError, _Parser, script_bits, tokenize
from pyafx.formats.mp4 import loads_movie
from tests.conftest import TESTDATA
from tests.formats.test_mp4box import mp4box  # noqa: F401  (the fixture)


def _bits(text: str, ids: list[str]) -> str:
    w = BitWriter()
    script_bits(w, text, ids)
    n = w.pos
    return "".join(format(b, "08b") for b in w.getvalue())[:n]


def _name(s: str) -> str:
    return "".join(format(c, "08b") for c in s.encode()) + "00000000"


def _tree(expr: str):
    toks = tokenize(expr)
    return _Parser(toks).expression(0, len(toks))


def test_hand_built_function_bits():
    # reserved, function f(a) { return a+1; }, with the field "a" as identifier 0
    expected = ("1" + "1"                       # reserved, has function
                + "0" + _name("f")              # f: a new identifier, by name
                + "1" + "1" + "0" + "0"         # an argument: "a" seen (1), index 0 of 2 (1 bit); no more
                + "1"                           # compound statement
                + "1" + "011" + "1"             # a statement: return, with a value
                + "100011"                      # expression 35: +
                + "001011" + "1" + "0"          # identifier a (index 0 of 2)
                + "001010" + "1" + "00001" + "1"  # number: an integer of 1 bit, 1
                + "0"                           # no more expressions
                + "0"                           # no more statements
                + "0")                          # no more functions
    assert _bits("javascript: function f(a) { return a+1; }", ["a"]) == expected


def test_hand_built_statements_bits():
    # if/else, for with empty parts, while, break, continue, a real number, a string, booleans
    text = "javascript:function g(){if(x)y=true;else{y=false;}for(;;)break;while(1.5)continue;z='hi';}"
    b = _bits(text, [])
    expected = ("1" + "1" + "0" + _name("g") + "0" + "1"
                + "1" + "000" + "001011" + "0" + _name("x") + "0"       # if (x), a new identifier
                + "0" + "100" + "010001" + "001011" + "0" + _name("y") + "110000" + "1" + "0"  # y=true
                + "1" + "1" + "1" + "100" + "010001" + "001011" + "1" + "10" + "110000" + "0" + "0" + "0"
                + "1" + "001" + "0" + "0" + "0" + "0" + "101"           # for(;;) break (single statement)
                + "1" + "010" + "001010" + "0" + "0001" + "1010" + "0101" + "1111" + "0" + "0" + "110"
                + "1" + "100" + "010001" + "001011" + "0" + _name("z") + "001001" + _name("hi") + "0"
                + "0" + "0")
    assert b == expected


@pytest.mark.parametrize("expr, tree", [
    ("a-b-c", (36, (36, (11, "a"), (11, "b")), (11, "c"))),      # left to right
    ("a=b=c", (17, (11, "a"), (17, (11, "b"), (11, "c")))),      # right to left
    ("a+b*c", (35, (11, "a"), (37, (11, "b"), (11, "c")))),
    ("a<<b+c", (35, (45, (11, "a"), (11, "b")), (11, "c"))),     # GPAC ranks << with + (its table)
    ("-x++", (1, (6, (11, "x")))),
    ("++x", (4, (11, "x"))),
    ("a?b:c?d:e", (8, (11, "a"), (11, "b"), (8, (11, "c"), (11, "d"), (11, "e")))),
    ("o.m(1,x)[2].f", (14, (16, (15, (11, "o"), "m", [(10, "1"), (11, "x")]), [(10, "2")]), "f")),
    ("new SFVec3f(x,0)", (13, "SFVec3f", [(11, "x"), (10, "0")])),
    ("f()", (12, "f", [])),
    ("(a,b)", (0, [(11, "a"), (11, "b")])),
    ("a- +b", (36, (11, "a"), (11, "b"))),                       # a unary plus has no code
])
def test_expressions_split_as_gpac_does(expr, tree):
    assert _tree(expr) == tree


SCRIPTS = [
    "javascript:\nfunction f(a,b) {\n var x,y;\n x=a*b+0.25;\n return (x==2) ? true : false;\n\n}\n\n",
    ("javascript:\nfunction s(v) {\n switch (v){\n case 0:\n {\n  v=1;\n  break;\n }\n case 17:\n {\n"
     "  v=2;\n }\ndefault:\n{\n  v=3;\n }}\n}\n\n"),
    ("javascript:\nfunction h() {\n for (i=0;i<10;i++){\n  a[i]=i%2;\n }\n while (i>0)i--;\n"
     " x=Math.sin(t)&7|1^2<<1>>1>>>1;\n g=function (p){\n  return p;\n\n };\n}\n\n"),
]


@pytest.mark.parametrize("text", SCRIPTS)
def test_decoded_text_is_the_source(text):
    # texts in the layout GPAC's decoder writes come back as they are, and encode again to the same bits
    w = BitWriter()
    script_bits(w, text, ["v"])
    back = script_text(BitReader(w.getvalue()), ["v"])
    assert back == text
    assert _bits(back, ["v"]) == _bits(text, ["v"])


def test_free_layout_normalises_to_gpac_layout():
    text = "vrmlscript: /* c */ function f(x) { // note\n if (x) { y = 1e+3 } var z = 5, w; }"
    back = script_text(BitReader(_bytes(text)), [])
    assert back == "javascript:\nfunction f(x) {\n if (x) {\n  y=1E3;\n }\n var z,w,z=5;\n}\n\n"


def _bytes(text: str) -> bytes:
    w = BitWriter()
    script_bits(w, text, [])
    return w.getvalue()


def _scene_aus(data: bytes) -> list[bytes]:
    return [s.data for t in loads_movie(data).tracks if t.handler == "sdsm" for s in t.samples]


def test_script_corpus_file_is_mp4box_bits():
    # tests/data/bifs/script.mp4 is MP4Box's encoding of src/script.bt (every statement and
    # expression type): pyafx's scene access unit is the same, bit for bit
    scene = pyafx.load(TESTDATA / "bifs/src/script.bt")
    ours = _scene_aus(bifs_write.dumps(scene, use_names=False))
    assert ours == _scene_aus((TESTDATA / "bifs/script.mp4").read_bytes())


MP4BOX_SCRIPTS = [
    "function a(v) { x = -v * 2 + (v - 1) / 3 % 4; y = !x && v || ~x; z = x != y == (x <= y); }",
    "function b(v) { if (v >= 2) { v -= 1; v *= 2; v /= 3; v %= 4; } else v += 1; return; }",
    r"function c(v) { v <<= 1; v >>= 1; v >>>= 1; v &= 1; v |= 2; v ^= 3; s = 'a' + \"b\"; }",  # (BT's \")
    "function d(v) { var i; for (i = 0; i < v; ++i) { o.f = o.g(i, 2)[1]; --i; i++; } while (false) continue; }",
    ("function e(v) { switch (v) { case 1: v = 2; break; case 300: { v = 3; } default: v = 0; } "
     "n = new SFColor(1, 0.5, 0); f = 1e-3; h = 0x10; }"),
]


@pytest.mark.parametrize("code", MP4BOX_SCRIPTS)
def test_mp4box_encodes_the_same_bits(code, tmp_path, mp4box):  # noqa: F811
    src = tmp_path / "s.bt"
    src.write_text('Group { children [ Script { eventIn SFFloat go field SFInt32 k 3 '
                   f'url ["javascript: {code}"] }} ] }}\n')
    # (no initialised var: GPAC codes var i = 0 as the names i and 0, pyafx as var i,i=0)
    r = subprocess.run([mp4box, "-mp4", src.name], cwd=tmp_path, capture_output=True, text=True, timeout=120,
                       check=False)
    assert r.returncode == 0, r.stdout + r.stderr
    ours = _scene_aus(bifs_write.dumps(pyafx.load(src), use_names=False))
    assert ours == _scene_aus((tmp_path / "s.mp4").read_bytes())


@pytest.mark.parametrize("code, why", [
    ("function f() { do { x = 1; } while (x); }", "line 1 col 28 (at 'do'): do-while loops"),
    ("function f() { if (a === b) x = 1; }", "col 34 (at '===')"),
    ("var x; function f() {}", "col 13 (at 'var'): the SFScript coding holds function declarations only"),
    ("function f() { o = {a: 1}; }", "object literals"),
    ("function f() { function g() {} }", "a function declared inside a function"),
    ("function f() { x = (1; }", "unbalanced"),
    ("function f() { 1 = x; }", "left side of an assignment"),
    ("function f() { x = a b; }", "(at 'b'): an operator expected"),
])
def test_code_the_coding_cannot_express_is_refused(code, why):
    scene = pyafx.loads(f'Group {{ children [ DEF S Script {{ url ["javascript: {code}"] }} ] }}\n')
    with pytest.raises(EncodeError, match="Script 'S'") as e:
        bifs_write.dumps(scene)
    assert why in str(e.value) and "Group.children[0]/Script 'S'.url[0]: script line 1" in str(e.value)


def test_a_script_url_naming_no_file_is_refused(tmp_path):
    (tmp_path / "outside.js").write_text("function f() { }")
    inner = tmp_path / "scene"
    inner.mkdir()
    src = inner / "s.bt"
    src.write_text('Group { children [ DEF S Script { url ["move.js" "../outside.js"] } ] }\n')
    scene = pyafx.load(src)
    with pytest.raises(EncodeError, match="'move.js' is not inline script code .* names no readable script file"):
        bifs_write.dumps(scene)


def test_a_script_file_is_written_as_its_code(tmp_path):
    # SFScript carries code only: the file a Script names is read (inside the scene's
    # folder) and coded as its text; a Script with inline code drops its URL values
    (tmp_path / "m.js").write_text("function initialize() {\n  x = 1;\n}\n")
    src = tmp_path / "s.bt"
    src.write_text('Group { children [ DEF S Script { field SFInt32 x 0 url ["m.js"] }\n'
                   'DEF T Script { url ["other.js" "javascript:function f() { }"] } ] }\n')
    scene = pyafx.load(src)
    data = bifs_write.dumps(scene)
    assert scene.roots[0].children[0].url == ["m.js"]          # the caller's scene is untouched
    assert any("'m.js' written as its code" in w for w in scene.warnings)
    assert any("['other.js'] dropped" in w for w in scene.warnings)
    back = pyafx.loads(data, "mp4", filename=str(tmp_path / "back.mp4"))
    s, t = back.roots[0].children
    assert s.url[0].startswith("javascript:") and "x=1" in s.url[0].replace(" ", "")
    assert len(t.url) == 1 and "function f" in t.url[0]


def test_syntax_error_places_are_lines_and_columns_of_the_url_text():
    with pytest.raises(ScriptSyntaxError, match="script line 3 col 3 "):
        script_bits(BitWriter(), "javascript:\nfunction f() {\n x=;\n}", [])


def test_every_url_value_is_a_script_with_the_interface():
    # GPAC codes the field declarations in each SFScript value; the decoder takes the
    # repeated declarations of a later value as the same fields
    src = ('Group { children [ DEF T TimeSensor {} DEF S Script { eventIn SFFloat f field SFInt32 k 4 '
           'url ["javascript: function f(v) { k = v; }" "vrmlscript: function f(v) { k = 2 * v; }"] } ] }\n'
           'ROUTE T.fraction_changed TO S.f\n')
    scene = pyafx.loads(src)
    back = bifs.loads(bifs_write.dumps(scene))
    s = back.find("S")
    assert s.get("k") == 4 and len(back.routes) == 1
    assert s.get("url") == ["javascript:\nfunction f(v) {\n k=v;\n}\n\n",
                            "javascript:\nfunction f(v) {\n k=2*v;\n}\n\n"]


def test_a_script_with_fields_needs_a_url():
    scene = pyafx.loads("Group { children [ DEF S Script { field SFInt32 k 4 } ] }\n")
    with pytest.raises(EncodeError, match="Script 'S': a Script's interface is coded in its url"):
        bifs_write.dumps(scene)


@pytest.mark.parametrize("code, text", [
    ("function f() { ;; x = 4294967296 + 0x1E; ; }", " x=4294967296+30;\n"),   # stray ;, 33 bits, hex with E
    ("function f() { x = true - 1; }", " x=true-1;\n"),                          # binary after a boolean
    ("function f() { for (var i = 0, j; i < 2; i++) j = i; }", " for (var i,j,i=0;i<2;i++)j=i;\n"),
])
def test_where_gpac_breaks_pyafx_codes_the_meaning(code, text):
    back = script_text(BitReader(_bytes("javascript:" + code)), [])
    assert back == "javascript:\nfunction f() {\n" + text + "}\n\n"


def test_nesting_is_bounded_with_a_clear_error():
    # as deep as the decoder reads (400): Titania's mfactory.wrl has a 235-term string chain
    chain = "+".join(["1"] * 380)
    back = script_text(BitReader(_bytes(f"javascript: function f() {{ x = {chain}; }}")), [])
    assert f" x={chain};" in back
    with pytest.raises(ScriptSyntaxError, match="nested deeper than 400"):
        _bytes("javascript: function f() { x = " + "+".join(["1"] * 460) + "; }")
    with pytest.raises(ScriptSyntaxError, match="nested deeper than 400"):
        _bytes("javascript: function f() { x = " + "(" * 500 + "1" + ")" * 500 + "; }")
    with pytest.raises(ScriptSyntaxError, match="line 1 col 28: an unclosed comment"):
        _bytes("javascript: function f() { /* x = 1; }")


@pytest.mark.corpus
def _command_nodes(scene) -> list:
    """The scene's roots and every node a command carries (a REPLACE SCENE's too)."""
    from pyafx.scene.node import Node
    out = list(scene.roots)
    for b in scene.commands:
        for c in b.commands:
            out.extend(x for x in (c.value if isinstance(c.value, list) else [c.value]) if isinstance(x, Node))
    return out


def test_gpac_testsuite_scripts_decode_as_mp4box_encodes_them(tmp_path, mp4box):  # noqa: F811
    """Every GPAC testsuite scene with a Script that MP4Box and pyafx's BT reader take:
    pyafx encodes it, and its Scripts decode (by pyafx) to the texts of MP4Box's file."""
    import shutil

    from pyafx.formats.bifs import loads_mp4
    from pyafx.scene.node import walk
    from tests.conftest import require_corpus

    folder = require_corpus() / "bifs"
    (tmp_path / "auxiliary_files").symlink_to(folder.parent / "auxiliary_files")
    compared = 0
    for src in sorted(folder.glob("*.bt")):
        if "Script" not in src.read_text(errors="replace"):
            continue
        d = tmp_path / src.stem
        d.mkdir()
        shutil.copy(src, d / src.name)
        subprocess.run([mp4box, "-mp4", src.name], cwd=d, capture_output=True, timeout=120, check=False)
        if not (d / f"{src.stem}.mp4").exists():
            continue            # MP4Box does not encode it
        try:
            scene = pyafx.load(d / src.name)
        except pyafx.PyafxError:
            continue            # pyafx's BT reader refuses it (docs/bifs.md)
        data = bifs_write.dumps(scene, use_names=False, allow_outside=True)
        ours = loads_mp4(data)
        theirs = loads_mp4((d / f"{src.stem}.mp4").read_bytes())
        # (the graph and the nodes of commands: bifs-all builds its scene with REPLACE SCENE)
        texts = [[n.get("url") for n in walk(_command_nodes(s.scene)) if n.type_name == "Script"]
                 for s in (ours, theirs)]
        assert texts[0] == texts[1], src.name
        compared += 1
    assert compared >= 28


def test_a_script_field_may_hold_an_ancestor(tmp_path):
    # GPAC's counter-auto: 'field SFNode root USE ROOT' inside ROOT. A node is known from its
    # DEF on, in the encoder and the decoder (before, the encoder recursed without end)
    scene = pyafx.loads('DEF ROOT OrderedGroup { children [ DEF SC Script { field SFNode root USE ROOT '
                        'url ["javascript: function initialize() { root.children.length; }"] } ] }', "bt")
    back = pyafx.loads(bifs_write.dumps(scene), "mp4")
    root = back.roots[0]
    sc = root.children[0]
    assert sc.type_name == "Script" and sc.root is root and "root.children.length" in sc.url[0]
