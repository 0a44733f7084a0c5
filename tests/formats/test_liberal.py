"""Liberal reading: unknown node types, fields and ROUTE events are kept, written back
and reported; ``strict=True`` refuses them as before."""

from __future__ import annotations

import numpy as np
import pytest

import pyafx
from pyafx.base.errors import ParseError
from pyafx.scene.fields import RawValue

VRML = "#VRML V2.0 utf8\n"


def _load(text, fmt="wrl", **kw):
    return pyafx.loads(text, fmt, filename=f"t.{ {'wrl': 'wrl', 'x3dv': 'x3dv', 'bt': 'bt'}.get(fmt, fmt) }",
                       **kw)


# ------------------------------------------------------------------ skipping values
@pytest.mark.parametrize("value, kind, expect", [
    ("1 2 3", "raw", "1 2 3"),
    ("-1.5e3 .5 +2", "raw", "-1.5e3 .5 +2"),
    ("TRUE FALSE TRUE", "raw", "TRUE FALSE TRUE"),
    ('"a } [ b"', "raw", '"a } [ b"'),
    ('[ "x" "y]" ]', "raw", '[ "x" "y]" ]'),
    ("[1 2, 3 4 [5]]", "raw", "[1 2, 3 4 [5]]"),
    ("[]", "raw", "[]"),
    ("NULL", "sfnode", None),
    ("Box { size 1 2 3 }", "sfnode", "Box"),
    ("DEF Q Sphere { }", "sfnode", "Sphere"),
    ("USE M", "sfnode", "Material"),
    ("[ USE M Box { } ]", "mfnode", ["Material", "Box"]),
])
def test_unknown_field_values_are_skipped_by_their_shape(value, kind, expect):
    # the known field after the unknown one must still be read: the skip ended exactly there
    s = _load(VRML + f"DEF M Material {{}}\nShape {{ wobble {value} geometry Cone {{ height 7 }} }}")
    shape = s.roots[1]
    v = shape.get("wobble")
    if kind == "raw":
        assert v == RawValue(expect)
    elif kind == "sfnode":
        assert (v.type_name if v is not None else None) == expect
    else:
        assert [n.type_name for n in v] == expect
    assert shape.geometry.type_name == "Cone" and shape.geometry.height == 7
    if "USE M" in value:
        assert (v if kind == "sfnode" else v[0]) is s.roots[0]   # USE shares the node


def test_def_inside_an_unknown_field_can_be_used_later():
    s = _load(VRML + "Shape { wobble Foo { inner DEF B Box { size 2 2 2 } } }\nShape { geometry USE B }")
    assert s.roots[1].geometry is s.roots[0].get("wobble").get("inner")


def test_unknown_things_inside_nested_proto_bodies():
    text = VRML + """
PROTO Outer [ exposedField SFFloat r 1  exposedField SFNode kid NULL ] {
  PROTO Inner [ exposedField SFFloat q 2 ] {
    Transform { wobble IS q  children [ Gizmo { spin [1 2 3]  part Box { } } ] }
  }
  Group { children [ Inner { q IS r }  Foo { val IS kid  n 3 } ] }
}
Outer { r 5 kid Sphere { } }
Outer { }
"""
    s = _load(text)
    g = s.roots[0]
    inner, foo = g.children
    assert inner.get("wobble") == 5.0                        # IS took the interface field's value and type
    gizmo = inner.children[0]
    assert gizmo.type_name == "Gizmo" and gizmo.get("spin") == RawValue("[1 2 3]")
    assert gizmo.get("part").type_name == "Box"
    assert foo.type_name == "Foo" and foo.get("val").type_name == "Sphere" and foo.get("n") == RawValue("3")
    assert s.roots[1].children[0].get("wobble") == 1.0       # the default
    assert s.roots[1].children[1].get("val") is None


def test_a_word_that_is_no_value_is_a_located_error():
    with pytest.raises(ParseError, match=r"t.wrl:2:16: cannot read a value here: 'geometry'"):
        _load(VRML + "Shape { wobble geometry Box {} }")


