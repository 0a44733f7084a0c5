"""Media behind MPEG-4 object descriptors in text scenes: ``od:N`` and bare OD numbers
resolve through the scene's OD commands (``muxInfo fileName``), under the folder rule."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

import pyafx
from pyafx.scene.od import od_ref, od_table, resolve_od_url
from pyafx.scene.timeline import scene_at
from tests.conftest import require_corpus
from tests.formats.test_mp4box import mp4box  # noqa: F401  (the MP4Box fixture: skips without it)

SCENE = """
Group {{ children [
  Viewpoint {{ position 0 0 4 fieldOfView 0.6 }}
  Shape {{
    appearance Appearance {{
      material Material {{ diffuseColor 1 0 0 }}
      texture ImageTexture {{ url "{url}" }}
    }}
    geometry Box {{ size 2 2 2 }}
  }}
] }}
AT 0 {{
  UPDATE OD [
    ObjectDescriptor {{
      objectDescriptorID 5
      esDescr [ ES_Descriptor {{ ES_ID 10 muxInfo MuxInfo {{ fileName "{file}" }} }} ]
    }}
  ]
}}
"""


def _halves(path):
    """A 16×16 picture: left half green, right half blue (no red anywhere)."""
    a = np.zeros((16, 16, 3), np.uint8)
    a[:, :8, 1] = 255
    a[:, 8:, 2] = 255
    Image.fromarray(a).save(path)


def _dominant(px) -> int:
    return int(np.argmax(px[:3]))


@pytest.mark.parametrize("url", ["od:5", "5"])
def test_od_url_textures_the_box(tmp_path, url):
    _halves(tmp_path / "tex.png")
    path = tmp_path / "s.bt"
    path.write_text(SCENE.format(url=url, file="tex.png"))
    scene = pyafx.load(path)
    img = pyafx.render(scene, size=(64, 64))
    # the front face fills the centre: its left half shows green, its right half blue
    assert _dominant(img[32, 24]) == 1, img[32, 24]
    assert _dominant(img[32, 40]) == 2, img[32, 40]
    assert not any("network" in w for w in scene.warnings)
    # the loaded scene keeps its URL (written back as the file had it)
    tex = next(n for n in scene.nodes() if n.type_name == "ImageTexture")
    assert list(tex.get("url")) == [url]
    state = scene_at(scene, 0.0)
    tex2 = next(n for n in state.nodes() if n.type_name == "ImageTexture")
    assert list(tex2.get("url")) == ["tex.png"]


def test_od_file_outside_the_scene_folder_follows_the_folder_rule(tmp_path):
    (tmp_path / "media").mkdir()
    (tmp_path / "scenes").mkdir()
    _halves(tmp_path / "media" / "tex.png")
    path = tmp_path / "scenes" / "s.bt"
    path.write_text(SCENE.format(url="od:5", file="../media/tex.png"))
    scene = pyafx.load(path)
    with pytest.warns(UserWarning, match="points outside the scene's folder"):
        img = pyafx.render(scene, size=(64, 64))
    assert _dominant(img[32, 24]) == 0          # untextured: the red material
    img = pyafx.render(scene, size=(64, 64), allow_outside=tmp_path)
    assert _dominant(img[32, 24]) == 1


def test_od_with_no_file_warns_without_talking_of_the_network(tmp_path):
    path = tmp_path / "s.bt"
    path.write_text(SCENE.format(url="od:7", file="tex.png"))
    state = scene_at(pyafx.load(path), 0.0)
    assert any("object descriptor 7 no file" in w for w in state.warnings)
    with pytest.warns(UserWarning) as rec:
        pyafx.render(pyafx.load(path), size=(32, 32))
    text = " ".join(str(r.message) for r in rec)
    assert "object descriptor" in text and "network" not in text


def test_od_table_follows_the_commands_in_time():
    scene = pyafx.loads("""Group {}
AT 0 { UPDATE OD [ ObjectDescriptor { objectDescriptorID 3 URLstring "a.png" } ] }
AT 1000 { REMOVE OD [ 3 ] }
AT 2000 { UPDATE OD [ ObjectDescriptor { objectDescriptorID 3
  esDescr [ ES_Descriptor { ES_ID 4 muxInfo MuxInfo { fileName "b.png" } } ] } ] }
