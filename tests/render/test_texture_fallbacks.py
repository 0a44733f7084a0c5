"""Issue 27: a MultiTexture with every texture missing draws the material; tiny
PixelTextures are drawn with nearest filtering unless their TextureProperties say otherwise."""

from __future__ import annotations

import numpy as np
import pytest

import pyafx
from pyafx.draw.camera import Camera

FRONT = Camera(position=(0, 0, 3), width_px=64, height_px=64, fov_rad=0.8)


@pytest.mark.parametrize("modes", ['"MODULATE"', '"MODULATE" "ADD"', '"SUBTRACT"', '"REPLACE" "ADDSIGNED"'])
def test_a_multitexture_with_every_texture_missing_draws_the_material_and_warns(tmp_path, modes):
    n = modes.count('"')
    stages = " ".join(f'ImageTexture {{ url "missing{i}.png" }}' for i in range(n // 2))
    head = "#VRML V2.0 utf8\nShape { appearance Appearance { material Material { diffuseColor 1 0.5 0 } "
    (tmp_path / "mt.wrl").write_text(head + f"texture MultiTexture {{ texture [ {stages} ] mode [ {modes} ] }} }} "
                                     "geometry Box { } }\n")
    (tmp_path / "plain.wrl").write_text(head + "} geometry Box { } }\n")
    with pytest.warns(UserWarning) as caught:
        img = pyafx.render(pyafx.load(tmp_path / "mt.wrl"), camera=FRONT)
    plain = pyafx.render(pyafx.load(tmp_path / "plain.wrl"), camera=FRONT)
    np.testing.assert_array_equal(img, plain)
    assert img[32, 32, 0] > 0.5 and img[32, 32, 2] < 0.05            # the orange material, lit
    assert any("MultiTexture: none of its" in str(w.message) for w in caught)


def _checker_scene(head: str, props: str = "") -> str:
    return (head + "Shape { appearance Appearance { texture PixelTexture { image 2 2 1 0xff 0x00 0x00 0xff "
            f"{props} }} }} geometry IndexedFaceSet {{ coord Coordinate {{ point [-1 -1 0, 1 -1 0, 1 1 0, -1 1 0] }} "
            "coordIndex [0 1 2 3 -1] texCoord TextureCoordinate { point [0 0, 1 0, 1 1, 0 1] } } }\n")


def _grey_share(img) -> float:
    """Share of the quad's pixels that are neither black nor white (the blur)."""
    v = img[8:56, 8:56, 0]
    return float(((v > 0.1) & (v < 0.9)).mean())


def test_a_2x2_pixel_texture_without_properties_is_sharp():
    img = pyafx.render(pyafx.loads(_checker_scene("#VRML V2.0 utf8\n")), camera=FRONT)
    # the four texels fill the four quadrants: white at bottom-left (row 0 = t = 0) and top-right
    assert img[50, 14, 0] > 0.95 and img[14, 50, 0] > 0.95 and img[14, 14, 0] < 0.05 and img[50, 50, 0] < 0.05
    assert _grey_share(img) < 0.08           # only a pixel-wide seam at each texel edge (bilinear: ~0.9)


@pytest.mark.parametrize("filt, blurred", [("AVG_PIXEL", True), ("NICEST", True), ("NEAREST_PIXEL", False),
                                           ("FASTEST", False)])
def test_texture_properties_choose_the_magnification_filter(filt, blurred):
    props = f'textureProperties TextureProperties {{ magnificationFilter "{filt}" }}'
    img = pyafx.render(pyafx.loads(_checker_scene("#X3D V3.2 utf8\nPROFILE Full\n", props)), camera=FRONT)
    assert (_grey_share(img) > 0.5) == blurred
