"""The common VRML97 3D nodes the renderer draws, each against an independent expectation.

Expectations come from the VRML97 rules worked by hand (pixel positions from the
pinhole model, colours from the lighting / fog / gradient formulas), not from
pyafx's output.
"""

from __future__ import annotations

import numpy as np
import pytest

import pyafx
from pyafx.draw.camera import Camera
from pyafx.scene.node import Node
from pyafx.shapes.grids import elevation_grid_ifs, extrusion_ifs
from pyafx.shapes.tessellate import tessellate

HEAD = "#VRML V2.0 utf8\n"
NO_LIGHT = "NavigationInfo { headlight FALSE }\n"


def emissive(rgb: str) -> str:
    return f"Appearance {{ material Material {{ diffuseColor 0 0 0 emissiveColor {rgb} }} }}"


def render(text: str, size=(48, 48), camera="0 0 10 | 0 0 1 0 | 0.5", tmp_path=None, **kw):
    if tmp_path is not None:
        (tmp_path / "scene.wrl").write_text(HEAD + text)
        scene = pyafx.load(tmp_path / "scene.wrl")
    else:
        scene = pyafx.loads(HEAD + text)
    return np.asarray(pyafx.render(scene, size=size, camera=camera, background=(0, 0, 0, 1), **kw)), scene


# ---------------------------------------------------------------- grouping
@pytest.mark.parametrize("choice, expect", [(0, (1, 0, 0)), (1, (0, 1, 0)), (-1, (0, 0, 0)), (5, (0, 0, 0))])
def test_switch_draws_only_the_chosen_child(choice, expect):
    img, _ = render(NO_LIGHT + f"""Switch {{ whichChoice {choice} choice [
        Shape {{ appearance {emissive('1 0 0')} geometry Box {{ }} }}
        Shape {{ appearance {emissive('0 1 0')} geometry Box {{ }} }} ] }}""")
    assert img[24, 24, :3].tolist() == pytest.approx(expect)


@pytest.mark.parametrize("z, expect", [(5.0, (1, 0, 0)), (15.0, (0, 1, 0)), (30.0, (0, 0, 1))])
def test_lod_picks_the_level_by_viewer_distance(z, expect):
    # VRML97 §6.26: level i for range[i-1] <= d < range[i]; d from the viewer to center
    img, _ = render(NO_LIGHT + f"""LOD {{ range [10, 20] center 0 0 0 level [
        Shape {{ appearance {emissive('1 0 0')} geometry Sphere {{ }} }}
        Shape {{ appearance {emissive('0 1 0')} geometry Sphere {{ }} }}
        Shape {{ appearance {emissive('0 0 1')} geometry Sphere {{ }} }} ] }}""",
                    camera=f"0 0 {z} | 0 0 1 0 | 0.5")
    assert img[24, 24, :3].tolist() == pytest.approx(expect)


def test_billboard_turns_a_quad_towards_the_viewer():
    quad = f"""Shape {{ appearance {emissive('1 1 1')} geometry IndexedFaceSet {{ solid TRUE
        coord Coordinate {{ point [-1 -1 0, 1 -1 0, 1 1 0, -1 1 0] }} coordIndex [0 1 2 3 -1] }} }}"""
    cam = "10 0 0 | 0 1 0 1.5707963 | 0.5"          # on +X looking at the origin
    edge_on, _ = render(NO_LIGHT + quad, camera=cam)
    turned, _ = render(NO_LIGHT + f"Billboard {{ axisOfRotation 0 1 0 children [ {quad} ] }}", camera=cam)
    assert edge_on[..., :3].max() == 0                 # seen edge-on (and back-culled): nothing
    # facing the camera: a 2×2 square at distance 10 spans 2·f/10 pixels, f = 24/tan(0.25)
    f = 24 / np.tan(0.25)
    side = 2 * f / 10
    lit = turned[..., 0] > 0.5
    assert lit.sum() == pytest.approx(side * side, rel=0.15)
    assert lit[24, 24]


def test_collision_is_a_group_and_its_proxy_is_not_drawn():
    img, _ = render(NO_LIGHT + f"""Collision {{ proxy Shape {{ appearance {emissive('0 0 1')} geometry Box {{ size 9 9 9 }} }}
        children [ Shape {{ appearance {emissive('1 0 0')} geometry Box {{ }} }} ] }}""")
    assert img[24, 24, :3].tolist() == pytest.approx((1, 0, 0))
    assert img[2, 2, :3].tolist() == pytest.approx((0, 0, 0))


