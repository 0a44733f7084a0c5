"""The scene language as real files write it: GPAC's BT dialect, PROTO edge cases,
gzip and byte-order marks, VRML 1.0 refusal, and the validation rules render relies on.

Each construct has a minimal reproduction here; the real GPAC testsuite file that
uses it is checked too when the shared corpus is present (it may not be copied
into the repository), and skipped with a message when it is not.
"""

import codecs
import gzip

import numpy as np
import pytest

import pyafx
from pyafx.base.errors import ParseError
from pyafx.scene.node import nodes_equal

from ..conftest import CORPUS, TESTDATA

GPAC = CORPUS / "bifs"
H = "#VRML V2.0 utf8\n"


def _round_trips(scene, fmt=None):
    fmt = fmt or scene.format
    # (read back beside the source: its EXTERNPROTO libraries resolve the same way)
    again = pyafx.loads(pyafx.dumps(scene, fmt), fmt, filename=str(scene.path) if scene.path else None)
    assert again == scene
    return again


# ----------------------------------------------------------------- BT dialect
def test_od_urls_unquoted_and_bare_numbers():
    s = pyafx.loads("Shape { appearance Appearance { texture ImageTexture { url od:10 } } }\n"
                    'Inline { url [od:3 4 "x.wrl"] }', "bt")
    assert s.roots[0].appearance.texture.url == ["od:10"]
    assert s.roots[1].url == ["od:3", "od:4", "x.wrl"]
    _round_trips(s)
    with pytest.raises(ParseError, match="expected a string"):
        pyafx.loads("WorldInfo { title od:10 }", "bt")   # not a URL field


def test_named_routes_and_route_commands():
    s = pyafx.loads("DEF T TimeSensor {} DEF S ScalarInterpolator {}\n"
                    "DEF R1 ROUTE T.fraction_changed TO S.set_fraction\n"
                    "AT 10 { DELETE ROUTE R1 INSERT ROUTE DEF R2 T.fraction_changed TO S.set_fraction }", "bt")
    assert s.routes[0].name == "R1" and s.routes[0].to_field == "set_fraction"
    cmds = s.commands[0].commands
    assert (cmds[0].kind, cmds[0].route_name) == ("delete_route", "R1")
    assert (cmds[1].kind, cmds[1].value.name) == ("insert_route", "R2")
    text = pyafx.dumps(s)
    assert "DEF R1 ROUTE T.fraction_changed" in text and "INSERT ROUTE DEF R2" in text
    _round_trips(s)


def test_conditional_buffer_commands_and_forward_names():
    s = pyafx.loads("DEF C Conditional { buffer { REPLACE SW.whichChoice BY 0 APPEND TO SW.choice Shape {} } }\n"
                    "DEF SW Switch { whichChoice -1 }", "bt")   # names SW before its DEF
    buf = s.roots[0].buffer
    assert [c.kind for c in buf] == ["replace_field", "insert"]
    assert buf[0].target is s.roots[1] and buf[0].value == 0
    _round_trips(s)


def test_od_commands_rap_and_stream_ids():
    s = pyafx.loads("""RAP AT 0 IN 5 {
  UPDATE OD [ ObjectDescriptor { objectDescriptorID 10 esDescr [ ES_Descriptor { ES_ID 20 } ] } ]
}
AT 100 { REMOVE OD [10] REMOVE ESD FROM 10 [20] }""", "bt")
    b0, b1 = s.commands
    assert (b0.rap, b0.stream_id, b1.rap, b1.stream_id) == (True, 5, False, None)
    od = b0.commands[0].value[0]
    assert od.type_name == "ObjectDescriptor" and od.get("objectDescriptorID") == "10"
    assert [c.kind for c in b1.commands] == ["od_remove", "esd_remove"]
    assert b1.commands[1].route_name == "10" and b1.commands[1].value == ["20"]
    _round_trips(s)


