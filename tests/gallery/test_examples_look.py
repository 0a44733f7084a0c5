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


def test_morph_blob_is_a_smooth_mesh_with_a_weight_track():
    from pyafx.cli.commands.gallery import MORPH_FPS
    from pyafx.pipeline.animation import animation_length_s
    from pyafx.scene.timeline import tracks

    s = pyafx.load(EXAMPLES / "morph_blob.glb")
    morph = next(n for n in s.nodes() if n.decl.name == "MorphShape")
    geo = morph.get("baseShape").get("geometry")
    assert len(geo.get("coord").get("point")) > 1000 and len(morph.get("targetShapes")) == 2
    (binding,) = tracks(s)
    assert binding.target is morph and binding.track.interpolation == "linear"
    assert animation_length_s(s) * MORPH_FPS >= 24                    # the gallery's frame count
    # smooth shading: the file's normals agree across the seam and follow the surface
    p, nrm = geo.get("coord").get("point"), geo.get("normal").get("vector")
    np.testing.assert_allclose(np.einsum("ij,ij->i", p, nrm), 1.0, atol=2e-3)   # unit sphere: n = p


def _colour_tables(gif: bytes) -> list[bytes]:
    """The colour tables of a GIF file (GIF89a block structure): the global one, if
    any, then each image's local one."""
    pos = 13
    tables = []
    if gif[10] & 0x80:                                   # global colour table
        size = 3 * 2 ** ((gif[10] & 7) + 1)
        tables.append(gif[pos:pos + size])
        pos += size

    def skip_sub_blocks(p):
        while gif[p]:
            p += gif[p] + 1
        return p + 1

    while gif[pos] != 0x3B:
        if gif[pos] == 0x21:                             # extension: label, sub-blocks
            pos = skip_sub_blocks(pos + 2)
        elif gif[pos] == 0x2C:                           # image descriptor
            packed = gif[pos + 9]
            pos += 10
            if packed & 0x80:
                size = 3 * 2 ** ((packed & 7) + 1)
                tables.append(gif[pos:pos + size])
                pos += size
            pos = skip_sub_blocks(pos + 1)               # LZW minimum code size, data
        else:
            raise AssertionError(f"unexpected GIF block 0x{gif[pos]:02x} at {pos}")
    return tables


def test_morph_gif_holds_every_frame_with_its_own_palette(tmp_path):
    from PIL import Image

    from pyafx.cli.commands.gallery import morph_gif

    out = tmp_path / "m.gif"
    n = morph_gif(out, size=(48, 48), fps=4, supersample=1)
    im = Image.open(out)
    assert im.n_frames == n == 12                                     # 3 s at 4 fps, all distinct
    areas = []
    for k in range(n):
        im.seek(k)
        areas.append(int((np.asarray(im.convert("L")) < 250).sum()))
    tables = _colour_tables(out.read_bytes())
    assert len(tables) == n and len(set(tables)) > n // 2             # per-frame palettes
    steps = np.abs(np.diff(areas)) / max(areas)
    assert steps.max() < 0.2 and np.ptp(areas) > 0.05 * max(areas)    # it moves, without jumps


def test_gif_frames_are_dithered_not_banded():
    # a smooth ramp through many more than 256 colours: after a 5×5 box blur (what the
    # eye does) the dithered GIF frame is within a level of the original; an
    # undithered 256-colour palette leaves steps of several levels
    from scipy.ndimage import uniform_filter

    from pyafx.media.gif import quantize_frame

    y, x = np.mgrid[0:96, 0:384]
    ramp = np.stack([x * 255 // 383, y * 255 // 95, 255 - x * 255 // 383], -1).astype(np.uint8)
    got = np.asarray(quantize_frame(ramp).convert("RGB"), np.float64)
    blur = lambda a: uniform_filter(a.astype(np.float64), (5, 5, 1))[4:-4, 4:-4]
    assert np.abs(blur(got) - blur(ramp)).mean() < 1.0
