"""EWA splatting: the numba kernel against its slow twin and against analytic answers."""

from __future__ import annotations

import numpy as np
import pytest

from pyafx.drawables import Surfels
from pyafx.draw.camera import Camera
from pyafx.draw.framebuffer import Framebuffer
from pyafx.reference.splat import splat_reference
from pyafx.draw.splat import splat

BG = (0.1, 0.2, 0.3, 1.0)


# ------------------------------------------------------------------ scene helpers

def sphere(n: int, radius: float, centre, splat_radius: float, rng) -> Surfels:
    """Fibonacci-sphere surfels with random elliptical tangent axes and colours."""
    i = np.arange(n) + 0.5
    phi = np.arccos(1 - 2 * i / n)
    th = np.pi * (1 + 5 ** 0.5) * i
    nrm = np.stack([np.cos(th) * np.sin(phi), np.sin(th) * np.sin(phi), np.cos(phi)], 1)
    a = np.cross(nrm, [0.3, 0.5, 0.8])
    a /= np.linalg.norm(a, axis=1, keepdims=True)
    b = np.cross(nrm, a)
    ang = rng.uniform(0, np.pi, (n, 1))
    u = (np.cos(ang) * a + np.sin(ang) * b) * splat_radius * rng.uniform(0.8, 1.4, (n, 1))
    v = (-np.sin(ang) * a + np.cos(ang) * b) * splat_radius * rng.uniform(0.8, 1.4, (n, 1))
    col = np.concatenate([rng.uniform(0, 1, (n, 3)), np.ones((n, 1))], 1)
    return Surfels(np.asarray(centre) + radius * nrm, col, u, v, nrm)


def plane(x_range, y_range, z: float, spacing: float, color, normal_sign: float = 1.0) -> Surfels:
    """A regular grid of circular surfels on z = const; cutoff radius = spacing."""
    xs = np.arange(x_range[0] + spacing / 2, x_range[1], spacing)
    ys = np.arange(y_range[0] + spacing / 2, y_range[1], spacing)
    x, y = (g.ravel() for g in np.meshgrid(xs, ys))
    n = len(x)
    return Surfels(np.stack([x, y, np.full(n, z)], 1), np.tile(color, (n, 1)),
                   np.tile([spacing, 0, 0], (n, 1)), np.tile([0, normal_sign * spacing, 0], (n, 1)),
                   np.tile([0, 0, normal_sign], (n, 1)))


def top_camera(size=48, ortho=True, **kw) -> Camera:
    return Camera(position=(0, 0, 5), width_px=size, height_px=size, orthographic=ortho,
                  ortho_size=4.0, **kw)


def render(surfels, cam, fn=splat, fb=None, **kw):
    fb = fb or Framebuffer.create(cam.width_px, cam.height_px, BG)
    w = np.zeros((cam.height_px, cam.width_px), np.float32)
    stats = fn(surfels, cam, fb, weight_out=w, **kw)
    return fb, w, stats


def lambert(positions, normals, colors):
    light = np.array([0.3, 0.4, 0.866], np.float32)
    out = colors.copy()
    out[:, :3] *= np.clip(normals @ light, 0, 1)[:, None]
    return out


# ------------------------------------------------------------- twin agreement

TWIN_CASES = [(q, o, "convolve") for q in ("ewa", "basic") for o in (False, True)] + \
    [("ewa", o, "max") for o in (False, True)]


@pytest.mark.parametrize("quality,ortho,mode", TWIN_CASES)
def test_fast_matches_twin(quality, ortho, mode):
    rng = np.random.default_rng(7)
    s = Surfels.concatenate([sphere(260, 1.0, (0, 0, 0), 0.25, rng),
                             sphere(140, 0.5, (0.6, 0.3, 0.9), 0.15, rng)])
    cam = Camera(position=(0.2, -0.1, 4), width_px=64, height_px=48, orthographic=ortho,
                 ortho_size=3.0)
    fa, wa, sa = render(s, cam, quality=quality, lowpass_mode=mode)
    fb, wb, sb = render(s, cam, splat_reference, quality=quality, lowpass_mode=mode)
    assert (sa.n_splats, sa.n_culled, sa.n_invalid, sa.n_fragments) == \
        (sb.n_splats, sb.n_culled, sb.n_invalid, sb.n_fragments)
    assert sa.n_splats > 100 and sa.n_culled > 100       # front drawn, back culled
    assert np.abs(fa.color - fb.color).max() <= 1e-4
    assert np.abs(wa - wb).max() <= 1e-4
    drawn = np.isfinite(fb.depth)
    assert np.array_equal(np.isfinite(fa.depth), drawn) and drawn.mean() > 0.2
    assert np.abs(fa.depth[drawn] - fb.depth[drawn]).max() <= 1e-4