def test_multiple_replace_commands_and_global_qp():
    s = pyafx.loads("""DEF M Material2D {} DEF C Coordinate2D { point [0 0 1 1 2 2] }
AT 0 { MULTIPLEREPLACE M { emissiveColor 0 1 0 transparency 0.5 }
       MULTIPLEINDREPLACE C.point [ 0 BY 5 5 2 BY 7 7 ]
       GLOBALQP QuantizationParameter { position2DQuant TRUE } }""", "bt")
    cmds = s.commands[0].commands
    assert [(c.kind, c.field, c.index) for c in cmds] == [
        ("replace_field", "emissiveColor", None), ("replace_field", "transparency", None),
        ("replace_indexed", "point", 0), ("replace_indexed", "point", 2), ("global_qp", None, None)]
    assert np.asarray(cmds[3].value).tolist() == [7, 7] and cmds[4].value.position2DQuant is True
    _round_trips(s)


def test_script_interface_fields_round_trip_in_every_dialect():
    src = ('DEF T Transform {} DEF SC Script { eventIn SFBool set_left field SFFloat wheel 0.5 '
           'field SFNode t USE T eventOut MFString out url ["javascript:"] }')
    s = pyafx.loads(src, "bt")
    sc = s.roots[1]
    assert sc.wheel == 0.5 and sc.t is s.roots[0]
    assert [f.name for f in sc.decl.declared_fields()] == ["set_left", "wheel", "t", "out"]
    for fmt in ("bt", "wrl", "x3dv"):
        again = pyafx.loads(pyafx.dumps(s, fmt), fmt)
        assert again.roots[1].wheel == 0.5 and again.roots[1].t is again.roots[0]
    assert "inputOnly SFBool set_left" in pyafx.dumps(s, "x3dv")


def test_interface_field_named_like_a_table_field_is_declared_when_written():
    # found by the round-trip property test: an interface field called 'field' (the name
    # x3d.py uses for a Script's <field> list) was written as a plain 'field [...]' row,
    # which every classic reader takes for a declaration keyword
    src = ('DEF S Script { field MFNode field [ Group {} ] field SFString metadata "m" '
           'url ["javascript:"] }')
    s = pyafx.loads(src, "bt")
    assert [f.name for f in s.roots[0].decl.declared_fields()] == ["field", "metadata"]
    for fmt in ("bt", "wrl", "x3dv", "x3d", "xmt"):
        again = pyafx.loads(pyafx.dumps(s, fmt), fmt)
        sc = again.roots[0]
        assert [f.name for f in sc.decl.declared_fields()] == ["field", "metadata"], fmt
        assert [c.type_name for c in sc.field] == ["Group"] and sc.metadata == "m", fmt


def test_x3d_shader_nodes_declare_fields_like_script():
    xml = ('<X3D version="3.3"><Scene><Shape><Appearance><ComposedShader DEF="CS" language="GLSL">'
           '<field name="scale" type="SFFloat" accessType="inputOutput" value="0.5"/>'
           '<field name="tex" type="SFNode" accessType="initializeOnly"><ImageTexture/></field>'
           '</ComposedShader></Appearance><Box/></Shape></Scene></X3D>')
    s = pyafx.loads(xml, "x3d")
    assert not s.warnings
    cs = s.roots[0].appearance.shaders[0]
    assert cs.scale == 0.5 and cs.tex.type_name == "ImageTexture"
    classic = pyafx.dumps(s, "x3dv")
    assert "inputOutput SFFloat scale 0.5" in classic and "initializeOnly SFNode tex" in classic
    for fmt, text in (("x3dv", classic), ("x3d", pyafx.dumps(s, "x3d"))):
        again = pyafx.loads(text, fmt).roots[0].appearance.shaders[0]
        assert again.scale == 0.5 and again.tex.type_name == "ImageTexture", fmt


def test_externproto_defaults_and_unresolvable_od_url():
    s = pyafx.loads('EXTERNPROTO LOGO [ exposedField SFVec2f translation 0 0 exposedField SFFloat r 3 ] '
                    '""od:20""\nLOGO { translation 1 2 }', "bt")
    n = s.roots[0]
    assert n.type_name == "LOGO" and n.translation.tolist() == [1, 2] and n.r == 3
    assert any("EXTERNPROTO LOGO" in w for w in s.warnings)
    _round_trips(s)


