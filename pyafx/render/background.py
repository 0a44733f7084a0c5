"""The VRML97 Background (§6.5): sky and ground colour gradients and a panorama cube.

Node-free: the caller passes the angles, colours and (optionally) six decoded
images; this module paints them behind everything for a camera. The background
is infinitely far away, so only the view direction matters (the camera position
does not), in the Background's own frame ``rotation_world``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pyafx.draw.camera import Camera

#: Panorama faces as (name, major axis, sign): the VRML97 front face is at −Z.
FACES = (("front", 2, -1), ("back", 2, 1), ("left", 0, -1), ("right", 0, 1), ("top", 1, 1), ("bottom", 1, -1))


@dataclass
class BackgroundSpec:
    """What a Background node paints (colours linear RGB in [0, 1], angles in radians).

    Attributes
    ----------
    sky_colors : (N, 3) float; sky_angles_rad : (N−1,) float
        ``sky_colors[0]`` at the zenith, ``sky_colors[i+1]`` at ``sky_angles_rad[i]``
        from the zenith; past the last angle the last colour fills the sphere.
    ground_colors : (M, 3) float; ground_angles_rad : (M−1,) float
        The same from the nadir; the ground covers only up to its last angle.
    faces : dict name → (H, W, 4) float32 image (row 0 at the top), optional
    rotation_world : (3, 3) float
        The Background's frame (its parents' rotation).
    """

    sky_colors: np.ndarray
    sky_angles_rad: np.ndarray
    ground_colors: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    ground_angles_rad: np.ndarray = field(default_factory=lambda: np.zeros(0))
    faces: dict = field(default_factory=dict)
    rotation_world: np.ndarray = field(default_factory=lambda: np.eye(3))


def _gradient(angle: np.ndarray, angles: np.ndarray, colors: np.ndarray) -> np.ndarray:
    """Linear interpolation of colours over the angle table, per channel."""
    knots = np.concatenate([[0.0], np.asarray(angles, np.float64)])
    n = min(len(knots), len(colors))
    knots, colors = knots[:n], np.asarray(colors, np.float64)[:n]
    if n == 1:
        return np.broadcast_to(colors[0], angle.shape + (3,)).copy()
    return np.stack([np.interp(angle, knots, colors[:, c]) for c in range(3)], axis=-1)


def _face_lookup(d: np.ndarray, faces: dict) -> np.ndarray:
    """RGBA of the panorama cube in directions ``d`` (…, 3); alpha 0 where no image."""
    out = np.zeros(d.shape[:-1] + (4,), np.float32)
    ad = np.abs(d)
    major = np.argmax(ad, axis=-1)
    for name, axis, sign in FACES:
        img = faces.get(name)
        if img is None:
            continue
        sel = (major == axis) & (np.sign(d[..., axis]) == sign)
        if not sel.any():
            continue
        v = d[sel] / ad[sel][:, axis:axis + 1]
        # (u right, w up) on the face as seen from the cube's centre; the top image is
        # seen looking up +Y with +Z up, the bottom one looking down −Y with −Z up (X3D §24.2.1)
        if axis == 2:
            u, w = (v[:, 0] if sign < 0 else -v[:, 0]), v[:, 1]
        elif axis == 0:
            u, w = (v[:, 2] if sign > 0 else -v[:, 2]), v[:, 1]
        else:
            u, w = v[:, 0], (v[:, 2] if sign > 0 else -v[:, 2])
        h, wd = img.shape[:2]
        xs = np.clip(((u + 1) / 2 * wd).astype(np.int64), 0, wd - 1)
        ys = np.clip(((1 - (w + 1) / 2) * h).astype(np.int64), 0, h - 1)
        out[sel] = img[ys, xs]
    return out


def paint_background(spec: BackgroundSpec, camera: Camera) -> np.ndarray:
    """``(H, W, 4) float32`` opaque background for ``camera``.

    Examples
    --------
    >>> spec = BackgroundSpec(np.array([[0, 0, 1], [1, 1, 1]]), np.array([np.pi / 2]))
    >>> img = paint_background(spec, Camera(width_px=8, height_px=8))
    >>> bool(img[0, 4, 2] == 1 and img[0, 4, 0] < img[7, 4, 0])   # bluer up, whiter at the horizon
    True
    """
    d = camera.ray_directions() @ np.asarray(spec.rotation_world, np.float64)   # world → background frame
    up = np.clip(d[..., 1], -1.0, 1.0)
    rgb = _gradient(np.arccos(up), spec.sky_angles_rad, spec.sky_colors)
    if len(spec.ground_colors):
        from_nadir = np.arccos(-up)
        g = _gradient(from_nadir, spec.ground_angles_rad, spec.ground_colors)
        limit = float(spec.ground_angles_rad[-1]) if len(spec.ground_angles_rad) else np.pi / 2
        under = from_nadir <= limit if len(spec.ground_angles_rad) else from_nadir < np.pi / 2
        rgb = np.where(under[..., None], g, rgb)
    out = np.ones(rgb.shape[:-1] + (4,), np.float32)
    out[..., :3] = rgb
    if spec.faces:
        pano = _face_lookup(d, spec.faces)
        a = pano[..., 3:4]
        out[..., :3] = pano[..., :3] * a + out[..., :3] * (1 - a)
    return out