# ---------------------------------------------------------------- lights and viewpoints
def test_directional_light_lights_only_its_siblings():
    # a red light in the left group only; no headlight: the right sphere gets no light at all
    sphere = "Shape { appearance Appearance { material Material { diffuseColor 1 1 1 ambientIntensity 0 } } geometry Sphere { } }"
    img, _ = render(NO_LIGHT + f"""
        Transform {{ translation -1.5 0 0 children [ DirectionalLight {{ direction 0 0 -1 color 1 0 0 }} {sphere} ] }}
        Transform {{ translation 1.5 0 0 children [ {sphere} ] }}""", size=(96, 48), camera="0 0 10 | 0 0 1 0 | 0.7")
    f = 24 / np.tan(0.35)
    xl, xr = 48 - 1.5 * f / 10, 48 + 1.5 * f / 10
    left, right = img[24, int(xl)], img[24, int(xr)]
    # the sphere's centre faces the light: Lambert term 1 × diffuse 1 × red
    assert left[:3].tolist() == pytest.approx((1, 0, 0), abs=0.03)
    assert right[:3].tolist() == pytest.approx((0, 0, 0), abs=1e-6)
    assert right[3] == 1.0                             # drawn, just unlit


def test_a_root_directional_light_still_lights_everything():
    sphere = "Shape { appearance Appearance { material Material { diffuseColor 1 1 1 ambientIntensity 0 } } geometry Sphere { } }"
    img, _ = render(NO_LIGHT + f"""DirectionalLight {{ direction 0 0 -1 color 0 1 0 }}
        Transform {{ translation 0 0 0 children [ {sphere} ] }}""")
    assert img[24, 24, :3].tolist() == pytest.approx((0, 1, 0), abs=0.03)


def test_viewpoint_field_of_view_sets_the_projected_size():
    # a 2-unit box face at distance 10 - 1 = 9 spans 2·f/9 px with f = (48/2)/tan(fov/2)
    for fov in (0.4, 0.8):
        img, _ = render(NO_LIGHT + f"""Viewpoint {{ position 0 0 10 fieldOfView {fov} }}
            Shape {{ appearance {emissive('1 1 1')} geometry Box {{ }} }}""", camera=None)
        f = 24 / np.tan(fov / 2)
        width = (img[24, :, 0] > 0.5).sum()
        assert width == pytest.approx(2 * f / 9, abs=1.5)


def test_headlight_off_leaves_a_lit_material_black():
    shape = "Shape { appearance Appearance { material Material { } } geometry Sphere { } }"
    on, _ = render(shape)
    off, _ = render(NO_LIGHT + shape)
    assert on[24, 24, :3].max() > 0.5 and off[24, 24, :3].max() == 0


# ---------------------------------------------------------------- background and fog
def test_background_sky_gradient_follows_the_angle_table():
    # looking at the horizon: the centre column sees elevation e = atan((24 - y - 0.5) / f);
    # angle from the zenith a = pi/2 - e, colour = lerp(sky0, sky1, a / 1.5708) (VRML97 §6.5)
    scene = pyafx.loads(HEAD + "Background { skyColor [0 0 1, 1 1 1] skyAngle [1.5707963] }")
    img = np.asarray(pyafx.render(scene, size=(48, 48), camera="0 0 0 | 0 0 1 0 | 1.0"))
    f = 24 / np.tan(0.5)
    for y in (0, 10, 23):
        a = np.pi / 2 - np.arctan((24 - y - 0.5) / f)
        t = a / (np.pi / 2)
        assert img[y, 24, :3] == pytest.approx((t, t, 1.0), abs=2e-3)


def test_background_ground_covers_up_to_its_last_angle():
    scene = pyafx.loads(HEAD + "Background { skyColor [0 0 1] groundColor [1 0 0, 1 1 0] groundAngle [1.5707963] }")
    img = np.asarray(pyafx.render(scene, size=(48, 48), camera="0 0 0 | 1 0 0 -0.3 | 1.0"))   # looking down a little
    f = 24 / np.tan(0.5)
    for y in (30, 47):
        elevation = -0.3 + np.arctan((24 - y - 0.5) / f)      # below the horizon: negative
        from_nadir = np.pi / 2 + elevation
        t = from_nadir / (np.pi / 2)
        assert img[y, 24, :3] == pytest.approx((1, t, 0), abs=3e-3)
    assert img[0, 24, :3].tolist() == pytest.approx((0, 0, 1))       # above the horizon: sky