def test_gpac_colour_and_boolean_notation():
    s = pyafx.loads("Background2D { backColor $FF8000 }\nDEF B Background {}\n"
                    "AT 0 { REPLACE B.set_bind BY 1 }", "bt")
    assert np.allclose(s.roots[0].backColor, [1, 128 / 255, 0])
    assert s.commands[0].commands[0].value is True


def test_utf16_with_bom_and_gzip(tmp_path):
    text = 'Group { children [ WorldInfo { title "héllo" } ] }'
    p16 = tmp_path / "a.bt"
    p16.write_bytes(codecs.BOM_UTF16_LE + text.encode("utf-16-le"))
    assert pyafx.load(p16).roots[0].children[0].title == "héllo"
    wrl = H + "Shape { geometry Box { size 1 2 3 } }"
    for name in ("b.wrl.gz", "c.wrz", "d.wrl"):       # d.wrl: gzip under the plain extension
        (tmp_path / name).write_bytes(gzip.compress(wrl.encode()))
        assert pyafx.load(tmp_path / name).roots[0].geometry.size.tolist() == [1, 2, 3]
    (tmp_path / "e.wrl.gz").write_bytes(gzip.compress(wrl.encode())[:-9])
    with pytest.raises(pyafx.PyafxError, match="e.wrl.gz: gzip data ends early"):
        pyafx.load(tmp_path / "e.wrl.gz")


def test_vrml1_read_from_its_header_whatever_the_extension(tmp_path):
    p = tmp_path / "old.x3dv"
    p.write_text("#VRML V1.0 ascii\nSeparator { Sphere { } }\n")
    s = pyafx.load(p)
    assert s.format == "wrl" and s.roots[0].children[0].geometry.type_name == "Sphere"
    with pytest.raises(ParseError, match="old.wrl:2:1: Separator is not closed"):
        (tmp_path / "old.wrl").write_text("#VRML V1.0 ascii\nSeparator {\n")
        pyafx.load(tmp_path / "old.wrl")


# ------------------------------------------------------------------- PROTOs
def test_sfnode_is_in_a_proto_body_does_not_crash():
    s = pyafx.loads(H + "PROTO P [field SFNode g NULL] { Shape { geometry IS g } } P { g Box {} } P {}")
    assert s.roots[0].geometry.type_name == "Box" and s.roots[1].geometry is None


def test_def_inside_a_proto_body_does_not_capture_an_outer_use():
    s = pyafx.loads(H + """PROTO P [] { DEF A Transform { children Shape { geometry Box {} } } }
DEF A Transform { children Shape { geometry Sphere {} } }
P {}
Transform { children USE A }""")
    again = _round_trips(s)
    assert again.roots[2].children[0] is again.roots[0]
    assert again.roots[2].children[0].children[0].geometry.type_name == "Sphere"


def test_routes_to_a_proto_instances_own_fields():
    s = pyafx.loads(H + """PROTO M [eventIn SFVec3f pos exposedField SFColor c 1 0 0] {
  Transform { set_translation IS pos
              children Shape { appearance Appearance { material Material { diffuseColor IS c } } } } }
DEF I PositionInterpolator { key [0 1] keyValue [0 0 0 1 1 1] }
DEF X M {}
ROUTE I.value_changed TO X.pos
ROUTE I.value_changed TO X.set_pos""")
    assert [(r.to_node.type_name, r.to_field) for r in s.routes] == [("Transform", "translation")] * 2
    assert s.routes[0].to_node is s.roots[1]
    _round_trips(s)


