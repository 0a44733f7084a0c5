"""The fused fragment shader against its slow twin, the staged path (issue 25).

``shade_fragments`` sends lit meshes with at most one VRML97 texture through one
numba pass per fragment; ``shade_fragments_staged`` does the same work as separate
passes (interpolation kernels, the texture kernel, numpy lighting). Every case the
fused shader takes — each light kind, vertex colours, each texture component count,
texture transforms, clamping, orthographic cameras, two-sided lighting, alpha modes —
must give the staged colours within float32 rounding (the staged lighting is float32
numpy, the fused shader float64; a specular exponent of 38 magnifies the difference).
"""

from __future__ import annotations

import numpy as np
import pytest

from pyafx.draw.camera import Camera
from pyafx.draw.fragment_shader import pack_lights
from pyafx.draw.framebuffer import Framebuffer
from pyafx.draw.mesh_draw import _fused_arguments, draw_mesh, shade_fragments, shade_fragments_staged
from pyafx.draw.raster import rasterize_triangles
from pyafx.draw.shading import DirectionalLight, PointLight, SpotLight, headlight
from pyafx.drawables import Material, TriangleMesh
from pyafx.drawables.multitexture_spec import MultiTextureSpec
from pyafx.drawables.texture import Texture, texture_transform_matrix

TOL = 2e-4      # colour units (1/255 = 3.9e-3)


def _sphere(nu=24, nv=12):
    U, V = np.meshgrid(np.linspace(0, 1, nu + 1, dtype=np.float32), np.linspace(0, 1, nv + 1, dtype=np.float32))
    th, ph = U * 2 * np.pi, V * np.pi
    P = np.stack([np.sin(ph) * np.sin(th), -np.cos(ph), np.sin(ph) * np.cos(th)], -1)
    UV = np.stack([U * 3, V * 2], -1)
    a, b = (slice(0, -1), slice(0, -1)), (slice(0, -1), slice(1, None))
    c, d = (slice(1, None), slice(1, None)), (slice(1, None), slice(0, -1))

    def corners(A):
        return np.stack([A[a], A[b], A[c], A[a], A[c], A[d]], 2).reshape(-1, A.shape[-1]).astype(np.float32)
    return corners(P), corners(P), corners(UV)


P, N, UV = _sphere()
RNG = np.random.default_rng(7)
LIGHTS = {
    "headlight+point": lambda cam: [headlight(cam), PointLight(location=(2, 2, 3), attenuation=(1, 0.1, 0.05))],
    "spot": lambda cam: [SpotLight(location=(0, 0, 3), direction=(0, 0, -1), beam_width=0.15,
                                   cut_off_angle=0.3, color=(1, 0.8, 0.6), ambient_intensity=0.3)],
    "point out of radius + directional off": lambda cam: [
        PointLight(location=(0, 5, 0), radius=1.0), DirectionalLight(on=False),
        DirectionalLight(direction=(1, -1, -1), intensity=0.7, ambient_intensity=0.5)],
}


def _texture(n_comp: int, repeat=True) -> Texture:
    img = RNG.integers(0, 256, (32, 24, n_comp), dtype=np.uint8)
    return Texture.from_array(img[..., 0] if n_comp == 1 else img, repeat, repeat)


def _fragments(mesh, cam):
    g = rasterize_triangles(mesh.positions, cam, cull_back=mesh.solid, derivatives=True)
    idx = np.flatnonzero(g.prim.ravel() >= 0)
    assert len(idx) > 500
    return (g.prim.ravel()[idx], g.bary.reshape(-1, 2)[idx], g.dbary.reshape(-1, 4)[idx])


def _compare(mesh, cam, lights, **kw):
    assert _fused_arguments(mesh, cam, lights, 0.0, 0.0) is not None   # the fused path is taken
    tri, bary, dbary = _fragments(mesh, cam)
    for d in (dbary, None):
        fast = shade_fragments(mesh, tri, bary, d, cam, lights, **kw)
        slow = shade_fragments_staged(mesh, tri, bary, d, cam, lights, **kw)
        np.testing.assert_allclose(fast, slow, atol=TOL)
    return fast


