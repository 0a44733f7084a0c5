"""MultiTexture stage combiner (docs/standard.md §3) and texture sampling."""

import numpy as np
import pytest

from pyafx.drawables import Material, TriangleMesh
from pyafx.base.errors import ValidationError
from pyafx.draw.camera import Camera
from pyafx.draw.framebuffer import Framebuffer
from pyafx.draw.mesh_draw import draw_mesh
from pyafx.draw.multitexture import (MODE, MODE_NAMES, MultiTextureSpec, TextureStage, as_spec,
                                       combine_stage, decode_mode, encode_mode, parse_function_string,
                                       parse_mode_string, parse_source_string, run_stages)
from pyafx.drawables.texture import (Texture, apply_texture_transform, build_mip_pyramid,
                                  texture_transform_matrix)

RNG = np.random.default_rng(42)
M = 200
A1 = RNG.uniform(0, 1, (M, 4)).astype(np.float32)
A2 = RNG.uniform(0, 1, (M, 4)).astype(np.float32)
PREV = RNG.uniform(0, 1, (M, 4)).astype(np.float32)
DA = RNG.uniform(0, 1, M).astype(np.float32)
FA = 0.3


def expected(code):
    """The docs/standard.md §3 table, written out again independently: (rgb (M,3), alpha (M,))."""
    c1, c2, a1, a2 = A1[:, :3], A2[:, :3], A1[:, 3], A2[:, 3]
    k1 = a1[:, None]
    if code == 0: return c1 * c2, a1 * a2
    if code == 1: return c1, a1
    if code == 2: return 2 * c1 * c2, 2 * a1 * a2
    if code == 3: return 4 * c1 * c2, 4 * a1 * a2
    if code == 4: return c1 + c2, a1 + a2
    if code == 5: return c1 + c2 - 0.5, a1 + a2 - 0.5
    if code == 6: return 2 * (c1 + c2 - 0.5), 2 * (a1 + a2 - 0.5)
    if code == 7: return c1 - c2, a1 - a2
    if code == 8: return c1 + (1 - c1) * c2, a1 + (1 - a1) * a2
    if code == 9: return c1 * DA[:, None] + c2 * (1 - DA[:, None]), a1 * DA + a2 * (1 - DA)
    if code == 10: return c1 * k1 + c2 * (1 - k1), a1 * a1 + a2 * (1 - a1)
    if code == 11: return c1 * FA + c2 * (1 - FA), a1 * FA + a2 * (1 - FA)
    if code == 12:
        pa = PREV[:, 3]
        return c1 * pa[:, None] + c2 * (1 - pa[:, None]), a1 * pa + a2 * (1 - pa)
    if code == 13: return c1 + k1 * c2, a1 * a2
    if code == 14: return c1 + (1 - k1) * c2, a1 * a2
    if code == 15: return (1 - c1) * c2 + k1, a1 * a2
    if code == 16: return PREV[:, :3], PREV[:, 3]
    if code == 17: return c1, a1
    if code == 18: return c2, a2
    if code == 19:
        d = ((2 * c1 - 1) * (2 * c2 - 1)).sum(1)
        return np.repeat(d[:, None], 3, 1), d
    raise AssertionError(code)


def run(mode, function=0):
    return combine_stage(A1, A2, mode, function, previous=PREV, diffuse_alpha=DA, factor_alpha=FA)


@pytest.mark.parametrize("code", range(20))
def test_every_mode_matches_the_spec_table(code):
    rgb, a = expected(code)
    out = run(code)
    np.testing.assert_allclose(out[:, :3], np.clip(rgb, 0, 1), atol=1e-6)
    np.testing.assert_allclose(out[:, 3], np.clip(a, 0, 1), atol=1e-6)
    assert MODE[MODE_NAMES[code]] == code


@pytest.mark.parametrize("rgb_code,alpha_code", [(7, 1), (0, 4), (19, 17), (13, 16), (16, 0)])
def test_separate_alpha_mode(rgb_code, alpha_code):
    v = encode_mode(rgb_code, alpha_code)
    assert v == (rgb_code | ((alpha_code + 1) << 8)) and decode_mode(v) == (rgb_code, alpha_code)
    out = run(v)
    np.testing.assert_allclose(out[:, :3], np.clip(expected(rgb_code)[0], 0, 1), atol=1e-6)
    np.testing.assert_allclose(out[:, 3], np.clip(expected(alpha_code)[1], 0, 1), atol=1e-6)


