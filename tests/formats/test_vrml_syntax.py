"""The grammar: one reader for BT, VRML97 and X3D classic."""

import numpy as np
import pytest

import pyafx
from pyafx.base.errors import ParseError


def test_header_detection():
    assert pyafx.loads("#VRML V2.0 utf8\nGroup {}").format == "wrl"
    assert pyafx.loads("#X3D V3.3 utf8\nPROFILE Immersive\nGroup {}").format == "x3dv"
    assert pyafx.loads("Group {}").format == "bt"


def test_comments_commas_and_hex():
    s = pyafx.loads("""#VRML V2.0 utf8
    # a comment
    Shape { # trailing comment
      geometry IndexedFaceSet {
        coord Coordinate { point [ 0 0 0, 1 0 0,, 1 1 0 # comment inside a list
        ] }
        coordIndex [ 0x0 0x1, 2 -1 ]
      }
    }""")
    ifs = s.roots[0].geometry
    assert ifs.coord.point.shape == (3, 3)
    assert ifs.coordIndex.tolist() == [0, 1, 2, -1]


def test_booleans_per_dialect():
    assert pyafx.loads("Box { solid false }", "bt").roots[0].solid is False
    assert pyafx.loads("#VRML V2.0 utf8\nBox { solid FALSE }").roots[0].solid is False
    with pytest.raises(ParseError, match="TRUE/FALSE"):
        pyafx.loads("#VRML V2.0 utf8\nBox { solid false }")


def test_x3d_access_keywords_in_proto_and_is():
    s = pyafx.loads("""#X3D V3.0 utf8
    PROFILE Interchange
    PROTO Thing [ inputOutput SFVec3f size 1 1 1  initializeOnly SFString label "x" ] {
      Shape { geometry Box { size IS size } }
    }
    Thing { size 2 3 4 }
    Thing { }
    """)
    a, b = s.roots
    assert a.type_name == "Shape" and a.proto_name == "Thing"
    assert a.geometry.size.tolist() == [2, 3, 4]
    assert b.geometry.size.tolist() == [1, 1, 1]
    assert a.geometry is not b.geometry   # every instance gets its own nodes


def test_nested_proto_and_def_scoping():
    s = pyafx.loads("""#VRML V2.0 utf8
    PROTO Inner [ field SFColor c 1 0 0 ] { Material { diffuseColor IS c } }
    PROTO Outer [ field SFColor c 0 1 0 ] {
      DEF S Shape { appearance Appearance { material Inner { c IS c } } geometry Sphere { } }
    }
    DEF S Outer { c 0 0 1 }
    USE S
    """)
    a, b = s.roots
    assert a is b
    assert a.appearance.material.diffuseColor.tolist() == [0, 0, 1]


def test_externproto_loads_from_a_file(tmp_path):
    (tmp_path / "lib.wrl").write_text("#VRML V2.0 utf8\nPROTO Red [ field SFFloat r 1 ] "
                                      "{ Material { diffuseColor IS r ... } }".replace(" ...", "")
                                      .replace("diffuseColor IS r", "transparency IS r"))
    (tmp_path / "main.wrl").write_text('#VRML V2.0 utf8\nEXTERNPROTO Red [ field SFFloat r ] "lib.wrl#Red"\n'
                                       'Shape { appearance Appearance { material Red { r 0.5 } } }')
    s = pyafx.load(tmp_path / "main.wrl")
    assert s.roots[0].appearance.material.transparency == 0.5


def test_externproto_missing_file_is_a_clear_error(tmp_path):
    (tmp_path / "main.wrl").write_text('#VRML V2.0 utf8\nEXTERNPROTO Red [ field SFFloat r ] "nothere.wrl"\n')
    with pytest.raises(ParseError, match=r"main.wrl:2:1: EXTERNPROTO Red: cannot load it.*no such file"):
        pyafx.load(tmp_path / "main.wrl", strict=True)


def test_externproto_outside_the_scene_tree_is_refused(tmp_path):
    (tmp_path / "lib.wrl").write_text("#VRML V2.0 utf8\nPROTO P [] { Group {} }")
    sub = tmp_path / "scene"
    sub.mkdir()
    (sub / "main.wrl").write_text('#VRML V2.0 utf8\nEXTERNPROTO P [] "../lib.wrl"\nP {}')
    with pytest.raises(ParseError, match="outside the scene's folder"):
        pyafx.load(sub / "main.wrl", strict=True)
    assert pyafx.load(sub / "main.wrl", allow_outside=True).roots[0].type_name == "Group"


def test_externproto_urn_aliases_a_builtin_afx_node():
    s = pyafx.loads('#VRML V2.0 utf8\nEXTERNPROTO MorphShape [ exposedField MFFloat weights ] '
                    '"urn:mpeg:mpeg4:MorphShape"\nMorphShape { weights [ ] }')
    assert s.roots[0].type_name == "MorphShape"


def test_routes():
    s = pyafx.loads("""#VRML V2.0 utf8
    DEF T TimeSensor { loop TRUE }
    DEF I PositionInterpolator { key [0 1] keyValue [0 0 0, 1 1 1] }
    DEF X Transform { }
    ROUTE T.fraction_changed TO I.set_fraction
    ROUTE I.value_changed TO X.set_translation
    """)
    assert [(r.from_field, r.to_field) for r in s.routes] == [("fraction_changed", "set_fraction"),
                                                              ("value_changed", "translation")]
    again = pyafx.loads(pyafx.dumps(s))
    assert again == s