def test_legal_is_mappings():
    s = pyafx.loads(H + """PROTO Inner [eventOut SFTime t] { TimeSensor { cycleTime IS t } }
PROTO Outer [eventOut SFTime t eventIn SFVec3f p] {
  Group { children [ Inner { t IS t } Transform { translation IS p } ] } }
DEF O Outer {}
DEF S Script { eventIn SFTime x }
ROUTE O.t TO S.x""")
    r = s.routes[0]
    assert (r.from_node.type_name, r.from_field) == ("TimeSensor", "cycleTime")
    # translation IS an eventIn: the field keeps its default
    assert s.roots[0].children[1].translation.tolist() == [0, 0, 0]


def test_externproto_urn_aliases_the_built_in_node():
    s = pyafx.loads(H + 'EXTERNPROTO T [exposedField SFVec3f translation] "urn:web3d:vrml97:node:Transform"\n'
                        'T { translation 1 2 3 }')
    assert s.roots[0].type_name == "Transform" and s.roots[0].translation.tolist() == [1, 2, 3]


# --------------------------------------------------------------- validation
_IFS = "coord Coordinate { point [0 0 0 1 0 0 0 1 0 1 1 0] } coordIndex [0 1 2 -1 1 3 2 -1]"


@pytest.mark.parametrize("geometry, message", [
    (f"IndexedFaceSet {{ {_IFS} normal Normal {{ vector [0 0 1] }} normalIndex [0 0 0] }}",
     "normalIndex: has 3 entries but coordIndex has 7"),
    ("PointSet { coord Coordinate { point [0 0 0 1 0 0 0 1 0] } color Color { color [1 0 0] } }",
     "PointSet.color: has 1 colours for 3 points"),
    (f"IndexedFaceSet {{ {_IFS} color Color {{ color [1 0 0] }} colorPerVertex FALSE }}",
     "color: has 1 values for 2 faces"),
    (f"IndexedFaceSet {{ {_IFS} color Color {{ color [1 0 0 0 1 0] }} }}",
     "color has 2 values but coordIndex uses index 3"),
])
def test_check_finds_what_render_refuses(geometry, message):
    s = pyafx.loads(H + f"Shape {{ geometry {geometry} }}")
    errors = [str(e) for e in pyafx.check(s).errors]
    assert len(errors) == 1 and message in errors[0] and "<string>:2:" in errors[0]
    with pytest.raises(pyafx.ValidationError):
        pyafx.render(s, size=(8, 8))


def test_complete_attributes_pass_check_and_render():
    s = pyafx.loads(H + f"Shape {{ geometry IndexedFaceSet {{ {_IFS} color Color {{ color [1 0 0 0 1 0] }} "
                        "colorPerVertex FALSE } }")
    assert not pyafx.check(s).errors
    from pyafx.draw.camera import Camera

    cam = Camera(position=(0.5, 0.5, 3), fov_rad=0.4, width_px=32, height_px=32)
    img = pyafx.render(s, camera=cam, background=(0, 0, 1, 1))
    assert img.shape == (32, 32, 4)
    # colorPerVertex FALSE: one colour per face, unlit (no Material): the lower-left
    # triangle (0 1 2) red, the upper-right one (1 3 2) green, blue background around
    np.testing.assert_allclose(img[24, 8, :3], (1, 0, 0), atol=1e-6)
    np.testing.assert_allclose(img[8, 24, :3], (0, 1, 0), atol=1e-6)
    np.testing.assert_allclose(img[0, 0, :3], (0, 0, 1), atol=1e-6)
    lower_left = np.add.outer(np.arange(32)[::-1], np.arange(32)) < 28          # x + y well below the diagonal
    inside = (img[..., 2] < 0.5)
    assert np.all(img[lower_left & inside, 1] < 1e-6)                           # no green below the diagonal


