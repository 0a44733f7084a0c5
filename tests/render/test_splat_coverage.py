"""Coverage alpha (``edge_alpha``) of EWA splats: the weight rule at 1:1 sampling, sharp
and solid silhouettes where splats are magnified (docs/decisions.md, "DIBR quality
(second pass)")."""

from __future__ import annotations

import math

import numpy as np
import pytest

import pyafx
from pyafx.cli.commands.gallery import look_at
from pyafx.examples import EXAMPLES_DIR
from pyafx.reference.splat import splat_reference
from pyafx.draw.camera import Camera
from pyafx.draw.framebuffer import Framebuffer
from pyafx.draw.splat import EDGE_SLOPE, EDGE_SOLID_RHO, splat

from .test_splat import plane

BG = (0.0, 0.0, 0.0, 0.0)


def _draw(s, cam, fn=splat, **kw):
    fb = Framebuffer.create(cam.width_px, cam.height_px, BG)
    w = np.zeros((cam.height_px, cam.width_px), np.float32)
    fn(s, cam, fb, weight_out=w, **kw)
    return fb.color[..., 3].astype(np.float64), w


def _weight_rule(w):
    """The coverage of the plain weight rule, written out independently."""
    s2 = 0.25
    c = w / (2 * math.pi * s2 * (1 - math.exp(-0.5 / s2)))
    return np.clip(np.where(c > 0.5, 0.5 + EDGE_SLOPE * (c - 0.5), c), 0, 1)


def _half_plane(spacing):
    """Surfels filling x < 0 (cell edges at x = 0), |y| < 3, cutoff radius = spacing."""
    return plane((-3.0, 0.0), (-3.0, 3.0), 0.0, spacing, (1, 1, 1, 1))


def _ortho(px_per_unit, size=48):
    return Camera(position=(0.0, 0.0, 5.0), width_px=size, height_px=size, orthographic=True,
                  ortho_size=size / px_per_unit)


def test_one_to_one_sampling_keeps_the_weight_rule():
    # spacing 1/12 unit = 1 px: the table's regime; the coverage is the weight rule alone
    cam = _ortho(12.0)
    alpha, w = _draw(_half_plane(1 / 12), cam)
    assert np.abs(alpha - _weight_rule(w)).max() < 1e-5
    row = alpha[24]
    assert row[:20].min() > 0.999 and row[26:].max() == 0.0
    # the ½ crossing is at the cell edge x = 0, i.e. between pixels 23 and 24 (± ½ px)
    cross = np.nonzero(row < 0.5)[0][0]
    assert 23 <= cross <= 25


@pytest.mark.parametrize("px_per_radius", [6.0, 10.0])
def test_magnified_silhouette_is_sharp_and_just_outside_the_samples(px_per_radius):
    spacing = 0.5
    cam = _ortho(px_per_radius / spacing)
    alpha, w = _draw(_half_plane(spacing), cam)
    row = alpha[24]
    partial = np.nonzero((row > 0.02) & (row < 0.98))[0]
    assert len(partial) <= 2                    # a one-pixel ramp, at any magnification
    old = _weight_rule(w)[24]                   # the weight rule: a ramp ~ one radius wide
    assert ((old > 0.02) & (old < 0.98)).sum() >= px_per_radius / 2
    # the edge lies between the cell edge (x = 0) and the shrunk cores' edge
    # (last centre at -spacing/2, plus EDGE_SOLID_RHO radii)
    x_px = (np.arange(48) + 0.5 - 24) / cam.px_per_unit
    edge = x_px[np.nonzero(row < 0.5)[0][0]]
    assert -0.5 / cam.px_per_unit <= edge <= spacing * (EDGE_SOLID_RHO - 0.5) + 1.5 / cam.px_per_unit
    assert row[:int(24 - px_per_radius)].min() > 0.999


def test_fast_matches_twin_on_magnified_splats():
    rng = np.random.default_rng(5)
    s = _half_plane(0.5)
    s = type(s)(s.positions + rng.normal(0, 0.03, s.positions.shape), s.colors, s.axis_u * 1.1,
                s.axis_v * rng.uniform(0.8, 1.3, (len(s), 1)), s.normals)
    cam = Camera(position=(-0.4, 0.2, 5.0), width_px=40, height_px=40, fov_rad=0.5)
    fa = Framebuffer.create(40, 40, BG)
    fb = Framebuffer.create(40, 40, BG)
    splat(s, cam, fa)
    splat_reference(s, cam, fb)
    assert np.abs(fa.color - fb.color).max() <= 1e-4
    partial = (fa.color[..., 3] > 0.02) & (fa.color[..., 3] < 0.98)
    assert 0 < partial.sum() < 3 * 40                 # the edge crosses the image, ~1 px wide


def test_gallery_pointtexture_sphere_rim_is_solid_and_sharp():
    """The gallery's PointTexture sphere (unit sphere at the origin, 48² samples, about
    5 px per sample): opaque inside the true silhouette, background outside, with a rim
    of partial pixels about one pixel wide. The weight rule alone (EDGE_SOLID_RHO = 0)
    fails both: alpha 0.68 at 7 px inside, 2.6 perimeters of partial pixels."""
    scene = pyafx.load(EXAMPLES_DIR / "dibr_point_sphere.bt")
    cam = look_at((1.3, 1.0, 5.6), (0.0, 0.0, 0.0), 0.42, (256, 256))
    alpha = np.asarray(pyafx.render(scene, camera=cam))[..., 3]
    d = cam.ray_directions()
    o = np.asarray(cam.position, float)
    b = d @ o
    dist2 = o @ o - b * b                             # squared ray distance to the centre
    inside = dist2 < (1 - 0.07) ** 2                  # 7 px (1.4 samples) in from the rim
    outside = dist2 > (1 + 0.03) ** 2
    assert alpha[inside].min() > 0.99
    assert alpha[outside].max() < 0.01
    partial = ((alpha > 0.02) & (alpha < 0.98)).sum()
    perimeter_px = 2 * math.pi * 0.5 * 256 * 1.0 / (5.83 * math.tan(0.21))
    assert partial < 1.2 * perimeter_px          # the weight rule alone: 2.6×
