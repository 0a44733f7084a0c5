"""BIFS writing (``pyafx convert x.bt x.mp4``): pyafx's MP4 files read back equal to their
source by pyafx's own decoder (runs everywhere) and, with MP4Box, pass ``MP4Box -info``
and decode with ``MP4Box -bt`` to the source again.

Sources: every bundled example and every scene of ``tests/data/bifs`` (MP4Box-made MP4
files and MP4Box's BT decodes of them) that pyafx reads.
"""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import pyafx
from pyafx.examples import EXAMPLES_DIR
from pyafx.formats import bifs, bifs_write
from pyafx.formats.bifs.bits import BitReader
from pyafx.formats.bifs.bitwriter import BitWriter, pack_run
from pyafx.reference.bits import pack_run as pack_run_plain
from pyafx.formats.bifs.encoder import EncodeError, efficient_float_bits
from pyafx.formats.bifs.tables import coding
from pyafx.scene.nodes import mpeg4_generated as gen
from pyafx.scene.fields import values_equal
from pyafx.scene.node import Node, nodes_equal, walk
from tests.conftest import TESTDATA
from tests.formats.test_mp4box import mp4box  # noqa: F401  (the fixture)

BIFS_DATA = TESTDATA / "bifs"
_SCENE_TYPES = (".bt", ".wrl", ".x3d", ".x3dv", ".gltf", ".glb", ".xmt", ".mp4")
SOURCES = (sorted(EXAMPLES_DIR.glob("*.bt")) + sorted(EXAMPLES_DIR.glob("*.mp4"))
           + sorted(EXAMPLES_DIR.glob("*.x3dv")) + sorted(EXAMPLES_DIR.glob("*.glb"))
           + sorted(BIFS_DATA.glob("*.mp4"))
           + [p for p in sorted(BIFS_DATA.glob("*.gpac.bt")) if p.name != "od_url.gpac.bt"]
           # the rest of tests/data: VRML97, VRML 1.0, X3D, glTF, GPAC's BT (not the broken inputs)
           + sorted(p for p in TESTDATA.rglob("*") if p.suffix in _SCENE_TYPES and p.is_file()
                    and not p.is_relative_to(BIFS_DATA) and not p.is_relative_to(TESTDATA / "bad")))
# (od_url.gpac.bt is MP4Box's broken dump of od_url.mp4, see GPAC_DUMP_BROKEN: no scene to read)


def _mpeg4_form(scene: pyafx.Scene) -> pyafx.Scene:
    """The scene as MPEG-4 takes it (X3D-only parts converted or dropped, as the BT writer
    does), read back as the readers give it: what an MP4 of it must decode to."""
    from pyafx.formats.mpeg4_export import prepare, restore
    return restore(prepare(scene, lossy=True)[0])


def _stem(p: Path) -> str:
    return p.name.split(".")[0]


def _qp_bits(p: Path) -> int | None:
    """The QuantizationParameter bits of the corpus's quantised scenes (``qp_8``, ``qp2d_4`` ...)."""
    m = re.fullmatch(r"qp(?:2d|local)?_(\d+)", _stem(p))
    return int(m.group(1)) if m else None


def _close(a: pyafx.Scene, b: pyafx.Scene, nbits: int, sphere: bool = True) -> bool:
    """Same graph with every float within two quantisation steps of a unit range
    (the corpus's normals and rotations; its other quantised values are on the grid).
    ``sphere=False``: normals and rotations (quantisation categories 9, 10) not compared."""
    tol = 2 * 2.0 / ((1 << (nbits - 1)) - 1) if nbits > 1 else 2.0
    na, nb = list(walk(a.roots)), list(walk(b.roots))
    if [n.type_name for n in na] != [n.type_name for n in nb]:
        return False
    for x, y in zip(na, nb):
        quant = {f.name: f.quant for f in coding(x.type_name).fields} if x.type_name in gen.NODES else {}
        for name, fd in x.decl.fields.items():
            if fd.is_event or fd.type.kind == "node" or (not sphere and quant.get(name) in (9, 10)):
                continue
            va, vb = x.get(name), y.get(name)
            if values_equal(fd.type, va, vb):
                continue
            if not (isinstance(va, np.ndarray) and va.dtype.kind == "f" and va.shape == np.shape(vb)
                    and np.allclose(va, vb, atol=tol)):
                return False
    return True