# -------------------------------------------------- the real files, when present
@pytest.mark.parametrize("name", [
    "bifs-2D-background-background2D-image.bt",        # UPDATE OD, od:10
    "bifs-command-delete-route.bt",                     # DEF R1 ROUTE
    "bifs-2D-interactivity-keysensor.bt",               # Conditional buffer
    "bifs-2D-interactivity-mousesensor.bt",             # Script interface
    "bifs-externproto-forestgump.bt",                   # EXTERNPROTO defaults, od URL
    "bifs-animationstream.bt",                          # RAP AT 0 IN 5
    "bifs-2D-background-background2D-bind.bt",          # $FFFFFF
    "bifs-misc-non-linear-parsing-conditional.bt",      # buffer names a later DEF
    "bifs-all-utf16.bt",                                # UTF-16 with a BOM, XREPLACE, #if
    "bifs-all.bt",                                      # the same in UTF-8
])
def test_gpac_testsuite_file_loads_and_round_trips(name):
    path = GPAC / name
    if not path.is_file():
        pytest.skip(f"GPAC testsuite not found at {GPAC} (an optional corpus)")
    _round_trips(pyafx.load(path))     # (bifs-all-utf16: #define / #if, XREPLACE, PROTOs in REPLACE SCENE)


def test_protos_are_written_as_protos_with_their_instances():
    src = H + """PROTO M [eventIn SFFloat f exposedField SFColor c 1 0 0 eventOut SFFloat out] {
  Transform { children Shape { appearance Appearance { material DEF MAT Material { diffuseColor IS c } } } }
  DEF PASS ScalarInterpolator { key [0 1] keyValue [0 1] set_fraction IS f value_changed IS out }
}
DEF T TimeSensor {}
DEF X M { c 0 1 0 }
DEF Y M {}
ROUTE T.fraction_changed TO X.f
ROUTE X.out TO Y.f"""
    s = pyafx.loads(src)
    # the second body node (PASS) is reached through the interface, as the file meant
    assert (s.routes[0].to_node.type_name, s.routes[0].to_field) == ("ScalarInterpolator", "set_fraction")
    for fmt in ("wrl", "x3dv", "bt"):
        text = pyafx.dumps(s, fmt)
        flat = " ".join(text.split())   # (BT nests the roots in one Group: deeper indentation)
        assert "PROTO M [" in text and "DEF X M { c 0 1 0 }" in flat and "DEF Y M {}" in text
        assert "ROUTE X.out TO Y.f" in text and "DEF MAT" not in text.split("DEF T ")[1]
        again = pyafx.loads(text, fmt)
        assert all(nodes_equal(a, b) for a, b in zip(again.roots, s.roots))
        assert [(r.from_field, r.to_field) for r in again.routes] == [
            ("fraction_changed", "set_fraction"), ("value_changed", "set_fraction")]


def test_bt_strings_follow_gpacs_rule():
    # GPAC: a string ends at a quote not preceded by a backslash; only \" is an escape,
    # so a script's "\n" stays two characters (VRML97 would read it as "n").
    s = pyafx.loads(r'WorldInfo { info ["a\"b" "x\ny" "& \\" > <"] }', "bt")
    assert s.roots[0].info == ['a"b', "x\\ny", '& \\" > <']
    _round_trips(s)
    v = pyafx.loads(r'#VRML V2.0 utf8' + "\n" + r'WorldInfo { info ["x\ny" "a\\b"] }')
    assert v.roots[0].info == ["xny", "a\\b"]
    v.roots[0].info = ["ends with \\"]
    with pytest.raises(pyafx.PyafxError, match="ends with a backslash, which BT cannot hold"):
        pyafx.dumps(v, "bt")
    assert pyafx.loads(pyafx.dumps(v, "wrl")).roots[0].info == ["ends with \\"]


def test_bt_slash_comments():
    s = pyafx.loads("// a GPAC comment\nGroup { // another\n children [ Shape { } ] }\n"
                    'WorldInfo { info ["http://x//y"] }', "bt")
    assert s.roots[0].children[0].type_name == "Shape" and s.roots[1].info == ["http://x//y"]
    with pytest.raises(ParseError):
        pyafx.loads("#VRML V2.0 utf8\n// not a comment in VRML97\nGroup { }")