# ------------------------------------------------------------------ warnings, strict
def test_each_unknown_warns_once_with_its_place():
    s = _load(VRML + "Foo { }\nFoo { }\nBox { sise 1 }\nBox { sise 2 }")
    assert s.warnings == [
        "t.wrl:2:1: unknown node type 'Foo': kept as written, with its fields and children, and not drawn",
        "t.wrl:4:7: Box has no field 'sise': its value is kept as written and not used"]


@pytest.mark.parametrize("text, message", [
    ("Foo { }", "t.wrl:2:1: unknown node type 'Foo'"),
    ("Box { sise 1 2 3 }", "t.wrl:2:7: Box has no field 'sise'"),
    ("DEF G Group {} DEF T TimeSensor {} ROUTE T.cycleTime TO G.switchon",
     "t.wrl:2:57: Group 'G' has no field or event 'switchon'"),
    ('EXTERNPROTO P [] "missing.wrl"\nP {}', "t.wrl:2:1: EXTERNPROTO P: cannot load it"),
])
def test_strict_refuses_as_before(text, message):
    with pytest.raises(ParseError, match=message):
        _load(VRML + text, strict=True)
    _load(VRML + text)   # liberal: loads


def test_strict_xml_refuses_unknown_nodes_fields_and_routes():
    for body, words in [("<Bogus/>", "unknown node type <Bogus>"), ('<Box sise="1"/>', "no field 'sise'"),
                        ('<Group DEF="G"/><ROUTE fromNode="G" fromField="x" toNode="G" toField="y"/>',
                         "has no field or event")]:
        text = f"<X3D><Scene>{body}</Scene></X3D>"
        with pytest.raises(ParseError, match=words):
            pyafx.loads(text, "x3d", strict=True)
        pyafx.loads(text, "x3d")


def test_validate_reports_each_kept_unknown_and_info_lists_them():
    from pyafx.cli.commands.summary import summarize

    s = _load(VRML + "DEF S Shape { wobble 1 geometry Foo { } }\nDEF T TimeSensor {}\n"
                     "ROUTE T.cycleTime TO S.nothing")
    rules = [e.message for e in pyafx.check(s).errors]
    assert any("Shape has no field 'wobble'" in r for r in rules)
    assert any("unknown node type 'Foo'" in r for r in rules)
    assert any("no field or event 'nothing'" in r for r in rules)
    unk = summarize(s)["unknown"]
    assert unk == {"nodes": {"Foo": 1}, "fields": {"Shape.wobble": 1},
                   "routes": ["TimeSensor 'T'.cycleTime TO Shape 'S'.nothing"]}


def test_the_renderer_skips_unknown_nodes():
    s = _load(VRML + "Foo { children [ Shape { geometry Box { } } ] }\n"
                     "Shape { wobble 3 appearance Appearance { material Material { diffuseColor 1 0 0 } } "
                     "geometry Box { } }")
    img = pyafx.render(s, size=(32, 24))
    # the known red box is drawn; the unknown Foo's child is not (it is no part of the known graph)
    centre = img[12, 16]
    assert centre[0] > 0.3 and centre[1] < 0.1 and centre[3] == 1


def test_cli_strict_option(tmp_path):
    from click.testing import CliRunner

    from pyafx.cli.main import main

    f = tmp_path / "s.wrl"
    f.write_text(VRML + "Shape { geometry Teapot2 { } }")
    r = CliRunner().invoke(main, ["info", str(f)])
    assert r.exit_code == 0 and "Teapot2" in r.output
    r = CliRunner().invoke(main, ["info", "--strict", str(f)])
    assert r.exit_code != 0 and "unknown node type 'Teapot2'" in r.output and "Traceback" not in r.output
    r = CliRunner().invoke(main, ["validate", str(f)])
    assert r.exit_code != 0 and "unknown node type 'Teapot2'" in r.output