def test_fast_matches_twin_shaded_two_sided_close_splats():
    """Two-sided, lit, and large tilted splats crossing the near plane."""
    rng = np.random.default_rng(3)
    s = Surfels.concatenate([
        sphere(200, 1.0, (0, 0, 0), 0.3, rng),
        Surfels([[0.0, 0.0, 3.0]], [[1, 0.5, 0, 1]], [[0, 1.5, 1.5]], [[-1.5, 0, 0]],
                [[0, -0.7071, 0.7071]])])
    cam = Camera(position=(0, 0, 4), width_px=40, height_px=40, near=0.1)
    fa, wa, sa = render(s, cam, two_sided=True, shade=lambert)
    fb, wb, sb = render(s, cam, splat_reference, two_sided=True, shade=lambert)
    assert sa.n_culled == sb.n_culled == 0
    assert np.abs(fa.color - fb.color).max() <= 1e-4
    assert np.abs(wa - wb).max() <= 1e-4
    assert np.nanmin(np.where(np.isfinite(fa.depth), fa.depth, np.nan)) >= cam.near


# --------------------------------------------------------------- known answers

@pytest.mark.parametrize("mode", ["convolve", "max"])
@pytest.mark.parametrize("lowpass", [1.0, 0.0])
@pytest.mark.parametrize("sigma_px", [(5.0, 5.0), (5.0, 0.4)])
def test_single_splat_weight_is_gaussian_with_lowpass_variance(sigma_px, lowpass, mode):
    cam = top_camera(64)                         # 16 px per unit
    sx, sy = sigma_px
    centre = np.array([0.13, -0.07, 0.0])
    # cutoff radius = 2σ (docs/standard.md §2.2), axis-aligned ellipse
    s = Surfels([centre], [[1, 1, 1, 1]], [[2 * sx / cam.px_per_unit, 0, 0]],
                [[0, 2 * sy / cam.px_per_unit, 0]])
    _, w, _ = render(s, cam, lowpass_var_px2=lowpass, lowpass_mode=mode)
    # kernel ⊛ low-pass (Zwicker), or per axis the larger variance (Botsch)
    if mode == "convolve":
        vx, vy = sx ** 2 + lowpass, sy ** 2 + lowpass
    else:
        vx, vy = max(sx ** 2, lowpass), max(sy ** 2, lowpass)
    mx, my = 32 + centre[0] * cam.px_per_unit, 32 - centre[1] * cam.px_per_unit
    ys, xs = np.mgrid[0:64, 0:64] + 0.5
    r2 = (xs - mx) ** 2 / vx + (ys - my) ** 2 / vy
    expected = sx * sy / np.sqrt(vx * vy) * np.exp(-r2 / 2) * (r2 <= 4)
    away = np.abs(r2 - 4) > 1e-3                 # ignore the exact cutoff edge
    assert np.abs(w - expected)[away].max() < 2e-6
    assert (w > 0).sum() == (r2 <= 4).sum() > 0


def test_unknown_lowpass_mode_is_refused():
    from pyafx.base.errors import RenderError
    with pytest.raises(RenderError, match="lowpass_mode"):
        render(plane((-1, 1), (-1, 1), 0, 0.1, (1, 1, 1, 1)), top_camera(), lowpass_mode="sum")


def tilted_view(size=64):
    theta = np.arctan2(3, 4)
    return Camera(position=(0, -3, 4), orientation=(1, 0, 0, theta), width_px=size,
                  height_px=size)


def analytic_plane_depth(cam: Camera, z_plane: float) -> np.ndarray:
    d = cam.ray_directions()
    t = (z_plane - cam.position[2]) / d[..., 2]
    forward = cam.rotation @ [0, 0, -1]
    return t * (d @ forward)


