"""Build the BIFS test corpus in ``tests/data/bifs/`` with GPAC's MP4Box.

For every BT source in ``tests/data/bifs/src/`` (hand-written scenes, the
QuantizationParameter scenes this script writes, and copies of the bundled examples
and the gpac-bt sources) it runs, in a scratch folder::

    MP4Box -mp4 NAME.bt            ->  tests/data/bifs/NAME.mp4
    MP4Box -bt NAME.mp4            ->  tests/data/bifs/NAME.gpac.bt   (GPAC's decode)

``defs.bt`` is also encoded with ``-def`` (DEF names in the stream, useNames on) as
``defs_names.mp4``, and ``proto.bt`` only so. Files ``src/NAME_*.png|jpg`` are the
media ``NAME.bt`` imports into its MP4. MP4Box is found through ``PYAFX_MP4BOX`` or PATH (or pass
``--mp4box``). The suite reads the committed results and never needs MP4Box.

Usage: ``python tools/make_bifs_corpus.py [--mp4box PATH]``
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))   # this checkout's pyafx, not an installed one
OUT = ROOT / "tests" / "data" / "bifs"
SRC = OUT / "src"
#: QP bit counts written: small, byte, 12 and 16 bits (wide enough to be near-lossless).
QP_BITS = (4, 8, 12, 16)
#: How many sampled scenes (seeds 0..SAMPLED-1).
SAMPLED = 20

IOD = (SRC / "commands.bt").read_text().split("\n\n", 1)[0] + "\n\n"


def qp_scene(nbits: int, local: bool = False) -> str:
    """A scene with one field in every quantisation category pyafx's nodes have
    (1-11, 13, 14) under a QuantizationParameter of ``nbits`` bits."""
    qp = f"""QuantizationParameter {{
      isLocal {'TRUE' if local else 'FALSE'}
      position3DQuant TRUE position3DMin -10 -10 -10 position3DMax 10 10 10 position3DNbBits {nbits}
      position2DQuant TRUE position2DMin -5 -5 position2DMax 5 5 position2DNbBits {nbits}
      drawOrderQuant TRUE drawOrderMin 0 drawOrderMax 100 drawOrderNbBits {nbits}
      colorQuant TRUE colorNbBits {nbits}
      textureCoordinateQuant TRUE textureCoordinateNbBits {nbits}
      angleQuant TRUE angleNbBits {nbits}
      scaleQuant TRUE scaleMin 0 scaleMax 10 scaleNbBits {nbits}
      keyQuant TRUE keyNbBits {nbits}
      normalQuant TRUE normalNbBits {nbits}
      sizeQuant TRUE sizeMin 0 sizeMax 20 sizeNbBits {nbits}
    }}"""
    body = """Transform {
      translation 1.5 -2.25 3.3
      rotation 0 0.6 0.8 0.7
      scale 1 2 3.5
      children [
        Shape {
          appearance Appearance {
            material Material { diffuseColor 0.8 0.3 0.1 shininess 0.4 transparency 0.25 }
            texture ImageTexture { url "a.png" }
            textureTransform TextureTransform { center 0.5 0.25 rotation 0.3 scale 2 1 translation 0.1 -0.2 }
          }
          geometry IndexedFaceSet {
            coord Coordinate { point [0 0 0, 1 0 0, 1 1 0, 0 1 0, 0.3 -0.7 2.5] }
            color Color { color [1 0 0, 0 1 0, 0 0 1, 0.5 0.25 0.75] }
            normal Normal { vector [0 0 1, 0.6 0.8 0, 0 -1 0, 0.267 0.535 0.802] }
            texCoord TextureCoordinate { point [0 0, 1 0, 1 1, 0 1] }
            coordIndex [0 1 2 3 -1 0 2 4 -1]
            creaseAngle 0.5
          }
        }
        Shape { geometry Box { size 1.5 2.5 3.5 } }
        Shape { geometry Cylinder { height 4.25 radius 0.75 } }
      ]
    }
    OrderedGroup { order [1 5.5 30] children [ Shape { geometry Sphere { radius 1.25 } } ] }
    PositionInterpolator { key [0 0.25 1] keyValue [0 0 0, 1 2 3, -4 5 -6] }
    OrientationInterpolator { key [0 0.6 1] keyValue [0 1 0 0, 1 0 0 1.2, 0.267 0.535 0.802 2.5] }
    Viewpoint { fieldOfView 0.9 position 0 1 8 orientation 1 0 0 -0.2 }
    DirectionalLight { direction 0.3 -0.8 -0.52 intensity 0.7 }
    MorphShape { morphID 100 weights [0.25] baseShape Shape { geometry Box { } } }"""
    return IOD + "Group {\n  children [\n    " + qp + "\n    " + body + "\n  ]\n}\n"


#: Node types the sampled scenes draw from: every hand-declared MPEG-4 node pyafx has
#: (Text/FontStyle are ignored by pyafx, so left out).
SAMPLED_NODES = ("Group", "OrderedGroup", "Transform", "Viewpoint", "NavigationInfo", "Background",
                 "WorldInfo", "DirectionalLight", "PointLight", "SpotLight", "TimeSensor",
                 "ScalarInterpolator", "PositionInterpolator", "OrientationInterpolator",
                 "ColorInterpolator", "CoordinateInterpolator", "NormalInterpolator", "Shape",
                 "IndexedFaceSet", "IndexedLineSet", "PointSet", "Box", "Sphere", "Cylinder", "Cone",
                 "Coordinate", "Normal", "Color", "TextureCoordinate", "Appearance", "Material",
                 "ImageTexture", "PixelTexture", "MovieTexture", "TextureTransform", "MultiTexture",
                 "MorphShape", "DepthImageV2", "SimpleTextureV2", "PointTextureV2")


def sampled_scene(seed: int) -> str:
    """A random scene from the node tables: random nodes (by NDT), a random subset of
    each node's fields, random values of each field's type inside its declared range."""
    import random

    import numpy as np

    import pyafx
    from pyafx.scene.node import NODE_TYPES, Node
    from pyafx.scene.nodes import mpeg4_generated as gen

    rng = random.Random(seed)

    def number(fd, kind):
        lo, hi = (-100.0, 100.0)
        if fd.range is not None:
            lo, hi = max(fd.range.lo, -100.0), min(fd.range.hi, 100.0)
            if fd.range.lo_open:
                lo = lo + 1e-3
        if kind == "int":
            return rng.randint(int(np.ceil(lo)), int(np.floor(hi)))
        return float(np.float32(rng.uniform(lo, hi)))

    def value(fd, depth):
        ft = fd.type
        n = rng.randint(0, 5) if ft.multi else 1
        if ft.kind == "node":
            kids = [c for c in SAMPLED_NODES if fd.ndt is None or fd.ndt in NODE_TYPES[c].ndts]
            if depth > 3 or not kids:
                return None
            nodes = [make(rng.choice(kids), depth + 1) for _ in range(min(n, 3))]
            return nodes if ft.multi else nodes[0]
        if ft.kind == "string":
            words = ["a", "b c", "x.png", "WALK", "ANY", "t\u00e9st"]
            vals = [rng.choice(words) for _ in range(n)]
            return vals if ft.multi else vals[0]
        if ft.kind == "image":
            w, h, c = rng.randint(1, 3), rng.randint(1, 3), rng.randint(1, 4)
            return np.array([rng.randrange(256) for _ in range(w * h * c)], np.uint8).reshape(h, w, c)
        if ft.kind == "bool":
            vals = [rng.random() < 0.5 for _ in range(n)]
        elif ft.name.endswith("Rotation"):
            vals = []
            for _ in range(n):
                axis = np.array([rng.uniform(-1, 1) for _ in range(3)]) + 1e-3
                vals.append(list(axis / np.linalg.norm(axis)) + [rng.uniform(-3, 3)])
        else:
            vals = [[number(fd, ft.kind) for _ in range(ft.width)] for _ in range(n)]
            vals = [v[0] if ft.width == 1 else v for v in vals]
        return vals if ft.multi else vals[0]

    def make(name, depth):
        node = Node(name)
        bifs_fields = {f.name for f in gen.NODES[name].fields}
        for fd in NODE_TYPES[name].data_fields():
            if fd.name in bifs_fields and rng.random() < 0.5 and fd.enum is None:
                v = value(fd, depth)
                if v is not None:
                    node.set(fd.name, v)
        return node

    top = Node("Group", children=[make(rng.choice([n for n in SAMPLED_NODES
                                                    if "SF3DNode" in NODE_TYPES[n].ndts]), 1)
                                  for _ in range(6)])
    return pyafx.dumps(pyafx.Scene(roots=[top], format="bt"), "bt")


def qp2d_scene(nbits: int) -> str:
    """The 2D categories (2 position, 6 angle, 7 scale, 12 size, 13 Curve2D types, 14
    IndexedFaceSet2D indices) under a QuantizationParameter of ``nbits`` bits."""
    return IOD + f"""OrderedGroup {{
  children [
    QuantizationParameter {{
      position2DQuant TRUE position2DMin -5 -5 position2DMax 5 5 position2DNbBits {nbits}
      angleQuant TRUE angleNbBits {nbits}
      scaleQuant TRUE scaleMin 0 scaleMax 10 scaleNbBits {nbits}
      sizeQuant TRUE sizeMin 0 sizeMax 20 sizeNbBits {nbits}
      colorQuant TRUE colorNbBits {nbits}
    }}
    Transform2D {{
      translation 1.25 -2.5
      rotationAngle 0.6
      scale 2 0.5
      children [
        Shape {{ appearance Appearance {{ material Material2D {{ emissiveColor 0.2 0.4 0.9 filled TRUE }} }}
                geometry Rectangle {{ size 3.5 1.25 }} }}
        Shape {{ geometry Circle {{ radius 2.75 }} }}
        Shape {{ geometry IndexedFaceSet2D {{
          coord Coordinate2D {{ point [0 0, 1 0, 1 1, 0 1, -2.5 3.75] }}
          coordIndex [0 1 2 3 -1 0 2 4 -1] }} }}
        Shape {{ geometry Curve2D {{ point Coordinate2D {{ point [0 0, 1 2, 3 -1] }} type [0 1 2] }} }}
      ]
    }}
  ]
}}
"""


def find_mp4box(arg: str | None) -> str:
    exe = arg or os.environ.get("PYAFX_MP4BOX") or shutil.which("MP4Box")
    if not exe:
        sys.exit("MP4Box not found: set PYAFX_MP4BOX or pass --mp4box")
    return exe


def run(exe: str, args: list[str], cwd: Path) -> None:
    r = subprocess.run([exe, *args], cwd=cwd, capture_output=True, text=True)
    if r.returncode:
        sys.exit(f"MP4Box {' '.join(args)} failed in {cwd}:\n{r.stderr[-2000:]}")


def encode(exe: str, src: Path, name: str, extra: list[str] = (), gpac_decode: bool = True) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        t = Path(tmp)
        shutil.copy(src, t / f"{name}.bt")
        for media in src.parent.glob(f"{src.stem}_*.*"):     # media files the scene imports
            if media.suffix != ".bt":
                shutil.copy(media, t / media.name)
        run(exe, ["-mp4", *extra, f"{name}.bt"], t)
        shutil.copy(t / f"{name}.mp4", OUT / f"{name}.mp4")
        if not gpac_decode:
            print(f"{name}.mp4  ({(OUT / f'{name}.mp4').stat().st_size} bytes, no GPAC decode)")
            return
        dec = t / "dec"
        dec.mkdir()
        shutil.copy(t / f"{name}.mp4", dec / f"{name}.mp4")
        run(exe, ["-bt", f"{name}.mp4"], dec)
        shutil.copy(dec / f"{name}.bt", OUT / f"{name}.gpac.bt")
    print(f"{name}.mp4  ({(OUT / f'{name}.mp4').stat().st_size} bytes)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mp4box")
    exe = find_mp4box(ap.parse_args().mp4box)
    for n in QP_BITS:
        (SRC / f"qp_{n}.bt").write_text(qp_scene(n))
        (SRC / f"qp2d_{n}.bt").write_text(qp2d_scene(n))
    # GPAC's own decoder refuses what its encoder makes of an isLocal QP ("Unknown
    # BIFS Node"): that file has no NAME.gpac.bt (see the README).
    (SRC / "qplocal_8.bt").write_text(qp_scene(8, local=True))
    for p in sorted((ROOT / "pyafx" / "examples").glob("*.bt")):
        shutil.copy(p, SRC / f"example_{p.name}")
    gpac_bt = ROOT.parent / "shared" / "testdata" / "gpac-bt"
    for p in sorted(gpac_bt.glob("*.bt")):
        if ".gpac-" not in p.name:
            shutil.copy(p, SRC / f"gpacbt_{p.name}")
    for seed in range(SAMPLED):
        (SRC / f"sampled_{seed}.bt").write_text(sampled_scene(seed))
    for src in sorted(SRC.glob("*.bt")):
        # PROTO names coded (-def): without them MP4Box's decode names every PROTO
        # "Proto0" and cannot be read back unambiguously (docs/bifs.md).
        extra = ["-def"] if src.stem == "proto" else []
        # (nor xreplace: GPAC's decoder reads most XREPLACE forms of its encoder wrong)
        encode(exe, src, src.stem, extra, gpac_decode=not src.stem.startswith(("qplocal", "xreplace")))
    encode(exe, SRC / "defs.bt", "defs_names", ["-def"])


if __name__ == "__main__":
    main()