def test_background_panorama_faces(tmp_path):
    from PIL import Image

    colours = {"front": (255, 0, 0), "back": (0, 255, 0), "left": (0, 0, 255), "right": (255, 255, 0),
               "top": (255, 0, 255), "bottom": (0, 255, 255)}
    for name, c in colours.items():
        Image.new("RGB", (4, 4), c).save(tmp_path / f"{name}.png")
    urls = " ".join(f'{n}Url "{n}.png"' for n in colours)
    (tmp_path / "bg.wrl").write_text(HEAD + f"Background {{ skyColor [0 0 0] {urls} }}")
    scene = pyafx.load(tmp_path / "bg.wrl")
    looks = {"front": "0 1 0 0", "back": "0 1 0 3.14159265", "left": "0 1 0 1.5707963",
             "right": "0 1 0 -1.5707963", "top": "1 0 0 1.5707963", "bottom": "1 0 0 -1.5707963"}
    for name, rot in looks.items():
        img = np.asarray(pyafx.render(scene, size=(16, 16), camera=f"0 0 0 | {rot} | 0.5"))
        assert (img[8, 8, :3] * 255).round().tolist() == list(colours[name]), name


def test_background_panorama_images_are_upright_and_not_mirrored(tmp_path):
    from PIL import Image

    # left half red, right half green, top row blue: seen from inside, as a picture on a wall
    a = np.zeros((8, 8, 3), np.uint8)
    a[:, :4] = (255, 0, 0)
    a[:, 4:] = (0, 255, 0)
    a[:2] = (0, 0, 255)
    Image.fromarray(a).save(tmp_path / "p.png")
    for face, rot in {"front": "0 1 0 0", "right": "0 1 0 -1.5707963", "back": "0 1 0 3.14159265",
                      "left": "0 1 0 1.5707963"}.items():
        (tmp_path / "bg.wrl").write_text(HEAD + f'Background {{ skyColor [0 0 0] {face}Url "p.png" }}')
        img = np.asarray(pyafx.render(pyafx.load(tmp_path / "bg.wrl"), size=(32, 32),
                                      camera=f"0 0 0 | {rot} | 1.2"))
        assert img[16, 10, :3].tolist() == [1, 0, 0] and img[16, 22, :3].tolist() == [0, 1, 0], face
        assert img[1, 16, :3].tolist() == [0, 0, 1], face


@pytest.mark.parametrize("fog_type, factor", [("LINEAR", 0.5), ("EXPONENTIAL", np.exp(-1.0))])
def test_fog_blends_by_eye_distance(fog_type, factor):
    # a white emissive square at distance 5 (the box's front face), visibilityRange 10
    img, _ = render(NO_LIGHT + f"""Fog {{ color 0 0 1 visibilityRange 10 fogType "{fog_type}" }}
        Transform {{ translation 0 0 -1 children Shape {{ appearance {emissive('1 1 1')} geometry Box {{ size 4 4 2 }} }} }}""",
                    camera="0 0 5 | 0 0 1 0 | 0.3")
    # eye distance to the centre pixel's point: the face is at z = 0, 5 units away
    assert img[24, 24, :3] == pytest.approx((factor, factor, factor + (1 - factor)), abs=2e-3)


# ---------------------------------------------------------------- geometry
def test_elevation_grid_vertices_and_facing():
    heights = np.arange(12, dtype=float) * 0.1
    g = Node("ElevationGrid", xDimension=4, zDimension=3, xSpacing=0.5, zSpacing=2.0, height=heights)
    pts = elevation_grid_ifs(g).get("coord").get("point")
    for j in range(3):
        for i in range(4):
            assert pts[i + 4 * j].tolist() == pytest.approx([0.5 * i, heights[i + 4 * j], 2.0 * j])
    flat = tessellate(Node("ElevationGrid", xDimension=3, zDimension=3, height=[0] * 9))
    assert flat.n_triangles == 8
    p = flat.positions.reshape(-1, 3, 3)
    n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    assert (n[:, 1] > 0).all()                         # ccw TRUE: the +Y side is the front


