"""Appearance → material and MultiTexture stages; texture loading and caching."""


import numpy as np
import pytest

import pyafx
from pyafx.shapes.appearance import ShapeContext, load_texture, resolve_appearance
from pyafx.draw.camera import Camera
from pyafx.shapes.drawables_from_nodes import shape_drawables
from pyafx.draw.framebuffer import Framebuffer
from pyafx.draw.mesh_draw import draw_mesh
from pyafx.draw.multitexture import SOURCE_FACTOR, decode_mode
from pyafx.drawables import LineSet
from pyafx.scene.node import Node

from ..conftest import TESTDATA

DATA = TESTDATA / "x3d-multitexture"


def scale(s):
    return Node("TextureTransform", scale=[s, s])


def px(rgb):
    return Node("PixelTexture", image=np.array([[rgb]], np.uint8))


def test_material_fields_and_unlit_without_material():
    m = resolve_appearance(Node("Appearance", material=Node(
        "Material", diffuseColor=[1, 0, 0], transparency=0.25, shininess=0.5)), ShapeContext()).material
    assert m.diffuse == (1.0, 0.0, 0.0) and m.transparency == 0.25 and m.shininess == 0.5
    assert resolve_appearance(Node("Appearance"), ShapeContext()).material is None


def test_image_texture_loaded_once_and_oriented(tmp_path):
    from PIL import Image
    img = np.zeros((2, 1, 3), np.uint8)
    img[0] = [255, 0, 0]                       # top row of the file: red
    Image.fromarray(img).save(tmp_path / "t.png")
    node = Node("ImageTexture", url=["t.png"])
    ctx = ShapeContext(base_dir=tmp_path)
    tex = load_texture(node, ctx)
    assert tex.sample([[0.5, 0.75]])[0, :3].tolist() == [1, 0, 0]   # upper texel centre: red
    assert load_texture(node, ctx) is tex                          # cached


def test_sixteen_bit_texture_is_float(tmp_path):
    from PIL import Image
    Image.fromarray(np.array([[0, 32768]], np.uint16)).save(tmp_path / "g16.png")
    tex = load_texture(Node("ImageTexture", url=["g16.png"]), ShapeContext(base_dir=tmp_path))
    assert tex.image[0, 1, 0] == pytest.approx(32768 / 65535, abs=1e-6)


def test_missing_or_outside_texture_warns_and_draws_untextured(tmp_path):
    ctx = ShapeContext(base_dir=tmp_path)
    with pytest.warns(UserWarning, match="nope.png"):
        r = resolve_appearance(Node("Appearance", texture=Node("ImageTexture", url=["nope.png"])), ctx)
    assert r.textures == [] and "nope.png" in ctx.warnings[0]
    with pytest.warns(UserWarning):
        r = resolve_appearance(Node("Appearance", texture=Node("MultiTexture", texture=[
            Node("ImageTexture", url=["../../etc/passwd"]), px([0, 255, 0])])), ctx)
    stages = r.textures[0].stages
    assert stages[0].texture is None and stages[1].texture is not None


def test_multitexture_stage_wiring_x3d_transform_rules():
    mt = Node("MultiTexture", texture=[px([255, 0, 0]), px([0, 255, 0]), px([0, 0, 255])],
              mode=[0, 4, (1 + 1) << 8 | 7], source=[0, 3], function=[0, 0, 1],
              color=[1, 1, 0], alpha=0.5)
    app = Node("Appearance", texture=mt,
               textureTransform=Node("MultiTextureTransform", textureTransform=[scale(2), scale(4)]))
    spec = resolve_appearance(app, ShapeContext(x3d=True)).textures[0]
    assert [decode_mode(s.mode) for s in spec.stages] == [(0, 0), (4, 4), (7, 1)]
    assert [s.source for s in spec.stages] == [0, SOURCE_FACTOR, 0]
    assert [s.function for s in spec.stages] == [0, 0, 1]
    assert spec.color == (1.0, 1.0, 0.0) and spec.alpha == 0.5
    assert spec.stages[0].transform[0, 0] == 2 and spec.stages[1].transform[0, 0] == 4
    assert spec.stages[2].transform is None                  # beyond the list: identity
    assert [s.texcoord_index for s in spec.stages] == [0, 1, 2]
    # X3D: a plain TextureTransform with a MultiTexture is ignored; MPEG-4: it serves every stage
    app2 = Node("Appearance", texture=mt, textureTransform=scale(2))
    assert all(s.transform is None for s in resolve_appearance(app2, ShapeContext(x3d=True)).textures[0].stages)
    assert all(s.transform[0, 0] == 2 for s in resolve_appearance(app2, ShapeContext()).textures[0].stages)


def test_multitexture_alpha_rules():
    opaque = Node("MultiTexture", texture=[px([255, 0, 0])])
    res = lambda app, **kw: resolve_appearance(app, ShapeContext(**kw)).textures[0].transparent  # noqa: E731
    assert res(Node("Appearance", texture=opaque)) is False                      # MPEG-4 default
    assert res(Node("Appearance", texture=opaque), x3d=True) is False            # AUTO, nothing transparent
    assert res(Node("Appearance", texture=opaque, alphaMode="BLEND"), x3d=True) is True
    assert res(Node("Appearance", texture=opaque, material=Node("Material", transparency=0.1)), x3d=True)
    assert res(Node("Appearance", texture=Node("MultiTexture", texture=[px([1, 2, 3])], transparent=True)))