def test_dense_plane_has_no_holes_exact_colour_and_analytic_depth():
    cam = tilted_view()
    color = (0.2, 0.6, 0.9, 1.0)
    s = plane((-5, 5), (-3, 5), 0.0, 0.05, color)
    fb, w, stats = render(s, cam)
    assert stats.n_invalid == 0 and stats.n_splats > 10000
    assert (w > 0).all()
    assert np.abs(fb.color - np.asarray(color, np.float32)).max() < 1e-5
    np.testing.assert_allclose(fb.depth, analytic_plane_depth(cam, 0.0), rtol=2e-5)


def test_front_plane_hides_back_plane():
    cam = top_camera()
    back = plane((-3, 3), (-3, 3), 0.0, 0.1, (0, 0, 1, 1))
    front = plane((-3, 0), (-3, 3), 1.0, 0.1, (1, 0, 0, 1))
    fb, _, _ = render(Surfels.concatenate([back, front]), cam)
    np.testing.assert_allclose(fb.color[:, :20], np.tile([1, 0, 0, 1], (48, 20, 1)), atol=1e-6)
    np.testing.assert_allclose(fb.color[:, 28:], np.tile([0, 0, 1, 1], (48, 20, 1)), atol=1e-6)
    np.testing.assert_allclose(fb.depth[:, :20], 4.0, rtol=1e-6)
    np.testing.assert_allclose(fb.depth[:, 28:], 5.0, rtol=1e-6)


def test_backface_culling_and_two_sided():
    cam = top_camera()
    away = plane((-3, 3), (-3, 3), 0.0, 0.1, (1, 0, 0, 1), normal_sign=-1.0)
    fb, w, stats = render(away, cam)
    assert stats.n_splats == 0 and stats.n_culled == len(away)
    assert (w == 0).all() and np.isinf(fb.depth).all()
    assert np.allclose(fb.color, BG)
    facing = plane((-3, 3), (-3, 3), 0.0, 0.1, (1, 0, 0, 1))
    _, _, on_screen = render(facing, cam)             # the rest is off-screen
    fb, _, stats = render(away, cam, two_sided=True)
    assert stats.n_splats == on_screen.n_splats > 1000
    assert np.allclose(fb.color, (1, 0, 0, 1), atol=1e-6)


@pytest.mark.parametrize("quality", ["ewa", "basic"])
def test_prefilled_depth_occludes_splats_behind_it(quality):
    cam = top_camera()
    fb = Framebuffer.create(48, 48, BG)
    fb.depth[:, :24] = 3.0                   # a "triangle" at z = 2, left half
    s = Surfels.concatenate([plane((-3, 3), (-3, 3), 0.0, 0.1, (0, 1, 0, 1)),
                             plane((-3, 3), (-3, -1), 4.5, 0.1, (1, 1, 0, 1))])
    render(s, cam, fb=fb, quality=quality)
    # rows 24..33: world y in (-1, 0], below the "triangle" and above the near strip
    np.testing.assert_allclose(fb.color[24:34, :20], np.tile(BG, (10, 20, 1)), atol=1e-6)
    np.testing.assert_allclose(fb.depth[24:34, :20], 3.0)
    np.testing.assert_allclose(fb.color[:20, 28:], np.tile([0, 1, 0, 1], (20, 20, 1)), atol=1e-6)
    np.testing.assert_allclose(fb.depth[:20, 28:], 5.0, rtol=1e-6)
    # the near strip (depth 0.5) covers the bottom rows everywhere, triangle or not
    np.testing.assert_allclose(fb.color[-10:], np.tile([1, 1, 0, 1], (10, 48, 1)), atol=1e-6)


def test_invalid_and_behind_camera_surfels_are_skipped():
    cam = top_camera(32, ortho=False)
    nan = np.nan
    # valid, NaN position, inf axis, zero axis, parallel axes, behind the eye
    pos = [[0, 0, 0], [nan, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 9]]
    au = [[0.3, 0, 0], [0.3, 0, 0], [np.inf, 0, 0], [0, 0, 0], [0.3, 0, 0], [0.3, 0, 0]]
    av = [[0, 0.3, 0], [0, 0.3, 0], [0, 0.3, 0], [0, 0.3, 0], [0.6, 0, 0], [0, 0.3, 0]]
    col = np.tile([1.0, 0, 0, 1], (6, 1))
    for quality in ("ewa", "basic"):
        # one isolated splat: opaque without edge_alpha (which reads a lone splat
        # as a sparsely sampled surface and fades it)
        fb, _, stats = render(Surfels(pos, col, au, av), cam, quality=quality,
                              **({"edge_alpha": False} if quality == "ewa" else {}))
        assert (stats.n_splats, stats.n_invalid, stats.n_culled) == (1, 4, 1)
        assert np.allclose(fb.color[16, 16], (1, 0, 0, 1))
        assert np.isfinite(fb.color).all()