def _top_proto_names(text: str) -> list[str]:
    """The names of the PROTO / EXTERNPROTO declarations at the top of a BT text (brackets counted)."""
    out, depth = [], 0
    for m in re.finditer(r"[\[\]{}]|\b(?:EXTERN)?PROTO\s+(\w+)", text):
        t = m.group(0)
        if t in "[{":
            depth += 1
        elif t in "]}":
            depth -= 1
        elif depth == 0:
            out.append(m.group(1))
    return out


def _proto_names(scene: pyafx.Scene) -> pyafx.Scene:
    """INSERTPROTO commands by the names they declare (the BT reader keeps the text, the MP4
    reader the names)."""
    for b in scene.commands:
        for c in b.commands:
            if c.kind == "insert_proto" and isinstance(c.value, str):
                c.value = _top_proto_names(c.value)
    return scene


def test_top_proto_names():
    assert _top_proto_names("PROTO A [ field SFNode n NULL ] { Group { children [ PROTO B [] { Box {} } ] } }"
                            " EXTERNPROTO C [] \"x\"") == ["A", "C"]


def _same(src: Path, a: pyafx.Scene, b: pyafx.Scene) -> bool:
    a, b = _proto_names(a), _proto_names(b)
    if a == b:
        return True
    n = _qp_bits(src)
    return n is not None and src.name.endswith(".gpac.bt") and _close(a, b, n)


def _write(scene: pyafx.Scene, out: Path, **options) -> Path:
    bifs_write.dump(scene, out, **options)
    return out


def _id(p: Path) -> str:
    return str(p.relative_to(TESTDATA)) if p.is_relative_to(TESTDATA) else p.name


@pytest.mark.filterwarnings("ignore::UserWarning")
@pytest.mark.parametrize("src", SOURCES, ids=_id)
def test_written_mp4_reads_back_equal(src, tmp_path):
    scene = pyafx.load(src)
    out = tmp_path / f"{_stem(src)}.mp4"       # the muxInfo of decoded media names this file
    back = bifs.load(_write(scene, out, lossy=True))
    assert _same(src, back, _mpeg4_form(scene))


def test_quantised_values_re_encode_to_the_same_codes(tmp_path):
    # MP4Box's quantised files, decoded by pyafx and written again: the same bits
    # for the scene stream (pyafx's quantiser is the decoder's exact inverse on its grid).
    for n in (4, 8, 12, 16):
        src = BIFS_DATA / f"qp_{n}.mp4"
        scene = pyafx.load(src)
        first = bifs_write.dumps(scene)
        again = bifs_write.dumps(bifs.loads(first))
        assert first == again
        assert bifs.loads(first) == scene


def test_cli_convert_bt_to_mp4(tmp_path):
    from click.testing import CliRunner

    from pyafx.cli.main import main
    out = tmp_path / "ifs.mp4"
    r = CliRunner().invoke(main, ["convert", str(EXAMPLES_DIR / "ifs.bt"), str(out)])
    assert r.exit_code == 0, r.output
    assert bifs.load(out) == pyafx.load(EXAMPLES_DIR / "ifs.bt")


def test_names_coded_only_when_not_mp4box_numbering():
    named = pyafx.loads("Group { children [ DEF BOX Shape { geometry Box {} } ] }")
    numbered = pyafx.loads("Group { children [ DEF N0 Shape { geometry Box {} } ] }")
    assert bifs.loads(bifs_write.dumps(named)).roots[0].children[0].def_name == "BOX"
    assert bifs_write.plan_ids(numbered).use_names is False
    assert bifs.loads(bifs_write.dumps(numbered)).roots[0].children[0].def_name == "N0"
    # names off on request: the graph survives, the name becomes the id's
    assert bifs.loads(bifs_write.dumps(named, use_names=False)).roots[0].children[0].def_name == "N0"


def test_version_2_config_only_for_version_2_nodes():
    v1 = bifs.loads_mp4(bifs_write.dumps(pyafx.load(EXAMPLES_DIR / "ifs.bt")))
    v2 = bifs.loads_mp4(bifs_write.dumps(pyafx.load(EXAMPLES_DIR / "dibr_point_sphere.bt")))
    assert v1.streams[0].config.version == 1
    assert v2.streams[0].config.version == 2


def test_field_coding_picks_the_shorter_of_mask_and_list():
    # One field of Transform's many: a list (index + flags) beats a 1-bit-per-field mask;
    # every field set: the mask wins. Both decode to the same node.
    few = pyafx.loads("Transform { translation 1 2 3 }")
    many = pyafx.loads("Transform { translation 1 2 3 rotation 0 1 0 1 scale 2 2 2 "
                       "center 1 1 1 scaleOrientation 1 0 0 1 children [ Shape {} ] }")
    for s in (few, many):
        assert bifs.loads(bifs_write.dumps(s)) == s