def test_a_script_may_hold_its_ancestor():
    # GPAC's counter-auto.bt: field SFNode root USE ROOT inside ROOT (a Script is not a child
    # of what its fields hold); any other node containing itself is still refused.
    src = "DEF R Group { children [ DEF S Script { field SFNode r USE R url [\"javascript:\"] } ] }"
    for fmt in ("bt", "wrl", "x3dv"):
        s = pyafx.loads(src if fmt == "bt" else pyafx.dumps(pyafx.loads(src, "bt"), fmt), fmt)
        assert s.roots[0].children[0].r is s.roots[0]
        assert not pyafx.check(s).errors
    with pytest.raises(ParseError, match="USE R inside the definition of R"):
        pyafx.loads("DEF R Group { children [ Transform { children USE R } ] }", "bt")


def test_bt_use_before_def():
    # GPAC's bifs-misc-non-linear-parsing-use.bt: a USE may come before its DEF in BT
    s = pyafx.loads("Group { children [ USE S ] }\nDEF S Shape { geometry Box { } }", "bt")
    assert s.roots[0].children[0] is s.roots[1] and s.roots[1].geometry.type_name == "Box"
    _round_trips(s)
    with pytest.raises(ParseError, match=r"<string>:1:24: USE of 'S', which no DEF defines"):
        pyafx.loads('Group { children [ USE S ] } WorldInfo { info ["DEF S Shape"] }', "bt")
    with pytest.raises(ParseError, match="earlier USE S took it for a Shape"):
        pyafx.loads("Group { children [ USE S ] } # DEF S Shape\nDEF S Transform { }", "bt")
    with pytest.raises(ParseError, match="which no DEF before it defines"):
        pyafx.loads("#VRML V2.0 utf8\nGroup { children [ USE S ] }\nDEF S Shape { }")
    with pytest.raises(ParseError, match="1:46: DEF B: with the USE B before it, this node would contain itself"):
        pyafx.loads("DEF A Transform { children [ USE B ] } DEF B Transform { children [ USE A ] }", "bt")


def test_commands_on_a_proto_instances_own_fields():
    from pyafx.scene.timeline import scene_at

    s = pyafx.loads("""PROTO M [exposedField SFColor c 1 0 0 exposedField SFVec3f pos 0 0 0] {
  Transform { translation IS pos
              children Shape { appearance Appearance { material Material { diffuseColor IS c } } } } }
DEF X M {}
AT 100 { REPLACE X.c BY 0 0 1 REPLACE X.pos BY 1 2 3 }""", "bt")
    assert [(c.target.type_name, c.field) for c in s.commands[0].commands] == [
        ("Material", "diffuseColor"), ("Transform", "translation")]
    later = scene_at(s, 0.2)     # the commands act on the body fields IS'd to the instance's
    assert list(later.roots[0].children[0].appearance.material.diffuseColor) == [0, 0, 1]
    assert list(later.roots[0].translation) == [1, 2, 3]
    text = pyafx.dumps(s)
    assert "REPLACE X.c BY 0 0 1" in text and "REPLACE X.pos BY 1 2 3" in text
    _round_trips(s)


def test_an_mpeg4_2d_material_renders_as_its_unlit_colour():
    # 16 GPAC testsuite scenes put Material2D on 3D shapes; render read it as a Material
    s = pyafx.loads("Shape { appearance Appearance { material Material2D { emissiveColor 0 1 0 filled TRUE } }"
                    " geometry Box { } }", "bt")
    assert pyafx.render(s, size=(16, 16)).shape == (16, 16, 4)   # no crash
    from pyafx.shapes.appearance import material_from_node

    m = material_from_node(s.roots[0].appearance.material)
    assert m.emissive == (0.0, 1.0, 0.0) and m.diffuse == (0.0, 0.0, 0.0)