def test_functions():
    rgb, a = expected(0)
    np.testing.assert_allclose(run(0, 1)[:, :3], 1 - np.clip(rgb, 0, 1), atol=1e-6)
    np.testing.assert_allclose(run(0, 1)[:, 3], a, atol=1e-6)  # alpha kept
    np.testing.assert_allclose(run(0, 2)[:, :3], np.repeat(a[:, None], 3, 1), atol=1e-6)
    with pytest.raises(ValidationError):
        run(0, 3)


def test_mode_strings_and_codes():
    assert parse_mode_string("MODULATE") == 0
    assert parse_mode_string("DOTPRODUCT3") == 19
    assert parse_mode_string("SUBTRACT / REPLACE") == 7 | (2 << 8)
    assert parse_mode_string(" add , modulate ") == 4 | (1 << 8)
    assert parse_mode_string("ADD/ADD") == 4
    assert [parse_source_string(s) for s in ("", "DIFFUSE", "SPECULAR", "FACTOR")] == [0, 1, 2, 3]
    assert [parse_function_string(s) for s in ("", "COMPLEMENT", "ALPHAREPLICATE")] == [0, 1, 2]
    for bad in ("MULTIPLY", "ADD / NOPE"):
        with pytest.raises(ValidationError):
            parse_mode_string(bad)
    with pytest.raises(ValidationError):
        decode_mode(20)
    with pytest.raises(ValidationError):
        decode_mode(1 | (21 << 8))


def test_sources_and_chain():
    t = [np.full((1, 4), v, np.float32) for v in (0.5, 0.25, 0.8, 0.6)]
    D = np.array([[0.4, 0.6, 0.8, 0.9]], np.float32)
    S = np.array([[0.1, 0.2, 0.3]], np.float32)
    spec = MultiTextureSpec.from_fields(
        [None] * 4, mode=["MODULATE", "ADD", "SELECTARG2", "BLENDFACTORALPHA"],
        source=["", "SPECULAR", "DIFFUSE", "FACTOR"], color=(0.2, 0.3, 0.4), alpha=0.25)
    out = run_stages(spec, t, D, S)[0]
    s0 = t[0][0] * D[0]                                     # stage 0: previous = diffuse
    s1 = np.r_[t[1][0, :3] + S[0], t[1][0, 3] + 1.0]        # specular source, alpha 1
    s2 = D[0]                                               # SELECTARG2 of DIFFUSE
    f = np.r_[0.2, 0.3, 0.4, 0.25]
    s3 = t[3][0] * 0.25 + f * 0.75                          # blend with FACTOR by alpha
    np.testing.assert_allclose(out, np.clip(s3, 0, 1), atol=1e-6)
    assert np.all(np.clip(s1, 0, 1) <= 1) and s0.shape == s2.shape


def test_missing_modes_are_modulate_and_off_skips():
    t = [np.full((1, 4), 0.5, np.float32)] * 3
    D = np.ones((1, 4), np.float32)
    spec = MultiTextureSpec.from_fields([None] * 3, mode=[0])  # stages 1, 2 default MODULATE
    np.testing.assert_allclose(run_stages(spec, t, D), 0.125)
    spec = MultiTextureSpec.from_fields([None] * 3, mode=[0, "OFF", 0])
    np.testing.assert_allclose(run_stages(spec, t, D), 0.25)


def test_dot3_with_camera_vector():
    n = np.array([[0.0, 0.6, 0.8]])
    a1 = np.ones((1, 4), np.float32); a1[0, :3] = 0.5 * n + 0.5  # encoded normal map texel
    spec = MultiTextureSpec.from_fields([None], mode=["DOTPRODUCT3"], camera_vector=[(0, 0, 2)])
    out = run_stages(spec, [a1], np.zeros((1, 4), np.float32))
    np.testing.assert_allclose(out[0], 0.8, atol=1e-6)