def test_empty_input_draws_nothing():
    cam = top_camera()
    fb, w, stats = render(Surfels.empty(), cam)
    assert stats.n_splats == stats.n_fragments == 0
    assert np.allclose(fb.color, BG) and np.isinf(fb.depth).all() and (w == 0).all()


def test_basic_draws_opaque_discs_of_projected_radius():
    cam = top_camera(64)
    r_px = 7.3
    s = Surfels([[0.05, 0.02, 0]], [[0.5, 0.25, 1, 1]], [[r_px / 16, 0, 0]], [[0, 0.5 * r_px / 16, 0]])
    fb, _, stats = render(s, cam, quality="basic")
    mx, my = 32 + 0.05 * 16, 32 - 0.02 * 16
    ys, xs = np.mgrid[0:64, 0:64] + 0.5
    disc = (xs - mx) ** 2 + (ys - my) ** 2 <= r_px ** 2
    drawn = np.isfinite(fb.depth)
    assert np.array_equal(drawn, disc) and stats.n_fragments == disc.sum()
    assert np.allclose(fb.color[drawn], (0.5, 0.25, 1, 1)) and np.allclose(fb.depth[drawn], 5.0)


# ------------------------------------------------------------- anti-aliasing

def test_ewa_antialiases_a_grazing_checkerboard():
    """Plane seen 75° from its normal, vs an independent 16×16 box-filtered ray cast.

    Thresholds sit just under what is measured (docs/ewa-quality.md, in brackets);
    the issue's 25 dB is not reached with λ = 1 px²: a *perfect* renderer with that
    Gaussian low-pass scores 17.0 dB here, the 1-px box reference being much sharper.
    """
    from benchmarks.bench_ewa_quality import (Scene, gaussian_filtered_image, measure,
                                              reference_image, psnr_db)

    sc = Scene(size=128, square=0.2, spacing=0.02, pitch=75, fov=24)
    # "ewa": the earlier default (Zwicker's convolution, λ = 1 px²); "default": today's
    old = {"lowpass_mode": "convolve", "lowpass_var_px2": 1.0}
    r = measure(sc, {"ewa": old, "soft": {**old, "lowpass_var_px2": 0.25},
                     "box": {**old, "lowpass_var_px2": 1 / 12},
                     "none": {"lowpass_var_px2": 0.0}, "basic": {"quality": "basic"},
                     "max": {"lowpass_mode": "max", "lowpass_var_px2": 1.0}, "default": {}})
    ideal = psnr_db(gaussian_filtered_image(sc, 1.0), reference_image(sc))
    assert r["ewa"] >= 18.2                                   # [18.41]
    assert r["ewa"] >= r["none"] + 3.0                        # [+3.22] the 3 dB
    assert r["ewa"] >= r["basic"] + 10                        # [+10.9]
    assert r["ewa"] >= ideal + 1.2                            # [16.97]
    assert r["max"] >= r["ewa"] + 0.5                         # [19.14]
    assert r["soft"] >= 23.3 and r["box"] >= 24.3             # [23.59, 24.59]
    # issue 14 item 5: the measured default (max rule, λ = 0.15 px²) reaches 25 dB here
    assert r["default"] >= 25.5 and r["default"] >= r["none"] + 3.0   # [26.34, +11.2]


def test_ewa_close_up_of_a_checkerboard():
    """Magnified splats (10-14 px): the reconstruction's blur, not the low-pass, rules."""
    from benchmarks.bench_ewa_quality import Scene, measure

    sc = Scene(size=128, square=0.2, spacing=0.02, pitch=30, fov=10)
    r = measure(sc, {"ewa": {"lowpass_mode": "convolve", "lowpass_var_px2": 1.0}, "default": {},
                     "none": {"lowpass_var_px2": 0.0}, "basic": {"quality": "basic"}})
    assert r["ewa"] >= 20.3 and r["ewa"] >= r["basic"] + 7    # [20.54, 13.07]
    assert abs(r["ewa"] - r["none"]) < 0.3                    # [20.68]
    assert r["default"] >= r["none"] - 0.5                    # [20.68] magnified: no loss