def test_gpac_preprocessor_keeps_line_numbers_and_leaves_vrml_alone():
    # GPAC's line-based #define / #if (pyafx/formats/bt_preprocess.py): left-out lines stay
    # as empty lines, so an error after a skipped block names the file's own line
    src = ('#define SENSOR TouchSensor\n'
           'Group { children [\n'
           '#if 0\n  Box {}\n#else\n  SENSOR {}\n#endif\n'
           '] }\n')
    s = pyafx.loads(src, "bt")
    assert [k.type_name for k in s.roots[0].children] == ["TouchSensor"]
    with pytest.raises(pyafx.PyafxError, match=r":9:\d+:"):
        pyafx.loads(src + "Box { size x }\n", "bt")
    # to VRML97 a '#if' line is a comment
    wrl = pyafx.loads("#VRML V2.0 utf8\n#if 0\nBox {}\n#endif\n", "wrl")
    assert [r.type_name for r in wrl.roots] == ["Box"]


def test_gpac_bt_liberties_mp4box_reads():
    # bifs-3D-positioning-gravity: 'USE B Shape ]' is USE B and an empty Shape to MP4Box
    s = pyafx.loads("Group { children [ DEF B Shape { geometry Box {} } ] }\n"
                    "Transform { children [ USE B Shape ] }", "bt")
    kids = s.roots[1].children
    assert kids[0] is s.roots[0].children[0] and kids[1].type_name == "Shape" and not kids[1].values
    assert any("Shape has no '{ }'" in w for w in s.warnings)
    with pytest.raises(pyafx.PyafxError, match="expected '{' after Shape"):
        pyafx.loads("Transform { children [ Shape ] }", "bt", strict=True)
    with pytest.raises(pyafx.PyafxError, match="expected '{' after Shape"):
        pyafx.loads("#VRML V2.0 utf8\nTransform { children [ Shape ] }", "wrl")
    # bifs-timeline-mediacontrol-http: a URL between doubled quotes, closed by one or two
    for text in ('""http://a.b/c.mp4""', '""http://a.b/c.mp4"', '""od:20""'):
        s = pyafx.loads(f"Inline {{ url {text}\n}}", "bt")
        assert s.roots[0].url == [text.strip('"')]
    assert pyafx.loads('WorldInfo { info ["" "a"] title "" }', "bt").roots[0].info == ["", "a"]
    # bifs-all: DELETE of an SFNode field is MP4Box's replacement by NULL
    s = pyafx.loads("DEF M Material2D { lineProps LineProperties {} }\nAT 10 { DELETE M.lineProps }", "bt")
    c = s.commands[0].commands[0]
    assert (c.kind, c.field, c.value) == ("replace_field", "lineProps", None)


def test_bt_declarations_written_to_vrml_use_vrml_spellings():
    # bifs-all: a BT EXTERNPROTO kept as written (true, ""url"") is rewritten for .wrl/.x3dv
    s = pyafx.loads('EXTERNPROTO P [ exposedField SFBool on true ] ""lib.bt#P""\nP { on false }', "bt")
    for fmt in ("wrl", "x3dv"):
        text = pyafx.dumps(s, fmt)
        assert "SFBool on TRUE" in text and '"lib.bt#P"' in text
        again = pyafx.loads(text, fmt)
        assert again.roots[0].type_name == "P" and again.roots[0].on is False


def test_route_to_a_proto_field_its_body_binds_to_nothing_is_valid():
    # Titania's Delay.wrl: a nested instance's interface field with no IS in its body
    src = H + """PROTO Data [ exposedField SFTime startTime 0 ] { Group {} }
PROTO Delay [ exposedField SFTime startTime 0 ] {
  DEF S Script { eventIn SFTime set_startTime field SFNode data DEF D Data { startTime IS startTime } url "javascript:" }
  ROUTE D.startTime_changed TO S.set_startTime
}
DEF T TouchSensor {}
DEF X Delay {}
ROUTE T.touchTime TO X.set_startTime"""
    s = pyafx.loads(src)
    report = pyafx.check(s)
    assert not report.errors and any("bound to nothing" in w for w in report.warnings)
    assert len(s.kept_routes) == 1 and s.kept_routes[0].inert
    again = pyafx.loads(pyafx.dumps(s, "wrl"))
    assert len(again.kept_routes) == 1 and "ROUTE T.touchTime TO X.set_startTime" in pyafx.dumps(s, "wrl")