def test_as_spec_forms():
    tex = Texture.from_array(np.ones((2, 2, 3), np.float32))
    assert as_spec([tex]).vrml97
    assert len(as_spec([TextureStage(tex), TextureStage(tex)]).stages) == 2
    s = MultiTextureSpec.single(tex)
    assert as_spec([s]) is s


# --- textures ----------------------------------------------------------------

def checker(n, cells):
    y, x = np.mgrid[0:n, 0:n] * cells // n
    return ((x + y) % 2).astype(np.float32)


def test_orientation_and_bilinear():
    img = np.zeros((2, 2), np.uint8); img[0, 0] = 255  # bottom-left in VRML orientation
    tex = Texture.from_array(img, repeat_s=False, repeat_t=False)
    assert tex.sample([[0.25, 0.25]])[0, 0] == pytest.approx(1.0)
    assert tex.sample([[0.25, 0.75]])[0, 0] == pytest.approx(0.0)
    top = Texture.from_array(img, top_row_first=True, repeat_s=False, repeat_t=False)
    assert top.sample([[0.25, 0.75]])[0, 0] == pytest.approx(1.0)
    assert tex.sample([[0.5, 0.25]])[0, 0] == pytest.approx(0.5)  # halfway between texels
    # clamp vs repeat beyond the edge
    rep = Texture.from_array(img)
    assert tex.sample([[-0.75, 0.25]])[0, 0] == pytest.approx(1.0)
    assert rep.sample([[1.25, 0.25]])[0, 0] == pytest.approx(1.0)
    assert rep.sample([[1.75, 0.25]])[0, 0] == pytest.approx(0.0)


def test_mip_pyramid_preserves_mean_for_odd_sizes():
    img = RNG.uniform(0, 1, (13, 7, 4)).astype(np.float32)
    levels = build_mip_pyramid(img)
    assert [l.shape[:2] for l in levels] == [(13, 7), (6, 3), (3, 1), (1, 1)]
    for l in levels:
        np.testing.assert_allclose(l.mean((0, 1)), img.mean((0, 1)), rtol=1e-5)


def test_trilinear_minified_checkerboard_is_grey():
    tex = Texture.from_array(checker(256, 64))  # 4-texel cells
    # a footprint of ~16 texels per pixel: mean 0.5, almost no variance
    s, t = np.meshgrid(np.linspace(0, 1, 50), np.linspace(0, 1, 50))
    uv = np.stack([s.ravel(), t.ravel()], 1) + 0.013
    duv = np.tile([16 / 256, 0, 0, 16 / 256], (len(uv), 1))
    tri = tex.sample(uv, duv)[:, 0]
    bil = tex.sample(uv)[:, 0]
    assert abs(tri.mean() - 0.5) < 0.02 and tri.std() < 0.05
    assert bil.std() > 0.3  # point-ish sampling aliases


def test_minified_checkerboard_on_a_receding_plane():
    # Render a textured floor to the horizon: the far half averages to grey.
    cam = Camera(position=(0, 1, 0), orientation=(1, 0, 0, -0.25), width_px=64, height_px=64, far=1e4)
    S = 400.0
    q = np.array([[-S, 0, S], [S, 0, S], [S, 0, -S], [-S, 0, S], [S, 0, -S], [-S, 0, -S]], np.float32)
    uv = ((q[:, [0, 2]] + S) / (2 * S) * 200).astype(np.float32)  # 200 repeats across
    tex = Texture.from_array(checker(64, 8))
    mesh = TriangleMesh(q, texcoords=[uv], textures=[MultiTextureSpec.single(tex)], solid=False)
    fb = Framebuffer.create(64, 64)
    draw_mesh(mesh, cam, fb)
    far_rows = fb.color[13:27, :, 0]  # below the horizon (row ~12.3): many checks per pixel
    assert fb.color[13:27, :, 3].min() == 1.0
    assert fb.color[34:, :, 0].std() > 0.3  # near rows still show the checks
    assert abs(far_rows.mean() - 0.5) < 0.05 and far_rows.std() < 0.08


