"""Every writer on every scene (tools/conformance.py), and the losses the writers name.

The ``tests/data`` scenes always run; GPAC's testsuite and Titania's corpus run when
their folders are beside the repository (``-m corpus`` selects only those; they take
minutes, so ``-m "not corpus"`` leaves them out).
"""

from __future__ import annotations

import base64
import json
import os
import shutil
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import pyafx
from tests.conftest import CORPUS, REPO, TESTDATA

sys.path.insert(0, str(REPO / "tools"))
import conformance  # noqa: E402

TITANIA = REPO.parent / "shared" / "testdata" / "titania"
#: Writers whose files must read back equal (apart from what a warning names).
EXACT = ("wrl", "x3dv", "x3d")


#: Columns whose internal errors another branch fixes (issue 21 item 5, branch gltfout: the
#: glTF writer); :func:`test_glb_writer_never_crashes_on_bundled_scenes` tracks them.
ELSEWHERE = ("glb",)


def _check_row(row: dict, skip=ELSEWHERE) -> list[str]:
    """What is wrong with one row: an internal error anywhere, or an X3D/VRML cell that
    is neither equal nor a named loss."""
    bad = []
    if row.get("internal"):
        bad.append(f"load: {row['load']}")
    for col, cell in row["cells"].items():
        if col in skip:
            continue
        if cell["outcome"] == "internal":
            bad.append(f"{col}: {cell['reason']}\n{cell.get('traceback', '')}")
        elif col in EXACT and cell["outcome"] in ("differs", "unreadable") and \
                "points outside the scene's folder" not in cell.get("reason", ""):
            # (the folder rule refusing an EXTERNPROTO library the X3D XML reader does not
            # fetch is the reader's rule working, docs/decisions.md)
            bad.append(f"{col}: {cell['outcome']}: {cell.get('reason')}")
    return bad


TESTDATA_SCENES = conformance.scene_files([TESTDATA])


@pytest.mark.parametrize("path", TESTDATA_SCENES, ids=lambda p: str(p.relative_to(TESTDATA)))
def test_every_writer_takes_every_bundled_scene(path):
    row = conformance.run_one(path)
    if row["load"] != "ok":
        # a bundled scene that does not load is a broken fixture only if pyafx crashed
        assert not row.get("internal"), row
        pytest.skip(f"not a loadable scene: {row['load']}")
    assert not _check_row(row), "\n".join(_check_row(row))


def test_glb_writer_never_crashes_on_bundled_scenes():
    bad = []
    for path in TESTDATA_SCENES:
        row = conformance.run_one(path, writers=[w for w in conformance.WRITERS if w[0] == "glb"])
        bad += [f"{path.name}: {x}" for x in _check_row(row, skip=()) if "internal" in x or ": write:" in x]
    assert not bad, "\n".join(b.splitlines()[0] for b in bad)


def test_matrix_classifies_known_cases(tmp_path):
    """Known answers for the cell kinds: a VRML97 scene is equal in every text writer, an
    X3D-only node is refused by BT / XMT-A with its name, and timed commands are a named
    loss in X3D XML."""
    wrl = tmp_path / "a.wrl"
    wrl.write_text("#VRML V2.0 utf8\nDEF T Transform { translation 1 2 3 children Shape { geometry Box {} } }\n")
    row = conformance.run_one(wrl)
    assert {c: x["outcome"] for c, x in row["cells"].items() if c != "glb"} == \
        {"bt": "equal", "wrl": "equal", "x3dv": "equal", "x3d": "equal", "xmt": "equal", "mp4": "equal"}
    x3d = tmp_path / "b.x3dv"
    x3d.write_text("#X3D V3.0 utf8\nPROFILE Full\nShape { geometry Disk2D { outerRadius 2 } }\n")
    row = conformance.run_one(x3d)
    for col in ("bt", "xmt"):
        assert row["cells"][col]["outcome"] == "refused"
        assert "Disk2D" in row["cells"][col]["reason"]
    bt = tmp_path / "c.bt"
    bt.write_text("DEF T Transform {}\nAT 500 { REPLACE T.translation BY 1 2 3 }\n")
    row = conformance.run_one(bt)
    assert row["cells"]["x3d"]["outcome"] == "warned"
    assert "timed BIFS command" in row["cells"]["x3d"]["reason"]
    assert row["cells"]["xmt"]["outcome"] == "equal"


def test_node_difference_names_the_field():
    a = pyafx.loads("Group { children [ Shape { geometry Sphere { radius 1 } } ] }", "bt")
    b = pyafx.loads("Group { children [ Shape { geometry Sphere { radius 2 } } ] }", "bt")
    assert conformance.scene_difference(a, b) == \
        "root[0]/Group.children[0]/Shape.geometry/Sphere.radius: 1.0 != 2.0"