# ------------------------------------------------------------------ round trips
#: Every kind of kept unknown, in the VRML-family syntax.
CLASSIC_BODY = """
DEF M Material { }
DEF S Shape {
  wobble 1 2 3
  label "a b"
  flags [TRUE FALSE]
  list [1 2, 3 4]
  holder Box { }
  many [ USE M Sphere { } ]
  nothing NULL
  geometry Gizmo {
    spin 0.5
    part DEF P Cone { }
    kids [ Shape { geometry USE P } ]
  }
}
DEF G Group { }
DEF T TimeSensor { }
ROUTE T.cycleTime TO G.switchon
ROUTE T.fraction_changed TO S.wobble
"""


def _kinds(s):
    shape = s.roots[1]
    giz = shape.geometry
    return (shape.get("wobble").text, shape.get("label").text, shape.get("flags").text, shape.get("list").text,
            shape.get("holder").type_name, [n.type_name for n in shape.get("many")], shape.get("nothing"),
            giz.type_name, giz.get("spin").text, giz.get("part").type_name,
            giz.get("kids")[0].geometry is giz.get("part"),
            [(r.from_field, r.to_field) for r in s.kept_routes])


EXPECTED_KINDS = ("1 2 3", '"a b"', "[TRUE FALSE]", "[1 2, 3 4]", "Box", ["Material", "Sphere"], None,
                  "Gizmo", "0.5", "Cone", True, [("cycleTime", "switchon"), ("fraction_changed", "wobble")])


@pytest.mark.parametrize("fmt, head", [("wrl", VRML), ("x3dv", "#X3D V3.3 utf8\nPROFILE Full\n"), ("bt", "")])
def test_every_kept_unknown_round_trips_in_the_classic_dialects(fmt, head):
    s = _load(head + CLASSIC_BODY, fmt)
    assert _kinds(s) == EXPECTED_KINDS
    text = pyafx.dumps(s, fmt)
    again = _load(text, fmt)
    assert again == s and _kinds(again) == EXPECTED_KINDS
    assert pyafx.dumps(again, fmt) == text           # stable: written back as read


XML = """<?xml version="1.0" encoding="UTF-8"?>
<X3D profile="Full" version="4.0">
<head><unit category="length" name="cm" conversionFactor="0.01"/></head>
<Scene>
<Material DEF="M"/>
<Shape DEF="S" wobble="1 2 3" label='"a" "b"' flag="true">
 <Gizmo spin="0.5" containerField="geometry"><Cone DEF="P" containerField="part"/><Shape containerField="kids"><Cone USE="P"/></Shape></Gizmo>
 <Sphere containerField="many"/><Material USE="M" containerField="many"/>
</Shape>
<Group DEF="G"/><TimeSensor DEF="T"/>
<ROUTE fromNode="T" fromField="cycleTime" toNode="G" toField="switchon"/>
<EXPORT localDEF="G" AS="GG"/>
</Scene></X3D>
"""


def test_every_kept_unknown_round_trips_in_x3d_xml():
    s = pyafx.loads(XML, "x3d")
    shape = s.roots[1]
    assert shape.get("wobble") == RawValue("1 2 3", "xml") and shape.get("label").text == '"a" "b"'
    giz = shape.geometry
    # XML cannot say whether an unknown node field holds one node or many: a list
    assert giz.type_name == "Gizmo" and [n.type_name for n in giz.get("part")] == ["Cone"]
    assert giz.get("kids")[0].geometry is giz.get("part")[0]
    assert [n.type_name for n in shape.get("many")] == ["Sphere", "Material"]
    assert shape.get("many")[1] is s.roots[0]
    assert [(r.from_field, r.to_field) for r in s.kept_routes] == [("cycleTime", "switchon")]
    assert s.units == [("length", "cm", "0.01")] and s.import_export == ["EXPORT G AS GG"]
    text = pyafx.dumps(s, "x3d")
    again = pyafx.loads(text, "x3d")
    assert again == s and pyafx.dumps(again, "x3d") == text