def test_texture_transform_vrml_order():
    # Tc' = -C × S × R × C × T × Tc: translate, then rotate/scale about the centre
    M = texture_transform_matrix(center=(0.5, 0.5), rotation_rad=np.pi / 2, scale=(2, 1),
                                 translation=(0.1, 0.0))
    tc = np.array([0.7, 0.5])
    p = tc + [0.1, 0.0]                            # T
    p = p + [0.5, 0.5]                             # C
    p = np.array([-p[1], p[0]])                    # R (90° ccw)
    p = p * [2, 1]                                 # S
    p = p - [0.5, 0.5]                             # -C
    np.testing.assert_allclose(apply_texture_transform(tc[None], M)[0], p, atol=1e-6)


def quad_mesh(**kw):
    q = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, -1, 0], [1, 1, 0], [-1, 1, 0]], np.float32)
    uv = (q[:, :2] + 1) / 2
    return TriangleMesh(q, texcoords=[uv], **kw)


CAM = Camera(position=(0, 0, 3), width_px=32, height_px=32)


def centre_colour(mesh, lights=()):
    fb = Framebuffer.create(32, 32, background=(0, 0, 0, 1))
    draw_mesh(mesh, CAM, fb, lights)
    return fb.color[16, 16]


def test_vrml97_texture_material_rules():
    mat = Material(diffuse=(0.5, 1.0, 0.5), ambient_intensity=0.0)
    hl = [__import__("pyafx.draw.shading", fromlist=["x"]).DirectionalLight(direction=(0, 0, -1))]
    rgb = Texture.from_array(np.full((2, 2, 3), [0.2, 0.4, 0.6], np.float32))
    grey = Texture.from_array(np.full((2, 2), 0.5, np.float32))
    grey_a = Texture.from_array(np.full((2, 2, 2), [0.5, 0.25], np.float32))
    # lit, RGB texture replaces the diffuse colour
    np.testing.assert_allclose(centre_colour(quad_mesh(material=mat, textures=[rgb]), hl), [0.2, 0.4, 0.6, 1], atol=1e-5)
    # lit, intensity texture modulates it
    np.testing.assert_allclose(centre_colour(quad_mesh(material=mat, textures=[grey]), hl), [0.25, 0.5, 0.25, 1], atol=1e-5)
    # unlit, intensity × vertex colour; alpha from a grey+alpha texture, blended over black
    col = np.tile([1.0, 0.0, 1.0, 1.0], (6, 1)).astype(np.float32)
    c = centre_colour(quad_mesh(colors=col, textures=[grey_a]))
    np.testing.assert_allclose(c, [0.5 * 0.25, 0, 0.5 * 0.25, 1], atol=1e-5)
    # unlit, no texture, no colour: white
    np.testing.assert_allclose(centre_colour(quad_mesh()), [1, 1, 1, 1])


def test_multitexture_mesh_two_stages():
    red = Texture.from_array(np.full((2, 2, 3), [1.0, 0.2, 0.2], np.float32))
    half = Texture.from_array(np.full((2, 2, 3), 0.5, np.float32))
    spec = MultiTextureSpec.from_fields([red, half], mode=["SELECTARG1", "MODULATE2X"])
    np.testing.assert_allclose(centre_colour(quad_mesh(textures=[spec])), [1.0, 0.2, 0.2, 1], atol=1e-5)
    spec = MultiTextureSpec.from_fields([red, half], mode=["SELECTARG1", "SUBTRACT"])
    # A1 − A2 = texture − previous = (0.5 − 1, 0.5 − 0.2, 0.5 − 0.2), clamped; alpha from the material
    np.testing.assert_allclose(centre_colour(quad_mesh(textures=[spec])), [0.0, 0.3, 0.3, 1], atol=1e-5)


def test_texture_orientation_on_screen():
    # A picture decoded top-row-first with a red top-left corner shows red at the
    # quad's top-left (uv (0, 1)) on screen.
    img = np.zeros((4, 4, 3), np.uint8); img[0, 0] = (255, 0, 0)
    tex = Texture.from_array(img, repeat_s=False, repeat_t=False, top_row_first=True)
    fb = Framebuffer.create(32, 32)
    cam = Camera(position=(0, 0, 10), width_px=32, height_px=32, orthographic=True, ortho_size=2.0)
    draw_mesh(quad_mesh(textures=[tex]), cam, fb)
    assert fb.color[1, 1].tolist() == [1, 0, 0, 1]
    assert fb.color[30, 1, 0] == 0 and fb.color[1, 30, 0] == 0