""", format="bt")
    assert od_table(scene, 0.5) == {3: ["a.png"]}
    assert od_table(scene, 1.5) == {}
    assert od_table(scene, 2.0) == {3: ["b.png"]}


def test_od_ref_forms():
    assert od_ref("od:12") == (12, "")
    assert od_ref("OD://12") == (12, "")
    assert od_ref("8#Begin") == (8, "#Begin")
    assert od_ref("12.png") is None and od_ref("http://x/1") is None
    assert resolve_od_url("od:1", {1: []}) is None      # media inside the stream: no file


def test_gpac_texturing_box_shows_its_logo():
    corpus = require_corpus()
    path = corpus / "bifs" / "bifs-3D-texturing-box.bt"
    if not path.is_file():
        pytest.skip(f"{path} not in this corpus")
    img = np.asarray(pyafx.render(pyafx.load(path), size=(100, 100), allow_outside=corpus,
                                  background=(0, 0, 0, 1)))   # not the scene's white
    rgb = img[..., :3]
    # the material is pure red: green ink can only come from GPAC's logo (white
    # background, black disc, red ring), and the logo's black disc shows too
    whiteish = (rgb.min(axis=2) > 0.6).sum()
    red = ((rgb[..., 0] > 0.5) & (rgb[..., 1] < 0.25)).sum()
    assert whiteish > 300, whiteish
    assert red > 50, red


def test_copy_media_lists_the_files_behind_object_descriptors(tmp_path):
    from pyafx.pipeline.copy_media import relative_media
    _halves(tmp_path / "tex.png")
    path = tmp_path / "s.bt"
    path.write_text(SCENE.format(url="od:5", file="tex.png"))
    assert [u for u, _ in relative_media(pyafx.load(path))] == ["tex.png"]


def test_background2d_fills_behind_a_3d_scene():
    scene = pyafx.loads("""Group { children [ Background2D { backColor 1 1 1 }
  Shape { geometry Box { } } ] }""", "bt")
    img = np.asarray(pyafx.render(scene, size=(32, 32)))
    assert img[1, 1].tolist() == [1, 1, 1, 1]


XMT = """<?xml version="1.0" encoding="UTF-8"?>
<XMT-A xmlns="urn:mpeg:mpeg4:xmta:schema:2002">
 <Header><InitialObjectDescriptor objectDescriptorID="od1" binaryID="1"/></Header>
 <Body>
  <Replace><Scene><Group><children>
   <Viewpoint position="0 0 4" fieldOfView="0.6"/>
   <Shape>
    <appearance><Appearance>
     <material><Material diffuseColor="1 0 0"/></material>
     <texture><ImageTexture url="&quot;od:7&quot;"/></texture>
    </Appearance></appearance>
    <geometry><Box size="2 2 2"/></geometry>
   </Shape>
  </children></Group></Scene></Replace>
  <ObjectDescriptorUpdate><OD>
   <ObjectDescriptor objectDescriptorID="od7" binaryID="7"><Descr><esDescr>
    <ES_Descriptor ES_ID="es3" binaryID="3"><StreamSource url="tex.png"><MP4MuxHints/></StreamSource></ES_Descriptor>
   </esDescr></Descr></ObjectDescriptor>
  </OD></ObjectDescriptorUpdate>
 </Body>
