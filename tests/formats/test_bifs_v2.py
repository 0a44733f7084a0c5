"""BIFS v2 and MP4 systems: PROTOs, Scripts, object descriptors resolved through the
track references, media inside the MP4.

Each ``NAME.mp4`` of tests/data/bifs was encoded by GPAC's MP4Box from ``src/NAME.bt``
and ``NAME.gpac.bt`` is MP4Box's own decode of it (tests/data/bifs/README.md): the
reference here is what GPAC reads in the file.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import pyafx
from pyafx.base.errors import FormatError
from pyafx.formats.bifs.bits import BitReader
from pyafx.formats.bifs.script import script_text
from pyafx.scene.node import nodes_equal, walk
from pyafx.scene.scene import commands_equal

DATA = Path(__file__).resolve().parents[1] / "data" / "bifs"


def _blocks_equal(a, b, skip=()):
    """Command blocks equal, ``skip`` kinds compared by kind only."""
    assert [(x.time_ms, len(x.commands)) for x in a.commands] == [(x.time_ms, len(x.commands)) for x in b.commands]
    for x, y in zip(a.commands, b.commands):
        for c, d in zip(x.commands, y.commands):
            assert c.kind == d.kind
            if c.kind not in skip:
                assert commands_equal(c, d), (c, d)


def test_proto_instances_decode_as_gpac_reads_them():
    """src/proto.bt: PROTOs with every interface kind, IS bindings (a nested instance's
    too), an EXTERNPROTO, a ROUTE from an instance's eventOut, commands on an instance
    field, INSERTPROTO/DELETEPROTO; equal to MP4Box's decode of the same file."""
    s = pyafx.load(DATA / "proto.mp4")
    gpac = pyafx.load(DATA / "proto.gpac.bt")
    assert len(s.roots) == 1 and nodes_equal(s.roots[0], gpac.roots[0])
    assert len(s.routes) == len(gpac.routes) == 1
    # INSERTPROTO: the BT reader keeps the declaration's text, the decoder its names.
    _blocks_equal(s, gpac, skip=("insert_proto",))
    assert s.commands[1].commands[0].value == ["Late"]
    # DELETEPROTO names the PROTO by its id, as MP4Box writes it.
    assert s.commands[2].commands[0].value == gpac.commands[2].commands[0].value == ["4"]


def test_proto_expansion_matches_the_text_reader():
    """The same scene read from its BT source: the expansion is the BT reader's (values
    bound by IS, defaults where the instance gives none, nested instances expanded)."""
    s = pyafx.load(DATA / "proto.mp4")
    src = pyafx.load(DATA / "src" / "proto.bt")
    assert nodes_equal(s.roots[0], src.roots[0])
    b1 = s.find("B1")
    assert b1.type_name == "Transform" and b1.proto.name == "Block"
    assert b1.translation.tolist() == [1, 2, 3]
    box = [n for n in walk([b1]) if n.type_name == "Box"][0]
    assert box.size.tolist() == [1, 2, 3]                   # the interface default
    mat = [n for n in walk([b1]) if n.type_name == "Material"][0]
    assert mat.diffuseColor.tolist() == [0, 0, 1]           # IS tint, the instance's value
    pair = s.find("P1")                                     # Pair { Block { pos IS at ... } ... }
    inner = pair.children[0]
    assert inner.type_name == "Transform" and inner.translation.tolist() == [-2, 0, 0]
    # The ROUTE from B1.touched goes to the TouchSensor whose touchTime IS touched.
    (r,) = s.routes
    assert r.from_node.type_name == "TouchSensor" and r.from_field == "touchTime"
    assert r.from_alias[1] == "touched" and r.to_field == "startTime"
    # REPLACE B1.pos BY 4 5 6 lands on the Transform's translation.
    rep = s.commands[0].commands[1]
    assert (rep.target is b1, rep.field, rep.value.tolist(), rep.target_alias[1]) == \
        (True, "translation", [4, 5, 6], "pos")


def test_script_interface_and_text_as_gpac_decodes_them():
    """src/script.bt: a Script's declared interface (each kind, defaults, a USE), its
    code (every statement and expression kind BIFS codes) and ROUTEs to its fields."""
    s = pyafx.load(DATA / "script.mp4")
    gpac = pyafx.load(DATA / "script.gpac.bt")
    assert s == gpac
    sc = s.find("N2") if "N2" in s.defs() else [n for n in s.nodes() if n.type_name == "Script"][0]
    declared = [(f.access, f.type.name, f.name) for f in sc.decl.declared_fields()]
    assert declared == [("eventIn", "SFFloat", "set_fraction"), ("eventIn", "SFTime", "set_time"),
                        ("eventOut", "SFVec3f", "position_changed"), ("eventOut", "SFBool", "done"),
                        ("field", "SFNode", "target"), ("field", "SFInt32", "count"),
                        ("field", "MFString", "names"), ("field", "SFFloat", "scale")]
    assert sc.count == 3 and sc.names == ["a", "b c"] and sc.target.type_name == "Transform"
    text = sc.url[0]
    assert text.startswith("javascript:\nfunction set_fraction(f,t) {\n var x,y;\n x=f*scale+0.25;")
    assert "position_changed=new SFVec3f(x,y,0) ;" in text and "switch (count){" in text
    assert [r.to_field for r in s.routes] == ["set_fraction", "set_time", "translation"]
    assert sum("does not run scripts" in w for w in s.warnings) == 1