def test_elevation_grid_per_quad_colours():
    colours = np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 0]], np.float32)
    g = Node("ElevationGrid", xDimension=3, zDimension=3, height=[0] * 9, colorPerVertex=False,
             color=Node("Color", color=colours))
    m = tessellate(g)
    p = m.positions.reshape(-1, 3, 3).mean(axis=1)
    for cen, col in zip(p, m.colors.reshape(-1, 3, 4)[:, 0, :3]):
        quad = int(cen[0] // 1) + 2 * int(cen[2] // 1)     # quad (i, j) covers x in [i, i+1), z in [j, j+1)
        assert col.tolist() == colours[quad].tolist()


def test_default_extrusion_is_a_closed_box_facing_out():
    m = tessellate(Node("Extrusion"))
    p = m.positions.reshape(-1, 3, 3).astype(np.float64)
    cross = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    area = 0.5 * np.linalg.norm(cross, axis=1).sum()
    assert area == pytest.approx(2 * (2 * 1) * 2 + 2 * (2 * 2))     # a 2 × 1 × 2 box
    outward = (p.mean(axis=1) - (0, 0.5, 0))
    assert (np.einsum("ij,ij->i", cross, outward) > 0).all()


def test_extrusion_cross_sections_are_perpendicular_to_a_bent_spine():
    t = np.linspace(0, 2 * np.pi, 17)
    circle = np.stack([np.cos(t), np.sin(t)], axis=1)
    spine = np.array([[0, 0, 0], [0, 1, 0], [1, 2, 0], [2, 2, 0]], float)
    f = extrusion_ifs(Node("Extrusion", crossSection=circle.ravel(), spine=spine.ravel(),
                           scale=[0.3, 0.3]))
    pts = f.get("coord").get("point").reshape(len(spine), len(circle), 3)
    for k in (1, 2):
        y = spine[k + 1] - spine[k - 1]
        y /= np.linalg.norm(y)
        off = pts[k] - spine[k]
        assert np.linalg.norm(off, axis=1) == pytest.approx(0.3, abs=1e-5)   # scaled circle
        assert off @ y == pytest.approx(0, abs=1e-5)                          # in the SCP


def test_text_layout_and_justification():
    from PIL import ImageFont

    from pyafx.shapes.text import PX_PER_EM, text_mesh

    font = ImageFont.load_default(size=PX_PER_EM)
    adv = font.getlength("Hello") / PX_PER_EM
    m = text_mesh(Node("Text", string=["Hello"], fontStyle=Node("FontStyle", size=2.0)))
    lo, hi = m.positions.min(axis=0), m.positions.max(axis=0)
    assert lo[0] == pytest.approx(0, abs=0.3) and hi[0] == pytest.approx(2 * adv, abs=0.3)
    # 'H' stands on the baseline y = 0 and reaches the cap height (~0.7 em)
    assert lo[1] == pytest.approx(0, abs=2 * 2 / PX_PER_EM)
    assert 0.6 * 2 < hi[1] < 2
    mid = text_mesh(Node("Text", string=["Hello"], fontStyle=Node("FontStyle", justify=["MIDDLE"])))
    assert (mid.positions[:, 0].min() + mid.positions[:, 0].max()) / 2 == pytest.approx(0, abs=0.08)
    two = text_mesh(Node("Text", string=["H", "H"], fontStyle=Node("FontStyle", spacing=1.5)))
    assert two.positions[:, 1].min() == pytest.approx(-1.5, abs=0.05)     # 2nd baseline 1.5 below
    stretched = text_mesh(Node("Text", string=["Hello"], length=[10.0]))
    assert stretched.positions[:, 0].max() == pytest.approx(10.0, abs=0.3)


def test_text_renders_lit_by_its_material():
    img, _ = render(NO_LIGHT + f"""Shape {{ appearance {emissive('1 1 0')}
        geometry Text {{ string "I" fontStyle FontStyle {{ size 4 justify ["MIDDLE", "MIDDLE"] }} }} }}""",
                    camera="0 0 10 | 0 0 1 0 | 0.8")
    assert (img[..., :3] == (1, 1, 0)).all(axis=-1).sum() > 20


# ---------------------------------------------------------------- Inline
def test_inline_draws_the_file_and_refuses_loops(tmp_path):
    (tmp_path / "box.wrl").write_text(HEAD + f"Shape {{ appearance {emissive('0 1 0')} geometry Box {{ }} }}")
    img, _ = render(NO_LIGHT + 'Inline { url "box.wrl" }', tmp_path=tmp_path)
    assert img[24, 24, :3].tolist() == pytest.approx((0, 1, 0))
    (tmp_path / "a.wrl").write_text(HEAD + 'Inline { url "b.wrl" }')
    (tmp_path / "b.wrl").write_text(HEAD + 'Inline { url "a.wrl" }')
    with pytest.raises(pyafx.base.errors.ResourceError, match="Inline loop: a.wrl -> b.wrl -> a.wrl"):
        render('Inline { url "a.wrl" }', tmp_path=tmp_path)


def test_inline_outside_the_folder_is_a_warning(tmp_path):
    sub = tmp_path / "scene"
    sub.mkdir()
    (tmp_path / "box.wrl").write_text(HEAD + "Shape { geometry Box { } }")
    img, scene = render(NO_LIGHT + 'Inline { url "../box.wrl" }', tmp_path=sub)
    assert img[..., :3].max() == 0
    assert any("outside the scene's folder" in w for w in scene.warnings)


def test_2d_layers_are_named_in_one_warning():
    _, scene = render("Layer2D { children [ Shape { geometry Rectangle { } } ] } "
                      "Layer2D { }")
    msgs = [w for w in scene.warnings if "Layer2D" in w]
    assert len(msgs) == 1 and "not drawn" in msgs[0]
