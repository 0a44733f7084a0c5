"""Pictures of the common VRML97 3D nodes for docs/rendering-nodes.md.

    python tools/common_nodes_gallery.py        # writes docs/images/common_nodes*.png
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import pyafx  # noqa: E402
from pyafx.media.images import save_image  # noqa: E402

SCENE = """#VRML V2.0 utf8
Background { skyColor [0.05 0.1 0.45, 0.45 0.65 0.95, 0.85 0.9 1] skyAngle [1.1, 1.6]
             groundColor [0.15 0.12 0.08, 0.35 0.3 0.22, 0.5 0.45 0.35] groundAngle [1.2, 1.57] }
Viewpoint { position 0 2.2 10 orientation 1 0 0 -0.16 fieldOfView 0.8 }
%(fog)s
DirectionalLight { direction -0.4 -0.8 -0.5 }
Transform { translation -4.2 -0.6 -1 children [
  Shape { appearance Appearance { material Material { diffuseColor 0.25 0.7 0.3 } }
    geometry ElevationGrid { xDimension 7 zDimension 7 xSpacing 0.4 zSpacing 0.4 creaseAngle 1.2
      height [0 0 0 0 0 0 0, 0 .2 .4 .5 .4 .2 0, 0 .4 .9 1.2 .9 .4 0, 0 .5 1.2 1.6 1.2 .5 0,
              0 .4 .9 1.2 .9 .4 0, 0 .2 .4 .5 .4 .2 0, 0 0 0 0 0 0 0] } } ] }
Transform { translation -0.9 -0.6 0 children [
  Shape { appearance Appearance { material Material { diffuseColor 0.95 0.55 0.15 } }
    geometry Extrusion { creaseAngle 1.2
      crossSection [1 0, .71 -.71, 0 -1, -.71 -.71, -1 0, -.71 .71, 0 1, .71 .71, 1 0]
      spine [0 0 0, 0 0.8 0, 0.3 1.6 0, 0.9 2.2 0] scale [0.5 0.5, 0.4 0.4, 0.3 0.3, 0.15 0.15] } } ] }
Transform { translation 1.6 0 0 children [
  Switch { whichChoice 1 choice [
    Shape { geometry Box { } }
    Shape { appearance Appearance { material Material { diffuseColor 0.3 0.35 1 shininess 0.6 specularColor 0.5 0.5 0.5 } }
            geometry Sphere { radius 0.7 } } ] } ] }
Transform { translation 3.6 0 0 children [
  Billboard { axisOfRotation 0 1 0 children [
    Shape { appearance Appearance { material Material { diffuseColor 0.9 0.2 0.3 } }
      geometry Text { string ["Bill", "board"] fontStyle FontStyle { size 0.6 justify ["MIDDLE", "MIDDLE"] } } } ] } ] }
Transform { translation 0 2.7 -1 children [
  Shape { appearance Appearance { material Material { diffuseColor 1 0.9 0.3 } }
    geometry Text { string "pyafx: VRML97 nodes" fontStyle FontStyle { size 0.55 justify "MIDDLE" } } } ] }
"""


def main() -> None:
    out = ROOT / "docs" / "images"
    out.mkdir(parents=True, exist_ok=True)
    clear = pyafx.loads(SCENE % {"fog": ""})
    foggy = pyafx.loads(SCENE % {"fog": 'Fog { color 0.8 0.85 0.9 visibilityRange 22 fogType "LINEAR" }'})
    a = np.asarray(pyafx.render(clear, size=(560, 360), supersample=2))
    b = np.asarray(pyafx.render(foggy, size=(560, 360), supersample=2))
    gap = np.ones((360, 8, 4), np.float32)
    save_image(out / "common_nodes.png", np.concatenate([a, gap, b], axis=1), vrml_order=False)
    print("wrote", out / "common_nodes.png")


if __name__ == "__main__":
    main()