def test_header_statements_are_kept_in_the_classic_encoding():
    text = ("#X3D V3.3 utf8\nPROFILE Immersive\nCOMPONENT Geospatial:1\nUNIT length km 1000\nMETA \"a\" \"b\"\n"
            "DEF I Inline { url \"x.x3dv\" }\nIMPORT I.Thing AS Local\nDEF G Group { }\nEXPORT G AS Out\n"
            "META \"late\" \"meta\"\n")
    s = _load(text, "x3dv")
    assert s.profile == "Immersive" and s.components == [("Geospatial", "1")]
    assert s.units == [("length", "km", "1000")] and s.metas == [("a", "b"), ("late", "meta")]
    assert s.import_export == ["IMPORT I.Thing AS Local", "EXPORT G AS Out"]
    again = _load(pyafx.dumps(s, "x3dv"), "x3dv")
    assert (again.units, again.metas, again.import_export) == (s.units, s.metas, s.import_export)
    # VRML97 files from X3D tools (Titania) carry META and PROFILE too
    v = _load(VRML + 'PROFILE Full\nMETA "title" "t"\nGroup { }')
    assert v.metas == [("title", "t")] and v.roots[0].type_name == "Group"


# ------------------------------------------------------------------ internal errors (item 6)
SAME_NAME_IS = """
PROTO Clock [ exposedField SFTime cycleInterval 1  eventOut SFFloat fraction_changed ] {
  TimeSensor { cycleInterval IS cycleInterval  fraction_changed IS fraction_changed }
}
PROTO Spin [ eventIn SFFloat set_fraction  eventOut SFRotation value_changed ] {
  OrientationInterpolator { key [0 1] keyValue [0 0 1 0, 0 0 1 3]
    set_fraction IS set_fraction  value_changed IS value_changed }
}
DEF C Clock { }
DEF R Spin { }
DEF X Transform { }
ROUTE C.fraction_changed TO R.set_fraction
ROUTE R.value_changed TO X.set_rotation
"""


@pytest.mark.parametrize("fmt, head", [("wrl", VRML), ("x3dv", "#X3D V3.3 utf8\nPROFILE Full\n"), ("bt", "")])
def test_same_name_is_with_a_route_does_not_recurse(fmt, head):
    s = _load(head + SAME_NAME_IS, fmt, strict=True)
    (r1, r2) = s.routes
    assert (r1.from_node.type_name, r1.from_field) == ("TimeSensor", "fraction_changed")
    assert (r1.to_node.type_name, r1.to_field) == ("OrientationInterpolator", "set_fraction")
    assert (r2.from_node.type_name, r2.to_node.type_name) == ("OrientationInterpolator", "Transform")


@pytest.mark.parametrize("text, where", [
    ("DEF S Script { field MFVec4f v [1 2 3 4 5] }", "t.wrl:2:32"),
    ("PROTO P [ field MFVec4f v [1 2 3 4 5] ] { Group {} }", "t.wrl:2:27"),
    ("DEF S Script { field SFVec4f v 1 2 3 }", "t.wrl:2:38"),
])
def test_vec4f_counts_are_located_errors(text, where):
    with pytest.raises(ParseError, match=where + r": (MF|SF)Vec4f needs"):
        _load(VRML + text)


def test_empty_bt_file_is_an_error_naming_it(tmp_path):
    for body in ("", "\n  \n", "# only a comment\n"):
        f = tmp_path / "empty.bt"
        f.write_text(body)
        with pytest.raises(ParseError, match=r"empty\.bt:1:1: the BT file holds no scene"):
            pyafx.load(f)


# ------------------------------------------------------------------ X3D 4.0 and extensions
def test_x3d4_nodes_and_renames_load_without_warnings():
    s = _load("#X3D V4.0 utf8\nPROFILE Full\n"
              "Switch { whichChoice 0 children [ Shape { appearance Appearance { "
              "material PhysicalMaterial { baseColor 1 0 0 } } geometry Box { metadata MetadataString { "
              "value \"m\" } } } ] }\n"
              "LOD { children [ Group { } ] }\nMatrixTransform { matrix 2 0 0 0 0 2 0 0 0 0 2 0 0 0 0 1 }\n"
              "DEF D Transform { } Viewpoint { } OrthoViewpoint { fieldOfView [-1 -1 1 1] }\n", "x3dv")
    assert s.warnings == []
    sw = s.roots[0]
    assert len(sw.choice) == 1 and sw.choice[0].appearance.material.type_name == "PhysicalMaterial"
    assert len(s.roots[1].level) == 1
    m = s.roots[2].get("matrix")
    assert m.shape == (16,) and m[0] == 2 and m[15] == 1


