"""The bundled examples the gallery shows: framed, shaded, animated as described.

Expectations are geometric (a pinhole projection written here from the Viewpoint's
position and field of view, VRML97 §6.53) or measured on the rendered pixels.
"""

from __future__ import annotations

import numpy as np
import pytest

import pyafx

from pathlib import Path

EXAMPLES = Path(pyafx.__file__).parent / "examples"
SIZE = 512                         # pyafx render's default size (square)


@pytest.mark.parametrize("name", ["multitexture_modes.bt", "multitexture_modes_x3d.x3dv"])
def test_multitexture_modes_viewpoint_frames_every_quad(name):
    s = pyafx.load(EXAMPLES / name)
    vp = next(n for n in s.nodes() if n.decl.name == "Viewpoint")
    assert vp.get("orientation")[3] == 0                      # looks down −z
    eye, fov = np.asarray(vp.get("position"), float), float(vp.get("fieldOfView"))
    f_px = (SIZE / 2) / np.tan(fov / 2)
    quads = [(np.asarray(t.get("translation"), float), t.get("children")[0]) for t in s.nodes()
             if t.decl.name == "Transform"]
    assert len(quads) == 6
    centres = []
    for tr, shape in quads:
        pts = np.asarray(shape.get("geometry").get("coord").get("point"), float) + tr
        rel = pts - eye
        col = SIZE / 2 + f_px * rel[:, 0] / -rel[:, 2]
        row = SIZE / 2 - f_px * rel[:, 1] / -rel[:, 2]
        assert (col > 8).all() and (col < SIZE - 8).all() and (row > 8).all() and (row < SIZE - 8).all(), \
            f"a quad at {tr} is (partly) outside the default {SIZE}² view"
        centres.append((int(row.mean()), int(col.mean())))
    img = np.asarray(pyafx.render(s, background=(1, 0, 1, 1)))
    assert img.shape[:2] == (SIZE, SIZE)
    for r, c in centres:                                      # each quad is drawn where projected
        assert not np.allclose(img[r, c, :3], [1, 0, 1], atol=0.02)


def test_pointtexture_sphere_is_centred_and_shaded():
    s = pyafx.load(EXAMPLES / "dibr_point_sphere.bt")
    img = np.asarray(pyafx.render(s, size=(128, 128), background=(0, 0, 0, 0)))
    cov = img[..., 3] > 0.5
    rows, cols = np.nonzero(cov)
    assert cov.sum() > 0.2 * 128 * 128
    assert abs(rows.mean() - 63.5) < 2 and abs(cols.mean() - 63.5) < 2      # centred
    lum = img[..., :3].mean(axis=2)
    dr, dc = rows - rows.mean(), cols - cols.mean()
    r = np.hypot(dr, dc)
    v = lum[rows, cols]
    # shaded like a lit ball: the middle is brighter than the rim, and the side
    # towards the light (upper left) brighter than the far side
    assert v[r < 0.3 * r.max()].mean() > v[r > 0.85 * r.max()].mean() + 0.05
    assert v[(dr < 0) & (dc < 0)].mean() > v[(dr > 0) & (dc > 0)].mean() + 0.05