def _bits(s: str) -> BitReader:
    s = s.replace(" ", "")
    s += "0" * (-len(s) % 8)
    return BitReader(int(s, 2).to_bytes(len(s) // 8, "big"), "test")


def test_script_code_from_hand_built_bits():
    """14496-11 §8.7.3 by hand: reserved bit, one function ``f(a)`` whose body is the
    compound statement ``{ return a+1.5; }`` (an identifier by index, a real number)."""
    name = lambda t: "".join(f"{ord(c):08b}" for c in t) + "00000000"
    bits = ("0"                      # reserved
            "1" + "0" + name("f") +  # has function; identifier coded: "f"
            "1" + "0" + name("a") + "0" +   # one argument "a", no more
            "1" "1" "011" "1"        # compound block, a statement: return, with a value
            "100011"                 # expression: + (type 35)
            "001011" "1" "1"         # identifier, received, index 1 ("a"; 2 identifiers so far: 1 bit)
            "001010" "0" "0001" "1010" "0101" "1111"   # number: real "1.5"
            "0"                      # no more expressions
            "0"                      # no more statements
            "0")                     # no more functions
    assert script_text(_bits(bits), []) == "javascript:\nfunction f(a) {\n return a+1.5;\n\n}\n\n"


def test_object_descriptors_resolve_through_the_track_references():
    """src/od_image.bt: two ODs whose ES_ID_Refs name a PNG and a JPEG track: the OD
    update is MP4Box's (ES_ID, decoder config, DSI, SL config, muxInfo naming the
    track), and ``info`` lists what each OD points at."""
    s = pyafx.load(DATA / "od_image.mp4")
    gpac = pyafx.load(DATA / "od_image.gpac.bt")
    od = [c for b in s.commands for c in b.commands if c.kind == "od_update"][0]
    ref = [c for b in gpac.commands for c in b.commands if c.kind == "od_update"][0]
    assert od.value == ref.value
    es = od.value[0].get("esDescr")[0]
    assert es.get("ES_ID") == "20" and es.get("muxInfo").get("fileName") == '"od_image.mp4#20"'
    assert es.get("decConfigDescr").get("objectTypeIndication") == "109"     # PNG
    assert s.container["od_targets"] == [
        {"od": 10, "es_id": 20, "track": 20, "kind": "visual: PNG image"},
        {"od": 11, "es_id": 21, "track": 21, "kind": "visual: JPEG image"}]
    # The textures keep od:N, as the file (and MP4Box) have them.
    assert [n.url for n in s.nodes() if n.type_name == "ImageTexture"] == [["od:10"], ["od:11"]]


def _psnr(a, b):
    """PSNR of two renders (float images in [0, 1])."""
    err = np.mean((np.asarray(a, np.float64) - np.asarray(b, np.float64)) ** 2)
    return float("inf") if err == 0 else 10 * np.log10(1.0 / err)


def test_embedded_images_render_as_their_bt_twin(tmp_path):
    """The MP4's PNG and JPEG tracks are drawn: the render equals that of the BT source
    with the two image files as URLs (PSNR ≥ 35 dB), and is not the untextured scene."""
    mp4 = pyafx.load(DATA / "od_image.mp4")
    twin = pyafx.load(DATA / "src" / "od_image.bt")
    for node, f in zip([n for n in twin.nodes() if n.type_name == "ImageTexture"],
                       ("od_image_tex.png", "od_image_tex.jpg")):
        node.url = [f]
    bare = pyafx.load(DATA / "src" / "od_image.bt")
    for n in bare.nodes():
        if n.type_name == "ImageTexture":
            n.url = []
    a = pyafx.render(mp4, size=(160, 80))[..., :3]
    b = pyafx.render(twin, size=(160, 80))[..., :3]
    c = pyafx.render(bare, size=(160, 80))[..., :3]
    assert _psnr(a, b) >= 35, _psnr(a, b)
    assert _psnr(a, c) < 25
    assert not any("od:10" in w for w in mp4.warnings)


def test_errors_name_file_track_au_and_bit(tmp_path):
    """A truncated scene access unit: the error names the file, the track, the AU and
    the bit offset."""
    data = bytearray((DATA / "proto.mp4").read_bytes())
    from pyafx.formats.mp4 import loads_movie
    movie = loads_movie(bytes(data), "proto.mp4")
    scene_track = [t for t in movie.tracks if t.handler == "sdsm"][0]
    s0 = scene_track.samples[0]
    data[s0.offset + len(s0.data) // 2: s0.offset + len(s0.data)] = bytes(len(s0.data) - len(s0.data) // 2)
    bad = tmp_path / "bad.mp4"
    bad.write_bytes(bytes(data))
    with pytest.raises(FormatError) as e:
        pyafx.load(bad)
    msg = str(e.value)
    assert str(bad) in msg and "track 1 AU 0" in msg and "bit " in msg, msg


def test_proto_body_is_quantised_where_it_is_declared():
    """src/proto_qp.bt: the PROTO is declared before a 3-bit scale / 4-bit position QP and
    instanced under it; MP4Box codes the body as where it is declared (unquantised), as its
    own decode shows. pyafx decoded the body under the instance's QP before (and failed)."""
    s = pyafx.load(DATA / "proto_qp.mp4")
    t = s.roots[0].children[1]
    assert t.proto is not None and t.translation.tolist() == [0.5, 0.5, 0.5]
    assert np.allclose(t.scale, [1.234567, 2.345678, 3.456789], rtol=0, atol=1e-6)
    assert nodes_equal(s.roots[0], pyafx.load(DATA / "proto_qp.gpac.bt").roots[0])
    assert nodes_equal(s.roots[0], pyafx.load(DATA / "src" / "proto_qp.bt").roots[0])
