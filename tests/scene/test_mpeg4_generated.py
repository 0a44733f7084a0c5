"""The generated MPEG-4 node tables: up to date with their generator, and agreeing
with facts read from GPAC's own generated BIFS tables (gpac/gpac
``include/gpac/internal/bifs_tables.h`` and ``src/scenegraph/mpeg4_nodes.c``)."""

import importlib.util
import sys
from pathlib import Path

import pytest

import pyafx
from pyafx.scene.node import NODE_TYPES, Node
from pyafx.scene.nodes import mpeg4_generated as g
from pyafx.scene.nodes import node_codes
from pyafx.scene.scene import Scene
from tests.formats.test_mp4box import mp4box  # noqa: F401  (the MP4Box fixture)

ROOT = Path(__file__).resolve().parents[2]


def _generator():
    spec = importlib.util.spec_from_file_location("gen_mpeg4_nodes", ROOT / "tools" / "gen_mpeg4_nodes.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod   # dataclasses look their module up there
    spec.loader.exec_module(mod)
    return mod


def test_checked_in_module_is_what_the_generator_writes():
    gen = _generator()
    expected = gen.render(gen.load_all())
    actual = (ROOT / "pyafx" / "scene" / "nodes" / "mpeg4_generated.py").read_text(encoding="utf-8")
    assert actual == expected, "run: python tools/gen_mpeg4_nodes.py"


def test_generator_refuses_broken_templates():
    gen = _generator()
    with pytest.raises(gen.TemplateError, match="not closed"):
        gen.parse_templates("PROTO A [ #%NDT=SFWorldNode %COD=N\nfield SFBool b TRUE\n", 1, "t.txt")
    with pytest.raises(gen.TemplateError, match="t.txt:2: not a field row"):
        gen.parse_templates("PROTO A [ #%NDT=SFWorldNode %COD=N\nfeld SFBool b TRUE\n]{}\n", 1, "t.txt")


# (ndt, version): (node count, code bits), as GPAC's bifs_tables.h defines them.
GPAC_NDT_SIZES = {
    ("SFWorldNode", 1): (100, 7), ("SF3DNode", 1): (52, 6), ("SF2DNode", 1): (31, 5),
    ("SFStreamingNode", 1): (5, 3), ("SFAppearanceNode", 1): (1, 1), ("SFAudioNode", 1): (7, 3),
    ("SFBackground3DNode", 1): (1, 1), ("SFBackground2DNode", 1): (1, 1),
    ("SFGeometryNode", 1): (17, 5), ("SFColorNode", 1): (1, 1), ("SFTextureNode", 1): (5, 3),
    ("SFCoordinateNode", 1): (1, 1), ("SFCoordinate2DNode", 1): (1, 1),
    ("SFExpressionNode", 1): (1, 1), ("SFFaceDefMeshNode", 1): (1, 1),
    ("SFFaceDefTablesNode", 1): (1, 1), ("SFFaceDefTransformNode", 1): (1, 1),
    ("SFFAPNode", 1): (1, 1), ("SFFDPNode", 1): (1, 1), ("SFFITNode", 1): (1, 1),
    ("SFFogNode", 1): (1, 1), ("SFFontStyleNode", 1): (1, 1), ("SFTopNode", 1): (4, 3),
    ("SFLinePropertiesNode", 1): (1, 1), ("SFMaterialNode", 1): (2, 2),
    ("SFNavigationInfoNode", 1): (1, 1), ("SFNormalNode", 1): (1, 1),
    ("SFTextureCoordinateNode", 1): (1, 1), ("SFTextureTransformNode", 1): (1, 1),
    ("SFViewpointNode", 1): (1, 1), ("SFVisemeNode", 1): (1, 1),
    ("SFWorldNode", 2): (12, 4), ("SF3DNode", 2): (3, 3), ("SF2DNode", 2): (2, 2),
    ("SFGeometryNode", 2): (1, 2), ("SFMaterialNode", 2): (2, 2), ("SFBAPNode", 2): (1, 2),
    ("SFBDPNode", 2): (1, 2), ("SFBodyDefTableNode", 2): (1, 2),
    ("SFBodySegmentConnectionHintNode", 2): (1, 2), ("SFPerceptualParameterNode", 2): (1, 2),
    ("SFWorldNode", 3): (3, 2), ("SF3DNode", 3): (3, 2), ("SF2DNode", 3): (3, 2),
    ("SFTemporalNode", 3): (2, 2),
    ("SFWorldNode", 4): (5, 3), ("SF3DNode", 4): (5, 3), ("SF2DNode", 4): (5, 3),
    ("SFTextureNode", 4): (1, 1),
    ("SFWorldNode", 5): (39, 6), ("SF3DNode", 5): (17, 5), ("SF2DNode", 5): (9, 4),
    ("SFAppearanceNode", 5): (1, 1), ("SFGeometryNode", 5): (10, 4), ("SFTextureNode", 5): (1, 1),
    ("SFDepthImageNode", 5): (1, 1), ("SFBlendListNode", 5): (1, 1), ("SFFrameListNode", 5): (1, 1),
    ("SFLightMapNode", 5): (1, 1), ("SFSurfaceMapNode", 5): (1, 1), ("SFViewMapNode", 5): (1, 1),
    ("SFParticleInitializerNode", 5): (1, 1), ("SFInfluenceNode", 5): (2, 2),
    ("SFDepthTextureNode", 5): (2, 2), ("SFSBBoneNode", 5): (1, 1), ("SFSBMuscleNode", 5): (1, 1),
    ("SFSBSegmentNode", 5): (1, 1), ("SFSBSiteNode", 5): (1, 1), ("SFBaseMeshNode", 5): (1, 1),
    ("SFSubdivSurfaceSectorNode", 5): (1, 1),
    ("SFWorldNode", 6): (12, 4), ("SF3DNode", 6): (5, 3), ("SF2DNode", 6): (5, 3),
    ("SFGeometryNode", 6): (2, 2), ("SFTextureNode", 6): (3, 2), ("SFFontStyleNode", 6): (1, 1),
    ("SFLinePropertiesNode", 6): (1, 1), ("SFTextureTransformNode", 6): (1, 1),
    ("SFViewportNode", 6): (1, 1),
    ("SFWorldNode", 7): (11, 4), ("SF3DNode", 7): (6, 3), ("SF2DNode", 7): (3, 2),
    ("SFAudioNode", 7): (2, 2), ("SFTextureNode", 7): (1, 1), ("SFDepthImageNode", 7): (1, 1),
    ("SFDepthTextureNode", 7): (2, 2),
    ("SFWorldNode", 8): (2, 2), ("SF3DNode", 8): (1, 1), ("SF2DNode", 8): (1, 1),
    ("SFMusicScoreNode", 8): (1, 1),
    ("SFWorldNode", 9): (6, 3), ("SF3DNode", 9): (6, 3), ("SFGeometryNode", 9): (6, 3),
    ("SFWorldNode", 10): (5, 3), ("SF3DNode", 10): (5, 3), ("SF2DNode", 10): (4, 3),
    ("SFTextureNode", 10): (1, 1),
}


def test_every_ndt_table_has_gpacs_size_and_code_bits():
    assert set(g.NDT_NODES) == set(GPAC_NDT_SIZES)
    for key, (count, bits) in GPAC_NDT_SIZES.items():
        assert (len(g.NDT_NODES[key]), node_codes.ndt_bits(*key)) == (count, bits), key


def test_ndt_lists_in_gpacs_order():
    assert g.NDT_NODES[("SFGeometryNode", 1)] == (
        "Bitmap", "Box", "Circle", "Cone", "Curve2D", "Cylinder", "ElevationGrid", "Extrusion",
        "IndexedFaceSet", "IndexedFaceSet2D", "IndexedLineSet", "IndexedLineSet2D", "PointSet",
        "PointSet2D", "Rectangle", "Sphere", "Text")
    assert g.NDT_NODES[("SFTopNode", 1)] == ("Group", "Layer2D", "Layer3D", "OrderedGroup")
    assert g.NDT_NODES[("SFWorldNode", 7)] == (
        "AdvancedAudioBuffer", "AudioChannelConfig", "DepthImageV2", "MorphShape", "MultiTexture",
        "PointTextureV2", "SBVCAnimationV2", "SimpleTextureV2", "SurroundingSound",
        "Transform3DAudio", "WideSound")
    assert g.NDT_NODES[("SF3DNode", 7)] == (
        "DepthImageV2", "MorphShape", "SBVCAnimationV2", "SurroundingSound", "Transform3DAudio",
        "WideSound")
    # Not alphabetical: file order (ProximitySensor2D before ProximitySensor).
    w1 = g.NDT_NODES[("SFWorldNode", 1)]
    assert w1.index("ProximitySensor2D") + 1 == w1.index("ProximitySensor")
    assert g.NDT_NODES[("SFWorldNode", 3)] == ("TemporalTransform", "TemporalGroup", "ServerCommand")


def test_node_codes_leave_the_escape_codes_free():
    # v1: code 0 escapes to the next version; v2 also reserves 1 (PROTO).
    assert node_codes.node_code("SFWorldNode", 1, "Anchor") == 1
    assert node_codes.node_code("SFWorldNode", 2, "AcousticMaterial") == 2
    assert node_codes.node_code("SFDepthTextureNode", 7, "SimpleTextureV2") == 2
    assert node_codes.node_from_code("SFWorldNode", 1, 0) is None
    assert node_codes.node_from_code("SFWorldNode", 2, 1) is None
    assert node_codes.node_from_code("SFWorldNode", 1, 100) == "WorldInfo"
    assert node_codes.node_from_code("SFWorldNode", 1, 101) is None
    with pytest.raises(KeyError):
        node_codes.node_code("SFGeometryNode", 1, "Transform")


def test_field_modes_match_gpacs_index_tables():
    # GPAC: Anchor_Def2All {2,3,4,5}, In2All {0..6}, Out2All {2,3,4,5}, no DYN.
    a = g.NODES["Anchor"]
    idx = {f.name: i for i, f in enumerate(a.fields)}
    assert [idx[f.name] for f in a.fields_in_mode("def")] == [2, 3, 4, 5]
    assert [idx[f.name] for f in a.fields_in_mode("in")] == [0, 1, 2, 3, 4, 5, 6]
    assert [idx[f.name] for f in a.fields_in_mode("out")] == [2, 3, 4, 5]
    assert a.fields_in_mode("dyn") == ()
    # AudioBuffer: DEF/IN {0..7}, OUT {0..9}, DYN {1} (pitch).
    b = g.NODES["AudioBuffer"]
    idx = {f.name: i for i, f in enumerate(b.fields)}
    assert [idx[f.name] for f in b.fields_in_mode("def")] == list(range(8))
    assert [idx[f.name] for f in b.fields_in_mode("out")] == list(range(10))
    assert [idx[f.name] for f in b.fields_in_mode("dyn")] == [1]
    with pytest.raises(ValueError):
        b.fields_in_mode("bogus")


def test_quantisation_animation_and_bounds_as_gpac_reads_them():
    num = g.NODES["AudioBuffer"].field("numChan")     # GPAC: QType 13, 8 bits, [0, 255]
    assert (num.quant, num.quant_bits, num.anim) == (13, 8, 0)
    assert num.bounds == g.Bounds(0.0, 255.0, False, False)
    pitch = g.NODES["AudioBuffer"].field("pitch")     # AType 7, QType 0, [0, +inf)
    assert (pitch.quant, pitch.anim, pitch.bounds.lo, pitch.bounds.hi) == (0, 7, 0.0, float("inf"))
    m = g.NODES["MorphShape"]
    assert m.ndts == ("SFWorldNode", "SF3DNode", "SF2DNode")   # the template's trailing comma
    assert m.field("morphID").quant_bits == 7
    assert g.NODES["Conditional"].field("buffer").type == "SFCommandBuffer"
    assert g.NODES["Anchor"].field("url").vrml_type == "MFString"
    assert g.NODES["Appearance"].field("material").ndt == "SFMaterialNode"


def test_every_template_node_and_field_is_in_the_registry():
    for t in g.NODES.values():
        decl = NODE_TYPES[t.name]
        assert set(t.ndts) <= decl.ndts, t.name
        for f in t.fields:
            fd = decl.fields[f.name]
            assert fd.type.multi == (f.type[:2] == "MF"), (t.name, f.name)


def test_hand_declarations_win_where_spec_decides():
    # docs/standard.md §2.1: DepthImageV2 fields are exposedField with the standard's defaults.
    d = NODE_TYPES["DepthImageV2"].fields
    assert d["fieldOfView"].access == "exposedField"
    assert list(d["fieldOfView"].default) == pytest.approx([0.785398, 0.785398])
    assert g.NODES["DepthImageV2"].field("fieldOfView").default == "0.75 0.75"
    # MorphShape's SFShapeNode decision (docs/decisions.md) and Group's MPEG-4 NDTs.
    assert NODE_TYPES["MorphShape"].fields["baseShape"].ndt == "SFShapeNode"
    assert "SFTopNode" in NODE_TYPES["Group"].ndts


@pytest.mark.parametrize("fmt", ["bt", "wrl", "x3dv"])
def test_every_mpeg4_node_with_defaults_round_trips(fmt):
    roots = [Node("Group", children=[Node(name)]) for name in g.NDT_NODES[("SF3DNode", 1)]]
    roots += [Node("Shape", geometry=Node(name)) for v in range(1, 11)
              for name in g.NDT_NODES.get(("SFGeometryNode", v), ())]
    scene = Scene(roots=roots, format=fmt)
    assert pyafx.loads(pyafx.dumps(scene), fmt) == scene


def test_every_mpeg4_node_default_is_gpacs(tmp_path, monkeypatch, mp4box):
    """Each node written with every data field at pyafx's default, through MP4Box -mp4
    and -bt: GPAC's dump leaves out what equals its own defaults, so whatever it writes
    back is a default that differs (a Box size 3 3 3 is the control that it writes)."""
    import shutil
    import subprocess
    import warnings

    from pyafx.formats.vrml_write import Writer

    tested: set[int] = set()
    orig = Writer._should_write
    monkeypatch.setattr(Writer, "_should_write", staticmethod(
        lambda node, fd: (id(node) in tested and not fd.is_event and fd.type.kind != "node") or orig(node, fd)))
    inner = [Node(name) for name in g.NDT_NODES[("SF3DNode", 1)]]
    geoms = [Node(name) for v in range(1, 11) for name in g.NDT_NODES.get(("SFGeometryNode", v), ())]
    tested.update(id(n) for n in inner + geoms)
    control = Node("Box", size=[3, 3, 3])
    roots = ([Node("Group", children=[n]) for n in inner] + [Node("Shape", geometry=n) for n in geoms]
             + [Node("Shape", geometry=control)])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        pyafx.dump(Scene(roots=roots, format="bt"), tmp_path / "s.bt")
    monkeypatch.setattr(Writer, "_should_write", orig)
    r = subprocess.run([mp4box, "-quiet", "-mp4", "s.bt"], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    (tmp_path / "d").mkdir()
    shutil.copy(tmp_path / "s.mp4", tmp_path / "d" / "s.mp4")
    r = subprocess.run([mp4box, "-quiet", "-bt", "s.mp4"], cwd=tmp_path / "d", capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    back = pyafx.load(tmp_path / "d" / "s.bt")
    names = {n.type_name for n in inner + geoms}
    written = sorted((n.type_name, f) for n in back.nodes() if n.type_name in names
                     for f, fd in n.decl.fields.items()
                     if not fd.is_event and fd.type.kind != "node" and n.is_set(f))
    assert ("Box", "size") in written                       # the control: GPAC does write fields
    # a Script's url is always written by GPAC ("javascript:" for an empty one)
    assert [w for w in written if w != ("Box", "size")] == [("Script", "url")]
    assert sum(1 for n in back.nodes() if n.type_name == "Box" and n.is_set("size")) == 1


def test_a_v1_node_from_the_templates_reads_with_its_template_defaults():
    scene = pyafx.loads("Layer2D { size 10 20 children [ Transform2D { rotationAngle 1 } ] }", "bt")
    layer = scene.roots[0]
    assert list(layer.size) == [10, 20]
    assert layer.children[0].scale.tolist() == [1, 1]
    qp = Node("QuantizationParameter")
    assert qp.position3DMin.tolist() == [float("-inf")] * 3 and qp.position3DNbBits == 16


@pytest.mark.parametrize("fmt", ["bt", "wrl", "x3dv"])
def test_every_registered_node_type_round_trips_and_validates(fmt):
    # BT holds MPEG-4's nodes only (the BT writer refuses X3D-only ones: formats/mpeg4_export)
    roots = [Node(name) for name in NODE_TYPES if fmt != "bt" or name in g.NODES]
    scene = Scene(roots=roots, format=fmt)
    assert pyafx.loads(pyafx.dumps(scene, fmt), fmt) == scene
    if fmt == "bt":
        problems = {e.path.split("/")[-1].split(".")[0] for e in pyafx.check(scene).errors}
        # the DIBR textures' defaults describe no depth at all (SPEC.md §2): the only ones
        assert problems == {"SimpleTextureV2", "PointTextureV2"}