# ------------------------------------------------------------------ bad input
def test_node_not_allowed_in_its_ndt():
    s = pyafx.Scene(roots=[Node("Group", children=[Node("Shape", geometry=Node("Material"))])])
    with pytest.raises(EncodeError, match=r"Group\.children\[0\]/Shape\.geometry: Material is not allowed "
                                          r"here: the field takes SFGeometryNode"):
        bifs_write.dumps(s)


def test_value_outside_the_quantiser_range():
    s = pyafx.loads("Group { children [ QuantizationParameter { position3DQuant TRUE position3DMin 0 0 0 "
                    "position3DMax 1 1 1 position3DNbBits 8 } Transform { translation 0.5 2 0 } ] }")
    with pytest.raises(EncodeError, match=r"Transform\.translation: value 2 is outside its quantiser's range "
                                          r"\[0, 1\] \(8 bits, category 1\)"):
        bifs_write.dumps(s)


def test_def_id_space_overflow():
    s = pyafx.loads("Group { children [ DEF N2147483647 Shape {} ] }")
    with pytest.raises(EncodeError, match="DEF id space overflow: node id 2147483647 needs 32 bits"):
        bifs_write.dumps(s)


def test_cli_error_is_one_line(tmp_path):
    from click.testing import CliRunner

    from pyafx.cli.main import main
    bad = tmp_path / "bad.bt"
    bad.write_text("Group { children [ Shape { geometry Material {} } ] }")
    r = CliRunner().invoke(main, ["convert", str(bad), str(tmp_path / "bad.mp4")])
    assert r.exit_code != 0
    assert "Material is not allowed here" in r.output and "Traceback" not in r.output
    assert not (tmp_path / "bad.mp4").exists()


# ---------------------------------------------------------------- bit writing
@pytest.mark.parametrize("width", [1, 3, 7, 8, 12, 16, 21, 32, 45])
def test_pack_run_matches_its_plain_twin(width):
    rng = np.random.default_rng(width)
    for lead_bits in (0, 3, 7):
        v = rng.integers(0, 1 << width, 257, dtype=np.uint64) if width < 64 else None
        lead = int(rng.integers(0, 1 << lead_bits)) if lead_bits else 0
        assert pack_run(v, width, lead, lead_bits) == pack_run_plain(v, width, lead, lead_bits)


def test_bit_writer_reads_back_with_the_bit_reader():
    rng = np.random.default_rng(1)
    w = BitWriter()
    expect = []
    for _ in range(300):
        if rng.random() < 0.2:
            width = int(rng.integers(1, 33))
            run = rng.integers(0, 1 << width, int(rng.integers(0, 40)), dtype=np.uint64)
            w.run(run, width)
            expect.append(("run", width, run))
        else:
            n = int(rng.integers(0, 40))
            v = int(rng.integers(0, 1 << n)) if n else 0
            w.write(v, n)
            expect.append(("one", n, v))
    r = BitReader(w.getvalue())
    for kind, n, v in expect:
        if kind == "run":
            assert r.run(len(v), n).tolist() == v.tolist()
        else:
            assert r.read(n) == v
    assert r.remaining < 8