# ----------------------------------------------------------------- corpora (optional)
def _corpus_rows(folder: Path, every: int = 1):
    runner = conformance.Runner(120)
    try:
        return [runner.run(f) for f in conformance.scene_files([folder], every)]
    finally:
        runner.close()


@pytest.mark.corpus
def test_gpac_testsuite_has_no_internal_error():
    if not CORPUS.is_dir():
        pytest.skip(f"GPAC testsuite not found at {CORPUS}")
    bad = {r["file"]: b for r in _corpus_rows(CORPUS) if (b := [x for x in _check_row(r) if "internal" in x
                                                                 or x.startswith("load")])}
    assert not bad, json.dumps(bad, indent=1)[:4000]


@pytest.mark.corpus
def test_titania_sample_has_no_internal_error():
    if not TITANIA.is_dir():
        pytest.skip(f"Titania corpus not found at {TITANIA}")
    bad = {r["file"]: b for r in _corpus_rows(TITANIA, every=8) if (b := [x for x in _check_row(r)
                                                                          if "internal" in x])}
    assert not bad, json.dumps(bad, indent=1)[:4000]


# ----------------------------------------------------------------- X3D XML details
def test_x3d_xml_script_fields_and_extern_protos_round_trip():
    s = pyafx.loads('''
EXTERNPROTO GEOMETRY_PROTO [ exposedField SFFloat size 1 exposedField SFNode obj NULL ] "od:20"
DEF G Group { children [
  DEF T Transform {}
  DEF P GEOMETRY_PROTO { size 2 obj Box {} }
  DEF SC Script {
    eventIn SFBool go
    field SFNode tr USE T
    field MFNode kids [ Shape {} ]
    field SFFloat f 2.5
    field SFNode up USE G
    url "javascript: function go(v) {}"
  }
] }''', "bt")
    for fmt in ("x3d", "xmt"):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            text = pyafx.dumps(s, fmt)
            again = pyafx.loads(text, fmt)
        assert "<GEOMETRY_PROTO" not in text and "ProtoInstance" in text
        assert '<field name="tr" type="SFNode"' in text
        assert conformance.scene_difference(s, again, graph_only=True) is None, fmt
        sc = again.find("SC")
        assert sc.get("tr") is again.find("T") and sc.get("up") is again.find("G")   # USE'd, ancestor too
        assert float(sc.get("f")) == 2.5 and sc.decl.fields["go"].access == "eventIn"


