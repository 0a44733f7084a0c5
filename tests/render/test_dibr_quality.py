"""Quality of EWA rendering of DIBR objects, measured against analytic shapes.

A sphere and a torus encoded as BoxTexture (six orthographic 256² SimpleTextureV2
views, ray-cast by the independent generator in boxtexture.py) are decoded and
splatted from ten novel viewpoints: no background pixel may show inside the
analytic silhouette (eroded by one pixel), also at 4× magnification; and the
rendered depth of the sphere must match the analytic depth.
"""

import numpy as np
import pytest

import pyafx
from pyafx.draw.camera import Camera
from pyafx.base.geometry import rotation_from_matrix

from pyafx.base.geometry import rotation_matrix

from pyafx.dibr.samples import FOOTPRINT_CAP

from .boxtexture import CAM_DIST, FACES, FAR, NEAR, analytic_view, make_boxtexture, torus_hit


def _erode(mask: np.ndarray, r: int = 1) -> np.ndarray:
    out = mask.copy()
    for dy in range(-r, r + 1):
        for dx in range(-r, r + 1):
            out &= np.roll(np.roll(mask, dy, 0), dx, 1)
    return out


def _look_at(eye, target=(0, 0, 0), fov=np.pi / 4, size=128) -> Camera:
    eye = np.asarray(eye, float)
    f = np.asarray(target, float) - eye
    f /= np.linalg.norm(f)
    up = np.array([0.0, 1, 0]) if abs(f[1]) < 0.95 else np.array([1.0, 0, 0])
    x = np.cross(f, up)
    x /= np.linalg.norm(x)
    y = np.cross(x, f)
    R = np.stack([x, y, -f], 1)
    return Camera(position=tuple(eye), orientation=tuple(rotation_from_matrix(R)), fov_rad=fov,
                  width_px=size, height_px=size, near=0.1, far=20)


def _viewpoints(n=10, dist=4.0, seed=7):
    rng = np.random.default_rng(seed)
    v = rng.normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True) * dist


@pytest.fixture(scope="module")
def scenes(tmp_path_factory):
    folder = tmp_path_factory.mktemp("boxtexture")
    return {shape: make_boxtexture(folder, shape) for shape in ("sphere", "torus")}


@pytest.mark.parametrize("shape", ["sphere", "torus"])
@pytest.mark.parametrize("magnification", [1, 4])
def test_no_holes_from_novel_viewpoints(scenes, shape, magnification):
    scene = scenes[shape]
    for k, eye in enumerate(_viewpoints()):
        # 4x magnification: the same view, 4 times narrower (each sample covers 16x the pixels)
        cam = _look_at(eye, target=(0.3, 0.2, 0.1) if magnification > 1 else (0, 0, 0),
                       fov=2 * np.arctan(np.tan(np.pi / 8) / magnification))
        img = pyafx.render(scene, camera=cam)
        inside, _ = analytic_view(shape, cam)
        core = _erode(inside, 1)
        holes = core & (img[:, :, 3] == 0)
        if shape == "torus" and holes.any():
            # Six axis-aligned views cannot see all of a torus's inside: a hole is only
            # acceptable where the surface was never captured (no reference view sees
            # the point unoccluded at better than grazing incidence). A footprint splat
            # covers the h/cos θ its view sampled only up to the decoder's stretch cap
            # (FOOTPRINT_CAP = 4: cos θ >= 1/4); below that the samples are sparser
            # than their splats, which the earlier 1 px² low-pass happened to bridge
            # at 4x magnification and the measured 0.15 px² one (issue 14) does not.
            seen = _captured(cam, holes, min_cos=1.0 / FOOTPRINT_CAP)
            assert not seen.any(), f"view {k}: {seen.sum()} holes at captured surface points"
        else:
            assert holes.sum() == 0, f"view {k}: {holes.sum()} background pixels inside the silhouette"


def _captured(cam, pixels, min_cos=0.1):
    """For the given pixels of ``cam``: does any BoxTexture view sample the torus point
    they see, facing it (cos > min_cos) and unoccluded?"""
    dirs = cam.ray_directions()[pixels]
    eye = np.broadcast_to(np.asarray(cam.position, float), dirs.shape)
    t, n = torus_hit(eye, dirs)
    p = eye + dirs * t[:, None]
    seen = np.zeros(len(p), bool)
    for _, rot in FACES:
        to_view = rotation_matrix(rot) @ np.array([0.0, 0, 1])
        start = p + to_view * 2 * CAM_DIST
        back, _ = torus_hit(start, np.broadcast_to(-to_view, start.shape))
        first = np.abs(back - 2 * CAM_DIST) < 1e-3
        seen |= first & (n @ to_view > min_cos)
    return seen


def test_depth_of_a_dibr_sphere_matches_the_analytic_depth(tmp_path):
    """Rendered depth within one depth quantum of the analytic sphere (8-bit depth maps)."""
    from pyafx.dibr import decode_objects
    from pyafx.draw.framebuffer import Framebuffer
    from pyafx.draw.splat import splat

    scene = make_boxtexture(tmp_path, "sphere", bits=8)
    quantum = (FAR - NEAR) / 254
    surfels = decode_objects(scene)[0][1]
    for eye in _viewpoints(4):
        cam = _look_at(eye)
        fb = Framebuffer.create(cam.width_px, cam.height_px)
        splat(surfels, cam, fb)
        inside, depth = analytic_view("sphere", cam)
        # 4 px in from the silhouette (the sphere is ~50 px in radius, so this keeps
        # incidence below ~67°): closer in, one reference sample's half-quantum
        # position error is stretched by 1/cos of the grazing angle in the novel view
        # (measured: 1.1-1.3 quanta at 2 px in, <= 0.95 from 4 px in)
        core = _erode(inside, 4)
        err = np.abs(fb.depth[core] - depth[core])
        assert err.max() <= quantum, (err.max(), quantum)