@pytest.mark.parametrize("width", [8, 16, 32])
def test_short_byte_width_runs_match_the_plain_packer(width):
    # (runs of up to 256 bits in 8/16/32-bit values are written as one big-endian integer)
    rng = np.random.default_rng(width)
    for lead_bits in range(8):
        for n in range(1, 256 // width + 1):
            v = rng.integers(0, 1 << width, n, dtype=np.uint64)
            lead = int(rng.integers(0, 1 << lead_bits)) if lead_bits else 0
            w = BitWriter()
            w.write(lead, lead_bits)
            w.run(v, width)
            assert (w.getvalue(), w.pos) == pack_run_plain(v, width, lead, lead_bits)


def _todo_plain(node: Node) -> list:
    """The DEF fields a node writes, by the rule in words: every field its declaration and
    BIFS table share that is set, less NULL/empty node fields and values equal to their
    default (an MF value is written whenever it is not empty)."""
    from pyafx.scene.fields import values_equal
    out = []
    for i, f in enumerate(coding(node.type_name).def_fields):
        fd = node.decl.fields.get(f.name)
        if fd is None or f.name not in node.values:
            continue
        v = node.values[f.name]
        if f.is_node:
            if v is None or (f.multi and not len(v)):
                continue
        elif not (f.multi and len(v)) and values_equal(fd.type, v, fd.default):
            continue
        out.append((i, f.name))
    return out


def test_node_plans_pick_the_fields_the_plain_rule_picks():
    from pyafx.formats.bifs.encoder import _NodePlan
    checked = 0
    for src in SOURCES:
        if not src.is_relative_to(BIFS_DATA) and not src.is_relative_to(EXAMPLES_DIR):
            continue
        plans: dict = {}
        for node in walk(pyafx.load(src).roots):
            if node.type_name not in gen.NODES or gen.NODES[node.type_name] is None:
                continue
            plan = plans.setdefault(id(node.decl), _NodePlan(node.decl))
            assert [(i, f.name) for i, f, _ in plan.todo(node.values)] == _todo_plain(node), node.label()
            checked += 1
    assert checked > 1000


def test_efficient_floats_round_to_14_mantissa_bits():
    from pyafx.formats.bifs.decoder import BifsDecoder
    from pyafx.formats.bifs.descriptors import BifsConfig
    rng = np.random.default_rng(3)
    xs = np.concatenate([rng.normal(0, 100, 200), [0.0, 1.0, -2.5, 1e-30, 3e30]]).astype(np.float32)
    w = BitWriter()
    for x in xs:
        for val, n in efficient_float_bits(float(x)):
            w.write(val, n)
    dec = BifsDecoder(BifsConfig(), "test")
    dec.r = BitReader(w.getvalue())
    got = np.array([dec._efficient_float() for _ in xs], np.float32)
    # an independent rounding: the float32 word's mantissa rounded to its top 14 bits
    words = xs.view(np.uint32).astype(np.int64)
    frac = ((words & 0x7FFFFF) + (1 << 8)) >> 9 << 9
    want = ((words & ~0x7FFFFF) + frac).astype(np.uint32).view(np.float32)
    want = np.where(np.abs(xs) < 2.0 ** -126, 0, want)
    assert np.array_equal(got, want)


# ------------------------------------------------------------------- MP4Box
#: MP4Box's BT dump of its own file is not BT pyafx (or MP4Box) reads back: an OD update
#: at 0 ms before the SceneReplace loses its closing brace (GPAC's dumper).
GPAC_DUMP_BROKEN = {"od_url"}
#: What GPAC's decoder cannot read back at all (most XREPLACE forms: docs/bifs.md)
GPAC_CANNOT_DECODE = {"xreplace"}


@pytest.mark.filterwarnings("ignore::UserWarning")
@pytest.mark.parametrize("src", SOURCES, ids=_id)
def test_mp4box_reads_what_pyafx_writes(src, tmp_path, mp4box):  # noqa: F811
    scene = pyafx.load(src)
    out = _write(scene, tmp_path / f"{_stem(src)}.mp4", lossy=True)
    scene = _mpeg4_form(scene)
    info = subprocess.run([mp4box, "-info", out.name], cwd=tmp_path, capture_output=True, text=True)
    assert info.returncode == 0 and "rror" not in info.stdout + info.stderr, info.stdout + info.stderr
    if _stem(src) in GPAC_CANNOT_DECODE:
        return
    dec = tmp_path / "dec"
    dec.mkdir()
    shutil.copy(out, dec / out.name)
    r = subprocess.run([mp4box, "-bt", out.name], cwd=dec, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    if _stem(src) in GPAC_DUMP_BROKEN:
        return
    gpac = pyafx.load(dec / f"{_stem(src)}.bt")
    if _qp_bits(src) is not None:
        # MP4Box decodes normals and rotations its own way (tests/data/bifs/README.md)
        assert _close(gpac, scene, _qp_bits(src), sphere=False)
    else:
        assert _proto_names(gpac) == _proto_names(scene)


# -------------------------------------------------------------- quantisation
QUANT_EXAMPLES = ["ifs.bt", "morph_anim.bt", "dibr_point_sphere.bt", "multitexture_modes.bt",
                  "dibr_boxtexture_torus.bt"]


def _without_qp(roots: list) -> list:
    out = [r for r in roots if r.type_name != "QuantizationParameter"]
    for n in walk(out):
        for name, fd in n.decl.fields.items():
            if fd.type.kind == "node" and fd.type.multi and name in n.values:
                n.values[name] = [k for k in n.values[name] if k.type_name != "QuantizationParameter"]
    return out


def _quantised_values(roots) -> list[tuple[int, np.ndarray]]:
    """(category, values) of every set float field with a quantisation category, in graph order."""
    out = []
    for n in walk(roots):
        if n.type_name not in gen.NODES:
            continue
        for f in coding(n.type_name).def_fields:
            if f.quant and f.sf in ("SFFloat", "SFVec2f", "SFVec3f", "SFColor", "SFRotation") and f.name in n.values:
                out.append((f.quant, np.asarray(n.values[f.name], np.float64)))
    return out


@pytest.mark.parametrize("name", QUANT_EXAMPLES)
@pytest.mark.parametrize("max_error", [1e-3, 1e-4, 1e-5])
def test_auto_quantisation_holds_its_error_bound(name, max_error):
    src = pyafx.load(EXAMPLES_DIR / name)
    data = bifs_write.dumps(src, quantize="auto", max_error=max_error)
    back = bifs.loads(data)
    got = _quantised_values(_without_qp(back.roots))
    want = _quantised_values(src.roots)
    assert [c for c, _ in got] == [c for c, _ in want]
    # the bound's scale, worked out here from the source alone
    pos = [v.reshape(-1, 3) for c, v in want if c == 1]
    extent = (float(np.ptp(np.concatenate(pos), axis=0).max()) if pos else 0.0) or 1.0
    for (c, a), (_, b) in zip(want, got):
        if c == 10:
            from pyafx.formats.bifs.quantize import rotation_matrices
            err, scale = np.abs(rotation_matrices(a.reshape(-1, 4)) - rotation_matrices(b.reshape(-1, 4))).max(), 1.0
        elif c == 9:
            a = a.reshape(-1, 3)
            err, scale = np.abs(a / np.linalg.norm(a, axis=1, keepdims=True) - b.reshape(-1, 3)).max(), 1.0
        else:
            cat_vals = np.concatenate([v.ravel() for cc, v in want if cc == c])
            scale = extent if c in (1, 2, 11, 12) else 1.0 if c == 4 else max(np.ptp(cat_vals), np.abs(cat_vals).max())
            err = np.abs(a - b).max() if a.size else 0.0
        assert err <= max_error * scale * (1 + 1e-6), (c, err, max_error * scale)


@pytest.mark.parametrize("name", ["ifs.bt", "morph_anim.bt", "dibr_point_sphere.bt"])
def test_auto_quantised_files_are_smaller(name):
    src = pyafx.load(EXAMPLES_DIR / name)
    plain = len(bifs_write.dumps(src))
    assert all(len(bifs_write.dumps(src, quantize="auto", max_error=e)) < plain for e in (1e-3, 1e-4, 1e-5))


def test_none_keeps_the_scenes_own_quantisation_parameters():
    scene = pyafx.load(BIFS_DATA / "qp_8.mp4")
    back = bifs.loads(bifs_write.dumps(scene, quantize="none"))
    qps = [n for n in walk(back.roots) if n.type_name == "QuantizationParameter"]
    assert len(qps) == 1 and qps[0].get("position3DNbBits") == 8
    assert back == scene


def test_auto_quantised_files_pass_mp4box_and_beat_its_unquantised_size(tmp_path, mp4box):  # noqa: F811
    for name in ("ifs.bt", "morph_anim.bt", "dibr_point_sphere.bt"):
        src = EXAMPLES_DIR / name
        shutil.copy(src, tmp_path / name)
        subprocess.run([mp4box, "-mp4", name], cwd=tmp_path, capture_output=True, check=True)
        gpac_size = (tmp_path / f"{_stem(src)}.mp4").stat().st_size
        out = tmp_path / "q" / f"{_stem(src)}.mp4"
        out.parent.mkdir(exist_ok=True)
        bifs_write.dump(pyafx.load(src), out, quantize="auto", max_error=1e-5)
        info = subprocess.run([mp4box, "-info", out.name], cwd=out.parent, capture_output=True, text=True)
        assert info.returncode == 0 and "rror" not in info.stdout + info.stderr
        assert out.stat().st_size < gpac_size


# ---------------------------------------------------------------------- media
def test_embed_media_makes_the_images_tracks(tmp_path):
    src = EXAMPLES_DIR / "multitexture_modes.bt"
    scene = pyafx.load(src)
    out = tmp_path / "mt.mp4"
    bifs_write.dump(scene, out, embed_media=True)
    mp4 = bifs.loads_mp4(out.read_bytes(), str(out))
    images = [s for s in mp4.streams if s.object_type == 0x6D]
    assert len(images) == 2
    from pyafx.formats.mp4 import load_movie
    movie = load_movie(out)
    files = {(EXAMPLES_DIR / n).read_bytes() for n in ("mt_checker.png", "mt_gradient.png")}
    assert {movie.track(s.track_id).samples[0].data for s in images} == files
    urls = {u for n in walk(mp4.scene.roots) if n.type_name == "ImageTexture" for u in n.get("url")}
    assert urls and all(u.startswith("od:") for u in urls)


def test_muxinfo_video_is_remuxed_not_reencoded(tmp_path):
    import av
    clip = tmp_path / "clip.avi"
    with av.open(str(clip), "w") as c:
        st = c.add_stream("mpeg4", rate=10)
        st.width, st.height, st.pix_fmt = 32, 16, "yuv420p"
        packets = []
        for k in range(5):
            img = np.full((16, 32, 3), 40 * k, np.uint8)
            for p in st.encode(av.VideoFrame.from_ndarray(img, format="rgb24")):
                packets.append(bytes(p))
                c.mux(p)
        for p in st.encode():
            packets.append(bytes(p))
            c.mux(p)
    bt = tmp_path / "v.bt"
    bt.write_text('Group { children [ Shape { appearance Appearance { texture MovieTexture { url "od:5" } } '
                  'geometry Box {} } ] }\nRAP AT 0 { UPDATE OD [ ObjectDescriptor { objectDescriptorID 5 '
                  'esDescr [ ES_Descriptor { ES_ID 30 muxInfo MuxInfo { fileName "clip.avi" } } ] } ] }\n')
    out = tmp_path / "v.mp4"
    bifs_write.dump(pyafx.load(bt), out)
    from pyafx.formats.mp4 import load_movie
    t = load_movie(out).track(30)
    assert t is not None and t.handler == "vide"
    assert [s.data for s in t.samples] == packets      # the coded frames, byte for byte


def test_field_replacements_in_table_order_share_one_multiple_replace():
    from pyafx.formats.mp4 import loads_movie
    src = ("Group { children [ Shape { appearance Appearance { material DEF M Material {} } geometry Box {} } ] }\n"
           "AT 100 { REPLACE M.diffuseColor BY 1 0 0 REPLACE M.emissiveColor BY 0 1 0 "
           "REPLACE M.transparency BY 0.5 }\n"
           "AT 200 { REPLACE M.transparency BY 0.5 REPLACE M.emissiveColor BY 0 1 0 "
           "REPLACE M.diffuseColor BY 1 0 0 }\n")
    scene = pyafx.loads(src)
    data = bifs_write.dumps(scene)
    assert bifs.loads(data) == scene            # the same three commands, in their order
    _, in_order, reverse = (len(s.data) for s in loads_movie(data).tracks[0].samples)
    assert in_order < reverse                   # one MULTIPLEREPLACE against three REPLACEs


def test_media_outside_the_scene_folder_needs_allow_outside(tmp_path):
    shutil.copy(EXAMPLES_DIR / "mt_checker.png", tmp_path / "tex.png")
    (tmp_path / "s").mkdir()
    bt = tmp_path / "s" / "scene.bt"
    bt.write_text('Group { children [ Shape { appearance Appearance { texture ImageTexture { url "od:3" } } '
                  'geometry Box {} } ] }\nRAP AT 0 { UPDATE OD [ ObjectDescriptor { objectDescriptorID 3 '
                  'esDescr [ ES_Descriptor { ES_ID 9 muxInfo MuxInfo { fileName "../tex.png" } } ] } ] }\n')
    scene = pyafx.load(bt)
    refused = bifs.loads_mp4(bifs_write.dumps(scene))
    assert not [s for s in refused.streams if s.object_type == 0x6D]
    assert any("outside the scene's folder" in w for w in scene.warnings)
    allowed = bifs.loads_mp4(bifs_write.dumps(scene, allow_outside=True))
    assert [s.track_id for s in allowed.streams if s.object_type == 0x6D] == [9]


def test_routes_inside_command_buffers_stay_there():
    # (a ROUTE a Conditional's buffer replaces is no ROUTE of the scene: GPAC's testsuite
    # bifs-3D-viewpoint-bind has two)
    src = ("Group { children [ DEF T TouchSensor {} DEF A Conditional { buffer { REPLACE ROUTE R BY "
           "T.isActive TO B.activate } } DEF B Conditional { buffer { REPLACE ROUTE R BY T.isActive TO "
           "A.activate } } ] }\nDEF R ROUTE T.isActive TO A.activate\n")
    scene = pyafx.loads(src)
    back = bifs.loads(bifs_write.dumps(scene))
    assert len(back.routes) == 1 and back == scene


# --------------------------------------------------------- GPAC's testsuite
#: Why pyafx does not encode a testsuite scene (tools/bifs_write_report.py, docs/bifs.md).
NOT_ENCODED = ("is not an MPEG-4 node",)


@pytest.mark.corpus
def test_gpac_testsuite_sample_encodes_as_mp4box_does(tmp_path, mp4box):  # noqa: F811
    """Every 5th scene of GPAC's testsuite that MP4Box encodes: pyafx encodes it (or says
    which documented limit it meets), MP4Box -info takes pyafx's file, and GPAC's decodes
    of both files agree but for the OD commands' ES descriptors (docs/bifs.md)."""
    from tests.conftest import CORPUS
    from tools.bifs_write_report import _without_od

    folder = CORPUS / "bifs"
    if not folder.is_dir():
        pytest.skip(f"{folder} is not there (an optional corpus)")
    (tmp_path / "auxiliary_files").symlink_to(CORPUS / "auxiliary_files")
    agree, compared, failures = 0, 0, []
    for src in sorted(folder.glob("*.bt"))[::5]:
        name = src.stem
        d = tmp_path / name
        (d / "ours").mkdir(parents=True)
        shutil.copy(src, d / src.name)
        subprocess.run([mp4box, "-mp4", src.name], cwd=d, capture_output=True, timeout=120)
        if not (d / f"{name}.mp4").exists():
            continue                # MP4Box does not encode it either
        try:
            scene = pyafx.load(src)
        except pyafx.PyafxError:
            continue                # pyafx's BT reader refuses it (docs/bifs.md)
        out = d / "ours" / f"{name}.mp4"
        try:
            bifs_write.dump(scene, out, use_names=False, allow_outside=True)
        except EncodeError as e:
            if not any(k in str(e) for k in NOT_ENCODED):
                failures.append(f"{name}: {e}")
            continue
        info = subprocess.run([mp4box, "-info", out.name], cwd=out.parent, capture_output=True, text=True)
        if info.returncode or "rror" in info.stdout + info.stderr:
            failures.append(f"{name}: MP4Box -info: {info.stdout + info.stderr}")
            continue
        decodes = []
        for f in (d / f"{name}.mp4", out):
            dd = f.parent / "dec"
            dd.mkdir()
            shutil.copy(f, dd / f.name)
            subprocess.run([mp4box, "-bt", f.name], cwd=dd, capture_output=True, timeout=120)
            try:
                decodes.append(pyafx.load(dd / f"{name}.bt"))
            except pyafx.PyafxError:
                decodes.append(None)
        if decodes[0] is None:
            continue                # GPAC's dump of its own file is not readable BT
        compared += 1
        agree += decodes[1] is not None and _without_od(decodes[0]) == _without_od(decodes[1])
    assert failures == []
    assert compared and agree >= 0.9 * compared, f"GPAC's decodes agree for {agree} of {compared}"


# ------------------------------------------------------------------ PROTOs
_PROTO_SCENE = """PROTO Ring [ exposedField SFColor c 1 0 0 field SFFloat r 1 eventIn SFBool on ] {
  Transform { children [ Shape { appearance Appearance { material Material { diffuseColor IS c } }
                                  geometry Sphere { radius IS r } }
                          DEF TS TouchSensor { enabled IS on } ] } }
EXTERNPROTO Far [ exposedField SFFloat size 0 ] "od:20"
Group { children [
""" + "\n".join(f"  Ring {{ c 0 {i / 20:g} 1 r {i + 1} }}" for i in range(20)) + """
  DEF F Far { size 3 }
] }
"""


def test_proto_instances_are_coded_by_their_proto():
    scene = pyafx.loads(_PROTO_SCENE)
    data = bifs_write.dumps(scene)
    back = bifs.loads(data)
    assert back == scene
    rings = back.roots[0].children[:20]
    assert all(r.proto is not None and r.proto.name == "Ring" for r in rings)
    assert rings[7].children[0].geometry.radius == 8
    far = back.roots[0].children[20]
    assert far.decl.family == "externproto" and far.decl.name == "Far" and far.size == 3
    # Written expanded (the declarations dropped, the instances plain nodes) the file is larger.
    expanded = pyafx.loads(_PROTO_SCENE.replace("DEF F Far { size 3 }", ""))
    expanded.protos = []
    for r in expanded.roots[0].children:
        object.__setattr__(r, "proto", None)
    plain, coded = bifs_write.dumps(expanded, use_names=False), bifs_write.dumps(scene, use_names=False)
    assert len(plain) > len(coded) + 50, (len(plain), len(coded))


def test_proto_command_that_names_no_proto_is_an_error():
    scene = pyafx.loads("PROTO A [] { Group {} }\nGroup { children [ A {} ] }\nAT 10 { DELETEPROTO [B] }")
    with pytest.raises(EncodeError, match=r"AT 10|DELETEPROTO B: no PROTO of that name"):
        bifs_write.dumps(scene)


def test_mp4box_decodes_pyafx_protos(tmp_path, mp4box):  # noqa: F811
    scene = pyafx.loads(_PROTO_SCENE)
    out = _write(scene, tmp_path / "p.mp4")
    info = subprocess.run([mp4box, "-info", out.name], cwd=tmp_path, capture_output=True, text=True)
    assert info.returncode == 0 and "rror" not in info.stdout + info.stderr
    subprocess.run([mp4box, "-bt", out.name], cwd=tmp_path, capture_output=True, text=True, check=True)
    text = (tmp_path / "p.bt").read_text()
    assert "PROTO Ring [" in text and "EXTERNPROTO Far [" in text and text.count("Ring {") == 20
    gpac = pyafx.load(tmp_path / "p.bt")
    assert nodes_equal(gpac.roots[0], scene.roots[0])


def test_proto_body_command_buffer_names_the_body_nodes():
    src = ("PROTO P [ eventIn SFBool go ] { Group { children [\n"
           "  DEF T Transform { children [ Shape { geometry Box {} } ] }\n"
           "  DEF C Conditional { activate IS go buffer { REPLACE T.translation BY 1 2 3 } } ] } }\n"
           "Group { children [ P {} P {} ] }")
    scene = pyafx.loads(src)
    back = bifs.loads(bifs_write.dumps(scene))
    assert back == scene
    for inst in back.roots[0].children:       # each instance's buffer names its own Transform
        t, c = inst.children
        assert c.buffer[0].target is t and c.buffer[0].value.tolist() == [1, 2, 3]


def test_samples_of_one_size_need_no_size_table():
    # constant-bit-rate audio: stsz gives one sample_size and no table (as MP4Box writes it);
    # the reader gives every sample back, and a mixed track keeps its table
    import struct

    from pyafx.formats.mp4 import loads_movie
    from pyafx.formats.mp4_write import OutSample, OutTrack, dumps_movie, mp4s_entry
    same = OutTrack(1, "sdsm", 1000, mp4s_entry(b"\x03\x00"), [OutSample(bytes([i]) * 5, 10 * i) for i in range(4)])
    mixed = OutTrack(2, "sdsm", 1000, mp4s_entry(b"\x03\x00"), [OutSample(b"a", 0), OutSample(b"bcd", 10)])
    data = dumps_movie([same, mixed])
    at = [i for i in range(len(data)) if data[i:i + 4] == b"stsz"]
    assert len(at) == 2
    size, count = struct.unpack(">II", data[at[0] + 8:at[0] + 16])
    assert (size, count) == (5, 4) and struct.unpack(">I", data[at[0] - 4:at[0]])[0] == 20
    assert struct.unpack(">II", data[at[1] + 8:at[1] + 16]) == (0, 2)
    m = loads_movie(data)
    assert [s.data for s in m.tracks[0].samples] == [bytes([i]) * 5 for i in range(4)]
    assert [s.data for s in m.tracks[1].samples] == [b"a", b"bcd"]


def test_muxinfo_duration_imports_that_much_of_the_media(tmp_path):
    # MuxInfo { duration 130 } (ms): the samples that end by then, as MP4Box imports them
    from pyafx.formats.mp4 import loads_movie
    from pyafx.formats.mp4_write import OutSample, OutTrack, dumps_movie, mp4s_entry
    clip = OutTrack(1, "vide", 1000, mp4s_entry(b"\x03\x00"), [OutSample(bytes([i]) * 3, 40 * i) for i in range(10)],
                    media="vmhd")
    (tmp_path / "clip.mp4").write_bytes(dumps_movie([clip]))
    od = ('AT 0 { UPDATE OD [ ObjectDescriptor { objectDescriptorID 5 esDescr [ ES_Descriptor { ES_ID 7 '
          'muxInfo MuxInfo { fileName "clip.mp4" %s } } ] } ] }\n')
    for extra, want in (("duration 130", 3), ("", 10)):
        src = tmp_path / "s.bt"
        src.write_text("Shape { appearance Appearance { texture MovieTexture { url \"od:5\" } } geometry Box {} }\n"
                       + od % extra)
        m = loads_movie(bifs_write.dumps(pyafx.load(src)))
        vide = [t for t in m.tracks if t.handler == "vide"]
        assert len(vide) == 1 and [s.data for s in vide[0].samples] == [bytes([i]) * 3 for i in range(want)]
