"""Node interface tables drive defaults, access rules and node-type checks."""

import numpy as np
import pytest

import pyafx
from pyafx.scene.node import NODE_TYPES, Node, nodes_equal
from pyafx.scene.nodes import AFX_NODES

REQUIRED = """Group Transform Shape Appearance Material ImageTexture PixelTexture MovieTexture
TextureTransform IndexedFaceSet IndexedLineSet PointSet Coordinate Normal Color TextureCoordinate Box
Sphere Cylinder Cone Viewpoint DirectionalLight PointLight SpotLight NavigationInfo Background
WorldInfo TimeSensor ScalarInterpolator PositionInterpolator OrientationInterpolator ColorInterpolator
CoordinateInterpolator NormalInterpolator MultiTextureCoordinate MultiTextureTransform
TextureCoordinateGenerator""".split()


def test_every_required_node_is_declared():
    missing = [n for n in REQUIRED + list(AFX_NODES) if n not in NODE_TYPES]
    assert not missing


@pytest.mark.parametrize("node, field, default", [
    # docs/standard.md §2.1: the standard's defaults, not GPAC's
    ("DepthImageV2", "fieldOfView", [0.785398, 0.785398]),
    ("DepthImageV2", "splatMinMax", [0.1115, 0.9875]),
    ("DepthImageV2", "position", [0, 0, 10]),
    ("DepthImageV2", "nearPlane", 10.0),
    ("DepthImageV2", "farPlane", 100.0),
    ("DepthImageV2", "orthographic", True),
    ("PointTextureV2", "width", 256),
    ("PointTextureV2", "depthNbBits", 7),
    ("MultiTexture", "alpha", 1.0),
    ("MultiTexture", "color", [1, 1, 1]),
    ("MultiTexture", "transparent", False),
    ("MorphShape", "morphID", 0),
    ("Material", "diffuseColor", [0.8, 0.8, 0.8]),
    ("Viewpoint", "fieldOfView", 0.785398),
])
def test_defaults_match_the_spec(node, field, default):
    v = Node(node).get(field)
    np.testing.assert_allclose(np.asarray(v, dtype=float), np.asarray(default, dtype=float), rtol=1e-6)


@pytest.mark.parametrize("node, field, access", [
    ("DepthImageV2", "splatMinMax", "field"), ("DepthImageV2", "diTexture", "field"),
    ("DepthImageV2", "position", "exposedField"), ("MorphShape", "weights", "exposedField"),
    ("PointTextureV2", "depth", "field"), ("SimpleTextureV2", "texture", "field"),
    ("MultiTexture", "mode", "exposedField"),
])
def test_access_kinds_match_the_spec(node, field, access):
    assert NODE_TYPES[node].fields[field].access == access


def test_defaults_are_copies():
    n = Node("Transform")
    n.get("translation")[0] = 5
    assert Node("Transform").get("translation")[0] == 0


def test_unknown_field_and_event_values_are_refused():
    n = Node("Group")
    with pytest.raises(AttributeError):
        n.nosuchfield = 1
    with pytest.raises(AttributeError):
        n.set("addChildren", [])


def test_node_type_membership_comes_from_the_table():
    assert "SFShapeNode" in NODE_TYPES["Shape"].ndts
    assert "SFDepthTextureNode" in NODE_TYPES["PointTextureV2"].ndts
    assert "SFTextureNode" in NODE_TYPES["MultiTexture"].ndts
    assert "SFTextureNode" not in NODE_TYPES["SimpleTextureV2"].ndts


def test_wrong_node_type_in_a_field_is_a_parse_error():
    with pytest.raises(pyafx.ParseError, match="cannot be the value of diTexture"):
        pyafx.loads("DepthImageV2 { diTexture ImageTexture { } }", "bt", strict=True)
    # read liberally it is kept with a warning, and validation reports it
    s = pyafx.loads("DepthImageV2 { diTexture ImageTexture { } }", "bt")
    assert any("cannot be the value of diTexture" in w for w in s.warnings)
    assert any("cannot be a value of diTexture" in e.message for e in pyafx.check(s).errors)


def test_structural_equality_ignores_def_names_but_not_values():
    a = Node("Shape", def_name="A", geometry=Node("Box", size=[1, 2, 3]))
    b = Node("Shape", geometry=Node("Box", size=[1, 2, 3]))
    c = Node("Shape", geometry=Node("Box", size=[1, 2, 4]))
    assert nodes_equal(a, b) and not nodes_equal(a, c)


def test_repr_is_short_for_big_arrays():
    n = Node("Coordinate", point=np.zeros((1000, 3)))
    assert "array (1000, 3)" in repr(n)


def test_copies_and_pickles_of_a_scene_equal_it():
    # registered node types are one object per process (NodeDecl.__deepcopy__/__reduce__):
    # before, a copy's Transform was a different, "dynamic" type and the scenes differed
    import copy
    import pickle

    import pyafx
    s = pyafx.loads('DEF T Transform { translation 1 2 3 } DEF SC Script { eventIn SFBool set_left '
                    'field SFFloat wheel 0.5 field SFNode t USE T url ["javascript:"] }', "bt")
    for again in (copy.deepcopy(s), pickle.loads(pickle.dumps(s))):
        assert again == s
        assert again.roots[0].decl is s.roots[0].decl and not again.roots[0].decl.dynamic
        sc = again.roots[1]
        assert [f.name for f in sc.decl.declared_fields()] == ["set_left", "wheel", "t"]
        assert sc.t is again.roots[0] and sc.wheel == 0.5
    # a copy is a copy: changing it leaves the source alone
    c = copy.deepcopy(s)
    c.roots[0].translation = [0, 0, 0]
    assert s.roots[0].translation.tolist() == [1, 2, 3]
