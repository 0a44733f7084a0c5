"""X3D XML and XMT-A: real files read equal to their classic twins; round trips; errors."""

from pathlib import Path

import numpy as np
import pytest

import pyafx
from pyafx.base.errors import ParseError
from pyafx.formats import x3d_xml, xmt
from tests.conftest import TESTDATA

CASTLE = sorted((TESTDATA / "x3d-multitexture").glob("*.x3d"))
GPAC_XMT = sorted((TESTDATA / "gpac-bt").glob("*.gpac-written.xmt"))


@pytest.mark.parametrize("path", CASTLE, ids=lambda p: p.name)
def test_castle_x3d_reads_equal_to_its_x3dv_twin(path: Path):
    xml_scene = pyafx.load(path)
    classic = pyafx.load(path.with_suffix(".x3dv"))
    assert xml_scene == classic and xml_scene.format == "x3d"
    assert x3d_xml.loads(x3d_xml.dumps(xml_scene)) == xml_scene


def test_castle_set_is_complete():
    assert len(CASTLE) == 13


@pytest.mark.parametrize("path", GPAC_XMT, ids=lambda p: p.name)
def test_gpac_written_xmt_reads_equal_to_its_bt_twin(path: Path):
    a = pyafx.load(path)
    b = pyafx.load(path.with_suffix(".bt"))
    assert a == b and len(a.commands) == len(b.commands)
    assert xmt.loads(xmt.dumps(a)) == a


def test_gpac_xmt_times_are_seconds_and_iod_maps_to_bt_form():
    s = pyafx.load(TESTDATA / "gpac-bt" / "morph_anim.gpac-written.xmt")
    assert [b.time_ms for b in s.commands] == [1000.0, 2000.0, 3000.0]
    assert s.iod.get("objectDescriptorID") == "1"
    es = s.iod.get("esdescr")[0]
    assert es.get("es_id") == "1"
    cfg = es.get("decConfigDescr").get("decSpecificInfo")
    assert (cfg.type_name, cfg.get("pixelWidth"), cfg.get("isCommandStream")) == ("BIFSConfig", "400", "true")


BT_COMMANDS = """Group { children [ DEF G Group { children [ DEF B Shape { } ] }
  DEF M MorphShape { weights [0] targetShapes [ Shape {} ] } DEF T TimeSensor {}
  DEF C CoordinateInterpolator { key [0 1] keyValue [0 0 0, 1 1 1] } ] }
ROUTE T.fraction_changed TO C.set_fraction
AT 500 { REPLACE M.weights BY [1] REPLACE B.geometry BY Box { size 1 2 3 } }
AT 600.5 { INSERT AT G.children[0] Shape { geometry Box {} } APPEND TO G.children DEF D Shape {} }
AT 700 { DELETE B  DELETE G.children[0]  REPLACE M.weights[0] BY 0.5  REPLACE D BY Shape {}
  INSERT ROUTE T.fraction_changed TO C.set_fraction  DELETE G.children[END] }
"""


def test_xmt_expresses_every_bt_command():
    bt = pyafx.loads(BT_COMMANDS, "bt")
    text = pyafx.dumps(bt, "xmt")
    assert '<par begin="0.6005">' in text and 'position="BEGIN"' in text and 'position="END"' in text
    again = pyafx.loads(text, "xmt")
    assert again == bt
    assert [c.kind for b in again.commands for c in b.commands] == [c.kind for b in bt.commands for c in b.commands]