</XMT-A>
"""


def test_xmt_object_descriptor_update_and_stream_source(tmp_path):
    _halves(tmp_path / "tex.png")
    path = tmp_path / "s.xmt"
    path.write_text(XMT)
    scene = pyafx.load(path)
    assert od_table(scene) == {7: ["tex.png"]}
    img = pyafx.render(scene, size=(64, 64))
    assert _dominant(img[32, 24]) == 1 and _dominant(img[32, 40]) == 2
    # written as BT (muxInfo fileName) and as XMT (StreamSource), the table is the same
    for fmt in ("bt", "xmt"):
        again = pyafx.loads(pyafx.dumps(scene, fmt), fmt)
        assert od_table(again) == {7: ["tex.png"]}, fmt


def test_bt_with_od_commands_converts_to_xmt(tmp_path):
    path = tmp_path / "s.bt"
    path.write_text(SCENE.format(url="od:5", file="tex.png"))
    text = pyafx.dumps(pyafx.load(path), "xmt")
    assert '<StreamSource url="tex.png"/>' in text
    assert od_table(pyafx.loads(text, "xmt")) == {5: ["tex.png"]}


@pytest.mark.parametrize("fmt", ["bt", "xmt"])
def test_mp4box_imports_the_media_our_od_commands_name(mp4box, tmp_path, fmt):
    """GPAC reads the written OD commands the same way: MP4Box -mp4 imports the file
    that muxInfo fileName (BT) / StreamSource url (XMT) names as a track."""
    import subprocess

    exe = mp4box
    _halves(tmp_path / "tex.png")
    scene = pyafx.loads(XMT, "xmt")
    (tmp_path / f"s.{fmt}").write_text(pyafx.dumps(scene, fmt))
    subprocess.run([exe, "-mp4", f"s.{fmt}", "-out", "s.mp4"], cwd=tmp_path, check=True,
                   capture_output=True, timeout=120)
    info = subprocess.run([exe, "-info", "s.mp4"], cwd=tmp_path, capture_output=True, text=True,
                          timeout=60)
    assert "PNG Image - Visual Size 16 x 16" in info.stdout + info.stderr


def test_inline_behind_an_object_descriptor(tmp_path):
    (tmp_path / "part.wrl").write_text("#VRML V2.0 utf8\nShape { appearance Appearance { material "
                                       "Material { diffuseColor 0 0 0 emissiveColor 0 1 0 } } "
                                       "geometry Box { size 2 2 2 } }\n")
    (tmp_path / "s.bt").write_text(
        'Group { children [ Viewpoint { position 0 0 6 } Inline { url "od:3" } ] }\n'
        'AT 0 { UPDATE OD [ ObjectDescriptor { objectDescriptorID 3 esDescr [ ES_Descriptor { '
        'ES_ID 1 muxInfo MuxInfo { fileName "part.wrl" } } ] } ] }\n')
    img = np.asarray(pyafx.render(pyafx.load(tmp_path / "s.bt"), size=(32, 32)))
    assert img[16, 16, :3].tolist() == pytest.approx([0, 1, 0], abs=0.02)


def test_validate_checks_the_file_behind_the_object_descriptor(tmp_path):
    _halves(tmp_path / "tex.png")
    path = tmp_path / "s.bt"
    path.write_text(SCENE.format(url="od:5", file="tex.png"))
    report = pyafx.check(pyafx.load(path))
    assert report.ok and not any("ImageTexture" in w for w in report.warnings), report.warnings
    path.write_text(SCENE.format(url="od:5", file="missing.png"))
    report = pyafx.check(pyafx.load(path))
    assert any("'missing.png': no such file" in w for w in report.warnings), report.warnings


def test_gpac_texturing_scenes_load_every_texture():
    """Every texture of GPAC's texturing and image-texture scenes is found through the
    scene's object descriptors (the media sit in ../auxiliary_files: allowed with the
    corpus folder as the root)."""
    import warnings

    corpus = require_corpus()
    paths = sorted((corpus / "bifs").glob("bifs-*-texturing-*.bt")) + sorted(
        (corpus / "bifs").glob("bifs-media-imagetexture-*.bt"))
    if not paths:
        pytest.skip("no texturing scenes in this corpus")
    textured = 0
    for path in paths:
        scene = pyafx.load(path)
        if not any(n.type_name in ("ImageTexture", "MovieTexture") for n in scene.nodes()):
            continue
        textured += 1
        with warnings.catch_warnings(record=True) as rec:
            warnings.simplefilter("always")
            pyafx.render(scene, size=(48, 48), allow_outside=corpus)
        lost = [str(w.message) for w in rec if "cannot load any URL" in str(w.message)]
        assert not lost, (path.name, lost)
    assert textured >= 10
