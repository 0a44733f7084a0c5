"""docs/dibr.md's claim: a SimpleTextureV2 without a normal map shows gaps at a
grazing view (camera-facing discs seen at an angle), the same samples with a normal
map do not.

The scene is generated here from the plane's equation: an orthographic 32² view of
the plane z = x·tan 60°, colour, 8-bit depth (AMD1-2) and a constant normal map.
Seen from 60° to the side, a disc facing +Z covers 2h·cos 60° = h across while the
samples appear 2h apart: about half of the plane is missing without normals (a
little less once the screen low-pass widens the discs).
"""

from __future__ import annotations

import numpy as np
from PIL import Image

import pyafx

N = 32
TILT = np.radians(60.0)
NEAR, FAR, CAM_Z = 5.0, 15.0, 10.0


def _write_scene(folder, with_normals: bool):
    x = ((np.arange(N) + 0.5) / N - 0.5) * 2.0            # orthographic, fieldOfView 2
    dist = CAM_Z - np.tile(x, (N, 1)) * np.tan(TILT)
    d = np.round(1 + (1 - (dist - NEAR) / (FAR - NEAR)) * 254).astype(np.uint8)
    Image.fromarray(d).save(folder / "depth.png")           # constant along rows: no flip needed
    Image.fromarray(np.full((N, N, 3), 200, np.uint8)).save(folder / "colour.png")
    n = np.array([-np.sin(TILT), 0.0, np.cos(TILT)])
    Image.fromarray(np.broadcast_to(np.round((n + 1) / 2 * 255).astype(np.uint8),
                                    (N, N, 3)).copy()).save(folder / "normal.png")
    normal = 'normal ImageTexture { url "normal.png" }' if with_normals else ""
    path = folder / f"plane_{with_normals}.bt"
    path.write_text(f"""Transform {{ children [ DepthImageV2 {{
  position 0 0 {CAM_Z} orthographic TRUE fieldOfView 2 2 nearPlane {NEAR} farPlane {FAR}
  diTexture SimpleTextureV2 {{ texture ImageTexture {{ url "colour.png" }}
                               depth ImageTexture {{ url "depth.png" }} {normal} }} }} ] }}""")
    return path


def _background_fraction(path) -> float:
    a = np.radians(-60.0)   # facing the plane, 60° away from the reference direction
    cam = f"{12 * np.sin(a):.4f} 0 {12 * np.cos(a):.4f} | 0 1 0 {a:.5f} | 0.06"
    img = np.asarray(pyafx.render(pyafx.load(path), size=(64, 64), camera=cam, background="transparent"))
    return float((img[..., 3] < 0.5).mean())   # the plane fills the whole view


def test_no_normal_map_leaves_gaps_at_a_grazing_view(tmp_path):
    assert _background_fraction(_write_scene(tmp_path, with_normals=False)) > 0.25


def test_normal_map_closes_them(tmp_path):
    assert _background_fraction(_write_scene(tmp_path, with_normals=True)) == 0.0