def quad_shape(app, texcoord=None):
    geom = Node("IndexedFaceSet", coord=Node("Coordinate", point=[[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]),
                coordIndex=[0, 1, 2, 3], solid=False)
    if texcoord is not None:
        geom.set("texCoord", texcoord)
    return Node("Shape", appearance=app, geometry=geom)


def render_quad(shape, size=32):
    cam = Camera(position=(0.5, 0.5, 5), orthographic=True, ortho_size=1.0, width_px=size, height_px=size)
    fb = Framebuffer.create(size, size)
    for d in shape_drawables(shape, np.eye(4), ShapeContext(x3d=True)):
        draw_mesh(d, cam, fb)
    return fb.color


def test_per_stage_coordinates_reach_the_pixels():
    # stage 0: 2×1 texture black|white along s; stage 1 (ADD) samples a red/black split along t
    bw = Node("PixelTexture", image=np.array([[[0, 0, 0], [255, 255, 255]]], np.uint8), repeatS=False)
    rk = Node("PixelTexture", image=np.array([[[0, 0, 0]], [[255, 0, 0]]], np.uint8), repeatT=False)
    mt = Node("MultiTexture", texture=[bw, rk], mode=[1, 4])
    tc0 = Node("TextureCoordinate", point=[[0, 0], [1, 0], [1, 1], [0, 1]])
    tc1 = Node("TextureCoordinate", point=[[0, 1], [0, 1], [0, 0], [0, 0]])   # t flipped
    img = render_quad(quad_shape(Node("Appearance", texture=mt),
                                 Node("MultiTextureCoordinate", texCoord=[tc0, tc1])))
    # image top-left = s≈0, t≈1 on stage 0 (black); stage 1 there samples t≈0 (black)
    assert img[2, 2, :3].tolist() == pytest.approx([0, 0, 0], abs=0.02)
    # bottom-left: stage 0 black + stage 1 red
    assert img[29, 2, :3].tolist() == pytest.approx([1, 0, 0], abs=0.02)
    # top-right: white + black
    assert img[2, 29, :3].tolist() == pytest.approx([1, 1, 1], abs=0.02)


def test_single_texture_coordinate_serves_every_stage_and_transforms_apply():
    checker = Node("PixelTexture", image=np.array([[[0, 0, 0], [255, 255, 255]]], np.uint8))
    mt = Node("MultiTexture", texture=[checker, px([255, 255, 255])], mode=[1, 0])
    app = Node("Appearance", texture=mt,
               textureTransform=Node("MultiTextureTransform", textureTransform=[scale(2)]))
    img = render_quad(quad_shape(app, Node("TextureCoordinate", point=[[0, 0], [1, 0], [1, 1], [0, 1]])))
    row = img[16, :, 0]
    # scale 2 repeats the 2-texel pattern twice across the quad: dark, light, dark, light
    quarters = [row[q * 8 + 2:q * 8 + 6].mean() for q in range(4)]
    assert quarters[0] < 0.2 and quarters[1] > 0.8 and quarters[2] < 0.2 and quarters[3] > 0.8


def test_lines_take_the_emissive_colour():
    shape = Node("Shape", appearance=Node("Appearance", material=Node("Material", emissiveColor=[0, 1, 0])),
                 geometry=Node("IndexedLineSet", coord=Node("Coordinate", point=[[0, 0, 0], [1, 0, 0]]),
                               coordIndex=[0, 1]))
    (ls,) = shape_drawables(shape, None, ShapeContext())
    assert isinstance(ls, LineSet) and ls.colors[:, :3].tolist() == [[0, 1, 0], [0, 1, 0]]


def test_movie_texture_frame_at_time():
    pytest.importorskip("av")
    node = Node("MovieTexture", url=["data/test_video.avi"], loop=True)
    t0 = load_texture(node, ShapeContext(base_dir=DATA, time_s=0.0))
    t1 = load_texture(node, ShapeContext(base_dir=DATA, time_s=2.0))
    assert t0.image.shape == (256, 256, 4)
    assert np.abs(t0.image - t1.image).mean() > 0.01        # the movie moves
    t4 = load_texture(node, ShapeContext(base_dir=DATA, time_s=4.0 + 2.0))   # 4 s loop
    assert np.abs(t4.image - t1.image).mean() < 0.02


def test_castle_scene_resolves_every_texture():
    scene = pyafx.load(DATA / "transform_and_coordinates_faces.x3dv")
    from pyafx.pipeline.prepare import collect
    ctx = ShapeContext(base_dir=scene.base_dir, x3d=True)
    meshes = [d for s, m in collect(scene).shapes for d in shape_drawables(s, m, ctx)]
    assert len(meshes) == 5 and not ctx.warnings
    last = meshes[-1]
    assert len(last.texcoords) == 2 and last.textures[0].stages[1].transform is None