def test_x3d_proto_and_container_field():
    text = """<X3D version="3.2" profile="Interchange"><Scene>
  <ProtoDeclare name="Sized"><ProtoInterface>
    <field accessType="initializeOnly" type="SFVec3f" name="s" value="1 1 1"/></ProtoInterface>
   <ProtoBody><Shape><Box><IS><connect nodeField="size" protoField="s"/></IS></Box></Shape></ProtoBody>
  </ProtoDeclare>
  <ProtoInstance name="Sized" DEF="P"><fieldValue name="s" value="2 3 4"/></ProtoInstance>
  <Shape><Appearance><MultiTexture mode='"MODULATE" "ADD"'>
     <ImageTexture url='"a.png" "b.png"'/><PixelTexture image="1 1 3 0xFF0000"/></MultiTexture></Appearance>
  </Shape>
  <DepthImageV2><SimpleTextureV2 containerField="diTexture">
     <ImageTexture containerField="depth" url='"d.png"'/></SimpleTextureV2></DepthImageV2>
</Scene></X3D>"""
    s = x3d_xml.loads(text)
    assert s.find("P").geometry.size.tolist() == [2, 3, 4]
    mt = s.roots[1].appearance.texture
    assert mt.mode.tolist() == [0, 4] and mt.texture[0].url == ["a.png", "b.png"]
    assert mt.texture[1].image[0, 0].tolist() == [255, 0, 0]
    assert s.roots[2].diTexture.depth.url == ["d.png"] and s.roots[2].diTexture.texture is None
    out = x3d_xml.dumps(s)
    assert 'containerField="depth"' in out and 'mode="&quot;MODULATE&quot; &quot;ADD&quot;"' in out
    assert x3d_xml.loads(out) == s


@pytest.mark.parametrize("text, where, words", [
    ('<X3D><Scene>\n  <Shape><Bogus/></Shape></Scene></X3D>', (2, 10), "unknown node type <Bogus>"),
    ('<X3D><Scene>\n<Box size="1 2"/></Scene></X3D>', (2, 1), "Box.size: SFVec3f needs 3 numbers"),
    ('<X3D><Scene>\n<Shape USE="nope"/></Scene></X3D>', (2, 1), "USE of 'nope'"),
    ('<X3D><Scene>\n<ROUTE fromNode="a" fromField="b" toNode="c" toField="d"/></Scene></X3D>', (2, 1),
     "ROUTE names 'a'"),
])
def test_x3d_errors_name_file_line_col(text, where, words):
    with pytest.raises(ParseError) as e:
        x3d_xml.loads(text, filename="s.x3d")
    assert (e.value.location.line, e.value.location.col) == where and words in str(e.value)


def test_xmt_refuses_changing_a_field_by_command():
    text = ('<XMT-A><Body><Replace><Scene><Group><children><Shape DEF="S"/></children></Group>'
            '</Scene></Replace>\n<par begin="1"><Replace atNode="G" atField="x" value="1"/></par></Body></XMT-A>')
    with pytest.raises(ParseError, match=r"s\.xmt:2:\d+: command names 'G'"):
        xmt.loads(text, filename="s.xmt")


def test_xml_formats_load_validate_convert_and_render(tmp_path):
    src = TESTDATA / "x3d-multitexture" / "primitives.x3d"
    s = pyafx.load(src)
    assert pyafx.check(s).ok
    img = pyafx.render(s, size=(32, 24))
    assert img.shape == (24, 32, 4) and np.ptp(img[..., :3]) > 0.1


def test_characters_xml_cannot_hold_are_refused_naming_the_field(tmp_path):
    from pyafx.base.errors import FormatError
    from pyafx.scene.node import Node
    from pyafx.scene.scene import Scene

    s = Scene(roots=[Node("WorldInfo", def_name="W", title="a\ufffeb")], format="x3d")
    for fmt in ("x3d-xml", "xmt"):
        with pytest.raises(FormatError, match=r"WorldInfo 'W'.title: character U\+FFFE cannot be written in XML"):
            pyafx.dumps(s, fmt)
    with pytest.raises(FormatError):
        pyafx.dump(s, tmp_path / "w.x3d")
    assert not (tmp_path / "w.x3d").exists()
    s.roots[0].title = 'x\ny\t"q" <&>'
    assert x3d_xml.loads(x3d_xml.dumps(s)) == s
