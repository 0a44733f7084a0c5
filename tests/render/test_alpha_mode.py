"""X3D 4 Appearance.alphaMode / alphaCutoff in the mesh drawer.

Known answers: a quad textured with a 2×1 RGBA texture (alpha 0.25 | 0.75, clamped)
has texture alpha a(s) = 0.25 + (s − 0.25) for s in [0.25, 0.75] (bilinear), so with
cutoff 0.5 exactly the half s > 0.5 survives MASK; OPAQUE keeps the whole quad
opaque; AUTO blends. Castle's modes_and_sources screenshot hides the SUBTRACT quads
(alpha 1 − 1 = 0): rendering that scene with alphaMode MASK reproduces Castle.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

import pyafx
from pyafx.draw.camera import Camera
from pyafx.draw.mesh_draw import mesh_is_transparent

from ..conftest import require_data

W, H = 64, 32
BG = (0.0, 0.0, 1.0, 1.0)
CAM = Camera(position=(0.0, 0.0, 1.0), fov_rad=2 * np.arctan(1.0), width_px=W, height_px=H)


def scene(mode: str, cutoff: float = 0.5):
    # fov 90° on the shorter side: at distance 1 the image spans x in [-2, 2], y in [-1, 1]
    return pyafx.loads(
        "#X3D V4.0 utf8\nShape { appearance Appearance {\n"
        f' alphaMode "{mode}" alphaCutoff {cutoff}\n'
        " texture PixelTexture { image 2 1 4 0xFF000040 0x00FF00C0 repeatS FALSE repeatT FALSE\n"
        # bilinear asked for: a texture this small is magnified nearest by default (decisions.md)
        "  textureProperties TextureProperties { magnificationFilter \"AVG_PIXEL\" } } }\n"
        " geometry IndexedFaceSet { coord Coordinate { point [-2 -2 0, 2 -2 0, 2 2 0, -2 2 0] }\n"
        "  texCoord TextureCoordinate { point [0 0, 1 0, 1 1, 0 1] } coordIndex [0 1 2 3] } }\n")


def s_of_columns() -> np.ndarray:
    """Texture s at each pixel column's centre, from the camera (independent of the renderer)."""
    xs = np.arange(W) + 0.5
    # invert the projection for points on z = 0: x_world = (x_px − W/2) / focal × distance
    x_world = (xs - W / 2) / CAM.focal_px * 1.0
    return (x_world + 2) / 4


def render(mode, cutoff=0.5):
    return np.asarray(pyafx.render(scene(mode, cutoff), camera=CAM, background=BG))


@pytest.mark.parametrize("cutoff", [0.4, 0.5, 0.6])
def test_mask_keeps_fragments_at_or_above_the_cutoff_opaque(cutoff):
    img = render("MASK", cutoff)
    s = s_of_columns()
    alpha = np.clip(0.25 + (s - 0.25), 0.25, 0.75)       # bilinear between the texel centres
    kept = img[H // 2, :, 2] < 1.0                        # the background is pure blue
    sure = np.abs(alpha - cutoff) > 0.02                  # away from the edge of the cut
    assert np.array_equal(kept[sure], (alpha >= cutoff)[sure])
    assert np.all(img[..., 3] == 1.0)                     # opaque where kept, background elsewhere
    np.testing.assert_array_equal(img[H // 2, ~kept], np.broadcast_to(BG, (int((~kept).sum()), 4)))


def test_opaque_ignores_alpha_and_auto_blends():
    opaque, auto = render("OPAQUE"), render("AUTO")
    s = s_of_columns()
    left = np.flatnonzero(s < 0.2)[-1]                    # texel 0: red with alpha 0.25
    np.testing.assert_allclose(opaque[H // 2, left], [1, 0, 0, 1], atol=1e-3)
    # AUTO (texture alpha below 1): blended over the blue background
    np.testing.assert_allclose(auto[H // 2, left], [0.25, 0, 0.75, 1], atol=1e-2)


def test_mask_and_opaque_meshes_are_drawn_with_the_opaque_ones():
    from pyafx.shapes.drawables_from_nodes import ShapeContext, shape_drawables

    for mode, blended in (("MASK", False), ("OPAQUE", False), ("AUTO", True), ("BLEND", True)):
        shape = next(n for n in scene(mode).nodes() if n.type_name == "Shape")
        mesh = shape_drawables(shape, np.eye(4), ShapeContext(x3d=True))[0]
        assert mesh_is_transparent(mesh) is blended


ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def castle():
    spec = importlib.util.spec_from_file_location("castle_table", ROOT / "tools" / "castle_table.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules["castle_table"] = mod
    spec.loader.exec_module(mod)
    require_data(mod.DATA)
    return mod


@pytest.mark.filterwarnings("ignore::UserWarning")
def test_mask_reproduces_castles_hidden_subtract_quads(castle):
    results, _, _ = castle.compare_scene("modes_and_sources", alpha_mode="MASK")
    subtract = [r for r in results if (r.scene, r.quad) in castle.KNOWN_DISAGREEMENTS]
    assert len(subtract) == 3 and all("SUBTRACT" in r.mode for r in subtract)
    for r in subtract:
        assert r.difference <= castle.TOLERANCE        # the background shows, as in Castle's image
    assert all(r.verdict in ("agree", "agree + Castle ambient") for r in results)