def test_known_extensions_load_without_warnings():
    s = _load(VRML + 'KambiNavigationInfo { timeOriginAtLoad TRUE headlight FALSE }\n'
                     'Shape { shading "PHONG" appearance Appearance { blendMode BlendMode { srcFactor "one" } '
                     'texture ImageTexture { alphaChannel "NONE" } } geometry Teapot { } }\n'
                     'Fog { volumetric TRUE }\nDEF L Logger { level 3 }\n')
    assert s.warnings == []
    assert s.roots[1].get("shading") == "PHONG"
    assert s.roots[1].appearance.get("blendMode").srcFactor == "one"
    assert s.roots[0].headlight is False and s.roots[0].get("timeOriginAtLoad") is True
    assert pyafx.check(s).ok or all("Logger" not in e.message for e in pyafx.check(s).errors)


def test_generated_x3d_tables_match_the_pinned_x3d_package():
    pytest.importorskip("x3d")
    import sys
    from importlib.metadata import version
    from pathlib import Path

    tools = str(Path(__file__).resolve().parents[2] / "tools")
    if tools not in sys.path:
        sys.path.insert(0, tools)
    import gen_x3d_nodes as gen

    from pyafx.scene.nodes import x3d4_generated

    if version("x3d") != gen.PINNED_VERSION:
        pytest.skip(f"x3d {version('x3d')} installed; the module is generated from {gen.PINNED_VERSION}")
    assert x3d4_generated.X3D_PACKAGE_VERSION == gen.PINNED_VERSION
    assert gen.generate() == gen.OUT.read_text(encoding="utf-8")


def test_generated_x3d_tables_hold_x3d4_facts():
    # facts of ISO/IEC 19775-1 (X3D 4.0), independent of the generator
    from pyafx.scene.nodes.x3d4_generated import NODES

    rows = {f[0]: f for f in NODES["PhysicalMaterial"][2]}
    assert rows["baseColor"][1:4] == ("SFColor", "inputOutput", "1 1 1")
    assert rows["metallic"][3] == "1" and rows["roughness"][3] == "1"
    assert NODES["PhysicalMaterial"][1] == "material"
    assert "X3DMaterialNode" in NODES["PhysicalMaterial"][0]
    sw = {f[0]: f for f in NODES["Switch"][2]}
    assert "children" in sw and "choice" not in sw
    assert all("metadata" in {f[0] for f in rows_} for _, _, rows_ in NODES.values())
    assert {f[0]: f[1] for f in NODES["TextureTransformMatrix3D"][2]}["matrix"] == "SFMatrix4f"


def test_route_ends_may_have_blanks_around_the_dot():
    # the VRML97 grammar has '.' as its own terminal; Titania's files write 'Timer .time'
    s = _load(VRML + "DEF T TimeSensor {} DEF P PositionInterpolator {} DEF X Transform {}\n"
                     "ROUTE T .fraction_changed TO P. set_fraction\nROUTE P . value_changed TO X.set_translation")
    assert [(r.from_field, r.to_field) for r in s.routes] == [("fraction_changed", "set_fraction"),
                                                               ("value_changed", "translation")]
    assert s.warnings == []


def test_an_unloaded_externprotos_instance_keeps_fields_its_declaration_lacks():
    text = VRML + 'EXTERNPROTO R [ exposedField SFTime cycleInterval ] "nothere.wrl"\nDEF X R { cycleInterval 2 pauseTime 3 }\n'
    s = _load(text)
    node = s.roots[0]
    assert node.cycleInterval == 2.0 and node.get("pauseTime") == RawValue("3")
    assert any("PROTO R has no field 'pauseTime': its value is kept as written" in w for w in s.warnings)
    again = _load(pyafx.dumps(s, "wrl"))
    assert again == s and again.roots[0].get("pauseTime") == RawValue("3")
    with pytest.raises(ParseError):
        _load(text, strict=True)