@pytest.mark.parametrize("lights", list(LIGHTS))
@pytest.mark.parametrize("n_comp", [0, 1, 2, 3, 4])
def test_fused_matches_staged_per_light_kind_and_texture(lights, n_comp):
    cam = Camera(position=(0.3, 0.2, 3.0), width_px=48, height_px=48)
    tex = [MultiTextureSpec.single(_texture(n_comp))] if n_comp else []
    mesh = TriangleMesh(P, N, texcoords=[UV], textures=tex,
                        material=Material(diffuse=(0.8, 0.6, 0.4), specular=(0.5, 0.4, 0.3),
                                          emissive=(0.05, 0, 0.1), shininess=0.3, transparency=0.2))
    rgba = _compare(mesh, cam, LIGHTS[lights](cam))
    assert rgba[:, :3].std() > 0.01        # lit, not a flat colour


def test_fused_matches_staged_with_colours_transform_clamp_ortho_two_sided():
    cols = RNG.uniform(0.2, 1, (len(P), 4)).astype(np.float32)
    tex = _texture(1, repeat=False)
    M = texture_transform_matrix(center=(0.5, 0.5), rotation_rad=0.4, scale=(1.7, 0.8), translation=(0.1, -0.2))
    spec = MultiTextureSpec.single(tex, transform=M)
    mesh = TriangleMesh(P, None, colors=cols, texcoords=[UV * 0.7 - 0.3], textures=[spec],
                        material=Material(specular=(0.6, 0.6, 0.6), shininess=0.1), solid=False)
    cam = Camera(position=(0, 0, 3), width_px=48, height_px=48)
    _compare(mesh, cam, LIGHTS["headlight+point"](cam), lod_bias=0.6)
    ortho = Camera(position=(0.5, 0, 3), width_px=48, height_px=48, orthographic=True)
    _compare(mesh, ortho, [headlight(ortho), PointLight(location=(-2, 1, 1))])


@pytest.mark.parametrize("mode", ["MASK", "OPAQUE"])
def test_fused_applies_alpha_mode(mode):
    mesh = TriangleMesh(P, N, texcoords=[UV], textures=[MultiTextureSpec.single(_texture(4))],
                        material=Material(), alpha_mode=mode, alpha_cutoff=0.5)
    cam = Camera(position=(0, 0, 3), width_px=48, height_px=48)
    rgba = _compare(mesh, cam, [headlight(cam)])
    assert set(np.unique(rgba[:, 3])) <= {0.0, 1.0}


def test_draw_mesh_image_matches_staged_image():
    """The whole frame: fused (G-buffer read in place) against staged shading + composite."""
    cam = Camera(position=(0, 0.5, 3), width_px=64, height_px=64)
    mesh = TriangleMesh(P, N, texcoords=[UV], textures=[MultiTextureSpec.single(_texture(3))],
                        material=Material(specular=(0.5, 0.5, 0.5), shininess=0.3))
    lights = LIGHTS["headlight+point"](cam)
    fast = Framebuffer.create(64, 64, background=(0, 0, 0.2, 1))
    n = draw_mesh(mesh, cam, fast, lights)
    slow = Framebuffer.create(64, 64, background=(0, 0, 0.2, 1))
    g = rasterize_triangles(mesh.positions, cam, slow.depth, cull_back=True, derivatives=True)
    idx = np.flatnonzero(g.prim.ravel() >= 0)
    rgba = shade_fragments_staged(mesh, g.prim.ravel()[idx], g.bary.reshape(-1, 2)[idx],
                                  g.dbary.reshape(-1, 4)[idx], cam, lights)
    slow.color.reshape(-1, 4)[idx] = rgba          # all opaque: composite overwrites
    slow.depth.reshape(-1)[idx] = g.depth.ravel()[idx]
    assert n == len(idx) > 1000
    np.testing.assert_allclose(fast.color, slow.color, atol=TOL)
    np.testing.assert_array_equal(fast.depth, slow.depth)


def test_staged_path_keeps_what_the_fused_shader_does_not_take():
    cam = Camera(position=(0, 0, 3), width_px=16, height_px=16)
    unlit = TriangleMesh(P, N)
    multi = TriangleMesh(P, N, texcoords=[UV], material=Material(),
                         textures=[MultiTextureSpec([MultiTextureSpec.single(_texture(3)).stages[0]] * 2)])
    no_coords = TriangleMesh(P, N, textures=[MultiTextureSpec.single(_texture(3))], material=Material())
    for mesh in (unlit, multi, no_coords):
        assert _fused_arguments(mesh, cam, [headlight(cam)], 0.0, 0.0) is None


def test_pack_lights_leaves_out_lights_that_are_off_and_clamps_the_beam():
    rows = pack_lights([DirectionalLight(on=False), SpotLight(beam_width=1.0, cut_off_angle=0.5)])
    assert rows.shape == (1, 18)
    assert rows[0, 16] == rows[0, 17] == 0.5