def test_route_type_mismatch_is_an_error():
    with pytest.raises(ParseError, match="types differ"):
        pyafx.loads("#VRML V2.0 utf8\nDEF T TimeSensor {} DEF X Transform {}\n"
                    "ROUTE T.fraction_changed TO X.set_translation", strict=True)


def test_sfimage_is_lower_left_first():
    s = pyafx.loads("PixelTexture { image 2 2 3 0xFF0000 0x00FF00 0x0000FF 0xFFFFFF }", "bt")
    img = s.roots[0].image
    assert img.shape == (2, 2, 3) and img.dtype == np.uint8
    assert img[0, 0].tolist() == [255, 0, 0]      # first value = bottom-left pixel
    assert img[0, 1].tolist() == [0, 255, 0]
    assert img[1, 0].tolist() == [0, 0, 255]      # third value starts the next row up
    again = pyafx.loads(pyafx.dumps(s))
    assert np.array_equal(again.roots[0].image, img)


def test_bt_commands_all_kinds_round_trip():
    text = """Group { children [ DEF G Group { children [ DEF B Shape { } ] } DEF M MorphShape { weights [0] targetShapes [ Shape {} ] } ] }
    AT 500 { REPLACE M.weights BY [1] }
    AT 600 { INSERT AT G.children[0] Shape { geometry Box {} } APPEND TO G.children DEF C Shape {} }
    AT 700 { DELETE B  DELETE G.children[0]  REPLACE M.weights[0] BY 0.5 }
    RT 100 { REPLACE C BY Shape { geometry Sphere {} } }
    """
    s = pyafx.loads(text, "bt")
    kinds = [c.kind for b in s.commands for c in b.commands]
    assert kinds == ["replace_field", "insert", "insert", "delete", "delete_indexed", "replace_indexed",
                     "replace_node"]
    assert s.commands[-1].time_ms == 800
    assert pyafx.loads(pyafx.dumps(s, "bt"), "bt") == s


def test_replace_on_a_field_is_refused():
    with pytest.raises(ParseError, match=r"1:\d+: .*is a 'field'"):
        pyafx.loads("DEF P PointTextureV2 { } AT 10 { REPLACE P.width BY 3 }", "bt")


def test_float_precision_survives_writing():
    s = pyafx.loads("Coordinate { point [0.1 0.2 0.3, 1e-7 3.4028235e38 -0.33333334] }", "bt")
    again = pyafx.loads(pyafx.dumps(s))
    assert np.array_equal(again.roots[0].point, s.roots[0].point)


def test_depthimage_always_writes_fov_and_splat_range():
    s = pyafx.loads("DepthImageV2 { }", "bt")
    text = pyafx.dumps(s)
    assert "fieldOfView 0.785398 0.785398" in text and "splatMinMax 0.1115 0.9875" in text


def test_dump_is_atomic(tmp_path):
    s = pyafx.loads("Group { }", "bt")
    target = tmp_path / "out.bt"
    target.write_text("old")

    class Boom(Exception):
        pass

    import pyafx.formats.vrml_write as w
    orig = w.Writer.dumps
    try:
        def bad(self, scene):
            raise Boom()
        w.Writer.dumps = bad
        with pytest.raises(Boom):
            pyafx.dump(s, target)
    finally:
        w.Writer.dumps = orig
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["out.bt"]


def test_sf_float_vectors_stored_as_coerce_stores_them():
    # the reader's one-call conversion of SF float vectors against coerce, the general rule
    from pyafx.formats.vrml import _canonical
    from pyafx.scene.fields import FIELD_TYPES, coerce
    rng = np.random.default_rng(5)
    for name in ("SFVec2f", "SFVec3f", "SFColor", "SFRotation", "SFVec4f", "SFVec3d", "SFVec2d", "SFColorRGBA"):
        ft = FIELD_TYPES.get(name)
        if ft is None:
            continue
        for scale in (1e-40, 1e-3, 1.0, 1e5, 3.5e38, 1e300):
            v = (rng.standard_normal(ft.width) * scale).tolist()
            with np.errstate(over="ignore"):     # (both warn alike where float32 overflows)
                got, want = _canonical(ft, v), coerce(ft, v)
            assert got.dtype == want.dtype and got.shape == want.shape
            assert np.array_equal(got.view(np.uint8), want.view(np.uint8)), (name, v)


@pytest.mark.parametrize("gpac", [False, True])
def test_sf_vector_numbers_read_as_the_tokens_give_them(gpac):
    # Lexer.numbers (one regex match for an SF vector) against next(), token by token, on
    # random runs of numbers, gaps, comments and near-numbers
    from pyafx.formats.vrml_lexer import NUMBER, Lexer
    rng = np.random.default_rng(11 + gpac)
    parts = ["1", "-2.5", "+.5", "3.", "1e5", "1e", "2E-3", "0x1F", "-0X0a", "0x", "1.2.3", "12", "007",
             " ", ",", "\n", "# c\n", "// d\n", "#", "abc", "]", "[", "}", "\"s\"", "e5", ".", "+", "$FF"]
    for _ in range(3000):
        text = "".join(rng.choice(parts, int(rng.integers(1, 9))))
        k = int(rng.integers(2, 5))
        fast = Lexer(text, gpac_strings=gpac)
        got = fast.numbers(k)
        slow = Lexer(text, gpac_strings=gpac)
        want = []
        try:
            for _ in range(k):
                kind, tok, _ = slow.next()
                if kind != NUMBER:
                    break
                want.append(float(int(tok, 16)) if "x" in tok.lower() else float(tok))
        except Exception:
            pass
        if len(want) == k:
            assert got == want and fast.pos == slow.pos, text
        else:
            assert got is None and fast.pos == 0, text