def test_x3d_xml_reads_titania_style_documents(tmp_path):
    """ExternProtoDeclare + ProtoInstance, a nested instance's <IS>, a MetadataSet that
    DEFs a node used later, and a gzip-compressed file."""
    import gzip

    doc = '''<X3D profile="Full" version="3.3"><Scene>
  <WorldInfo><MetadataSet containerField="metadata" name="m">
    <Viewpoint DEF="_1" containerField="value" position="0 0 3"/></MetadataSet></WorldInfo>
  <ExternProtoDeclare name="Thing" url='"Thing.x3d" "urn:x:Thing"'>
    <field accessType="inputOutput" type="SFFloat" name="size"/>
  </ExternProtoDeclare>
  <ProtoDeclare name="Outer"><ProtoInterface>
      <field accessType="inputOutput" type="SFVec3f" name="at" value="1 2 3"/>
      <field accessType="inputOnly" type="SFBool" name="set_bind"/></ProtoInterface>
    <ProtoBody>
      <ProtoDeclare name="Inner"><ProtoInterface>
        <field accessType="inputOutput" type="SFVec3f" name="p" value="0 0 0"/></ProtoInterface>
        <ProtoBody><Transform><IS><connect nodeField="translation" protoField="p"/></IS></Transform></ProtoBody>
      </ProtoDeclare>
      <ProtoInstance name="Inner"><IS><connect nodeField="p" protoField="at"/></IS></ProtoInstance>
      <Viewpoint><IS><connect nodeField="set_bind" protoField="set_bind"/></IS></Viewpoint>
    </ProtoBody></ProtoDeclare>
  <ProtoInstance name="Outer"/>
  <ProtoInstance DEF="TH" name="Thing"><fieldValue name="size" value="4"/></ProtoInstance>
  <Viewpoint USE="_1"/>
</Scene></X3D>'''
    f = tmp_path / "t.x3d"
    f.write_bytes(gzip.compress(doc.encode()))
    s = pyafx.load(f)
    assert any("EXTERNPROTO Thing" in w for w in s.warnings)
    assert s.roots[1].translation.tolist() == [1.0, 2.0, 3.0]      # through both IS levels
    assert s.find("TH").get("size") == 4.0
    assert s.roots[-1].decl.name == "Viewpoint" and s.roots[-1].position.tolist() == [0.0, 0.0, 3.0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        again = pyafx.loads(pyafx.dumps(s, "x3d"), "x3d")
    assert conformance.scene_difference(s, again) is None


@pytest.mark.skipif(not (TITANIA.is_dir()), reason="Titania corpus not beside the repository")
def test_titania_x3d_files_that_load_read_back_equal():
    """All 29 of Titania's .x3d files load (nodes and values pyafx does not know are kept
    as written, with a warning), and the ones written as .wrl / .x3dv / .x3d read back equal."""
    files = sorted(TITANIA.rglob("*.x3d"))
    assert len(files) == 29
    loaded = equal = 0
    for f in files:
        row = conformance.run_one(f, writers=[w for w in conformance.WRITERS if w[0] in EXACT])
        assert not row.get("internal"), row
        assert row["load"] == "ok", (f, row["load"])       # liberal reading: every one loads
        loaded += 1
        equal += not _check_row(row)
    assert loaded == 29
    # the rest differ where a value kept liberally meets a field another reader types
    # (docs/conformance.md lists them)
    assert equal >= 12


# ----------------------------------------------------------------- XMT-A commands
XMT_COMMANDS_BT = '''InitialObjectDescriptor { objectDescriptorID 1
 esdescr [ ES_Descriptor { es_id 1 decConfigDescr DecoderConfigDescriptor { streamType 3
   decSpecificInfo BIFSConfig { isCommandStream true pixelMetric false useNames true } } } ] }
OrderedGroup { children [ DEF B Background2D { backColor 1 1 1 } DEF S Shape { geometry Box {} }
  DEF C Conditional { buffer { REPLACE B.backColor BY 0 0 1 } } DEF L Group {} ] }
AT 1000 { UPDATE OD [ ObjectDescriptor { objectDescriptorID 10 URLstring "tex.png" } ] }
AT 2000 { REMOVE OD [10] }
AT 3000 { XDELETE S REPLACE B BY NULL
  GLOBALQP QuantizationParameter { position3DQuant TRUE position3DNbBits 6 } }
AT 4000 { DELETEPROTO ALL REPLACE SCENE BY NULL }
'''


def test_xmt_writes_every_bifs_command_kind():
    s = pyafx.loads(XMT_COMMANDS_BT, "bt")
    text = pyafx.dumps(s, "xmt")
    for spelling in ("<ObjectDescriptorUpdate>", '<ObjectDescriptorRemove objectDescriptorId="od10"/>',
                     'extended="deleteOrder"', '<Replace atNode="B">NULL</Replace>',
                     'extended="globalQuant"', 'extended="allProtos"', "<buffer>"):
        assert spelling in text
    again = pyafx.loads(text, "xmt")
    assert again == s
    assert [c.kind for b in again.commands for c in b.commands] == [
        "od_update", "od_remove", "delete_ex", "replace_node", "global_qp", "delete_proto", "replace_scene"]


def test_xmt_names_the_proto_commands_it_leaves_out():
    s = pyafx.loads("PROTO P [] { Group {} }\nGroup {}\nAT 10 { DELETEPROTO [P] }\n", "bt")
    with pytest.warns(UserWarning, match=r"PROTO command\(s\) \(DELETEPROTO\) not written"):
        pyafx.dumps(s, "xmt")


def test_x3d_xml_names_the_command_buffers_it_leaves_out():
    s = pyafx.loads("DEF B Background2D {}\nDEF C Conditional { buffer { REPLACE B.backColor BY 0 0 1 } }\n", "bt")
    with pytest.warns(UserWarning, match=r"BIFS command buffer\(s\) \(Conditional 'C'.buffer\)"):
        pyafx.dumps(s, "x3d")


def _mp4box():
    exe = os.environ.get("PYAFX_MP4BOX") or shutil.which("MP4Box")
    return exe if exe and Path(exe).is_file() and os.access(exe, os.X_OK) else None


@pytest.mark.skipif(_mp4box() is None, reason="MP4Box not found (set PYAFX_MP4BOX)")
def test_mp4box_encodes_the_xmt_of_every_command_kind(tmp_path):
    (tmp_path / "c.xmt").write_text(pyafx.dumps(pyafx.loads(XMT_COMMANDS_BT, "bt"), "xmt"))
    r = subprocess.run([_mp4box(), "-quiet", "-mp4", "c.xmt"], cwd=tmp_path, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[-2000:]


# ----------------------------------------------------------------- BT PROTO bodies
def test_bt_brackets_mfnode_values_in_proto_bodies():
    from pyafx.formats.vrml_write import bracket_mfnodes

    s = pyafx.loads("#X3D V3.0 utf8\nPROFILE Full\nPROTO T [ initializeOnly MFString s \"\" ] {\n"
                    " Transform { children Shape { geometry Text { string IS s } } }\n}\nT { s \"a\" }\n",
                    "x3dv")
    text = pyafx.dumps(s, "bt")
    assert "children [ Shape { geometry Text { string IS s } } ]" in text
    assert pyafx.loads(text, "bt") == pyafx.loads(pyafx.dumps(s, "bt"), "bt")
    # already bracketed, USE values, and nodes of other fields are left alone
    kept = "PROTO P [] { Group { children [ Shape {} ] } Shape { geometry Box {} } }"
    assert bracket_mfnodes(kept) == kept
    assert bracket_mfnodes("PROTO P [] { Group { children USE X } }") == "PROTO P [] { Group { children [ USE X ] } }"


@pytest.mark.skipif(_mp4box() is None, reason="MP4Box not found (set PYAFX_MP4BOX)")
@pytest.mark.parametrize("name", ["modes_and_sources", "modes_blend", "subtract_rgb_various_sources"])
def test_castle_multitexture_proto_scenes_pass_mp4box(name, tmp_path):
    src = TESTDATA / "x3d-multitexture"
    for p in src.iterdir():
        if p.is_file():
            shutil.copy(p, tmp_path / p.name)
        elif p.is_dir():
            shutil.copytree(p, tmp_path / p.name)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        pyafx.dump(pyafx.load(src / f"{name}.x3dv"), tmp_path / "out.bt", lossy=True)
    r = subprocess.run([_mp4box(), "-quiet", "-mp4", "out.bt"], cwd=tmp_path, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[-2000:]


# ----------------------------------------------------------------- named losses
def test_gltf_colour_target_leaving_0_1_is_warned_with_the_largest_clamp():
    """A colour delta of 0.6 on a base of 0.5 gives 1.1: VRML colours hold 0..1, so the
    target is clamped to 1, and the warning names the target and the 0.1 it lost."""
    pos = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32)
    col = np.full((3, 3), 0.5, np.float32)
    dcol = np.array([[0.6, 0, 0], [0, 0, 0], [0, 0, 0]], np.float32)
    blob = pos.tobytes() + col.tobytes() + dcol.tobytes()
    views = [{"buffer": 0, "byteOffset": 36 * i, "byteLength": 36} for i in range(3)]
    accs = [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
            {"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC3"},
            {"bufferView": 2, "componentType": 5126, "count": 3, "type": "VEC3"}]
    doc = {"asset": {"version": "2.0"}, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
           "meshes": [{"name": "M", "primitives": [{"attributes": {"POSITION": 0, "COLOR_0": 1},
                                                    "targets": [{"COLOR_0": 2}]}]}],
           "accessors": accs, "bufferViews": views,
           "buffers": [{"byteLength": len(blob),
                        "uri": "data:application/octet-stream;base64," + base64.b64encode(blob).decode()}]}
    with pytest.warns(UserWarning, match=r"targets\[0\]\.COLOR_0 \(MorphShape 'M' target 0.*clamped, by up to 0\.1"):
        s = pyafx.loads(json.dumps(doc).encode(), "gltf")
    target = s.roots[0].targetShapes[0].geometry.color.color
    assert target[0].tolist() == pytest.approx([1.0, 0.5, 0.5])


def test_in_range_colours_give_no_clamp_warning():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        pyafx.load(TESTDATA / "gltf-morph" / "SimpleMorph" / "glTF" / "SimpleMorph.gltf")
    assert not [w for w in caught if "clamped" in str(w.message)]


# ----------------------------------------------------------------- random scenes
from tests.formats.test_roundtrip_property import MPEG4_ROOTS, _node  # noqa: E402

#: The text writer / reader pairs a random MPEG-4 scene goes through.
PAIRS = ("bt", "wrl", "x3dv", "x3d", "xmt")


@settings(max_examples=25, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(st.data())
def test_random_scenes_through_every_writer_and_reader(data):
    from pyafx.scene.scene import Scene

    root = data.draw(_node(MPEG4_ROOTS, 0, True))
    scene = Scene(roots=[root])
    for fmt in PAIRS:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                text = pyafx.dumps(scene, fmt)
            except pyafx.PyafxError as e:      # a named refusal is allowed, never a crash
                assert str(e)
                continue
            again = pyafx.loads(text, fmt)
        diff = conformance.scene_difference(scene, again, graph_only=True)
        if diff is not None and fmt in ("bt", "xmt"):
            diff = conformance.scene_difference(conformance._mpeg4_form(scene), again, graph_only=True)
        assert diff is None, f"{fmt}: {diff}\n{text[:3000]}"
