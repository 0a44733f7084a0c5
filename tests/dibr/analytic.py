"""An independent encoder for the tests: ray-cast analytic surfaces per pixel.

Written from docs/standard.md §2 directly (pixel centres, row j from the bottom, the
camera mapping, AMD1-2), without any pyafx.dibr code: the decoder is checked
against these images, not against its own inverse.

Rays use the *unnormalised* camera direction with z = −1, so the ray parameter t
is the distance ``dist`` of AMD1-2 for both projections.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def rot(axis, angle: float) -> np.ndarray:
    """Rodrigues' formula (kept here so the generator shares nothing with pyafx)."""
    a = np.asarray(axis, float)
    a = a / np.linalg.norm(a)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


@dataclass
class Cam:
    position: tuple
    axis: tuple
    angle: float
    fov: tuple
    near: float
    far: float
    ortho: bool
    W: int
    H: int

    def fields(self) -> dict:
        return dict(position=self.position, orientation=(*self.axis, self.angle),
                    fieldOfView=self.fov, nearPlane=self.near, farPlane=self.far,
                    orthographic=self.ortho)

    def rays(self):
        """Origins and directions (H, W, 3); row j = from the bottom."""
        R = rot(self.axis, self.angle)
        j, i = np.mgrid[0:self.H, 0:self.W]
        u, v = (i + 0.5) / self.W, (j + 0.5) / self.H
        if self.ortho:
            oc = np.stack([(u - 0.5) * self.fov[0], (v - 0.5) * self.fov[1], 0 * u], -1)
            dc = np.broadcast_to([0.0, 0.0, -1.0], oc.shape)
        else:
            oc = np.zeros(u.shape + (3,))
            dc = np.stack([(2 * u - 1) * np.tan(self.fov[0] / 2),
                           (2 * v - 1) * np.tan(self.fov[1] / 2), -np.ones_like(u)], -1)
        return oc @ R.T + np.asarray(self.position, float), dc @ R.T

    def quantum(self, d_max: int) -> float:
        return (self.far - self.near) / (d_max - 1)


def hit_sphere(o, d, centre, radius, *, far: bool = False):
    """Nearest t > 0 (NaN: miss) and the unit normal there; ``far``: the farther
    intersection (the back of the sphere), for layered depth."""
    oc = o - np.asarray(centre, float)
    a = (d * d).sum(-1)
    b = 2 * (oc * d).sum(-1)
    c = (oc * oc).sum(-1) - radius ** 2
    disc = b * b - 4 * a * c
    with np.errstate(invalid="ignore"):
        t = (-b + (1 if far else -1) * np.sqrt(disc)) / (2 * a)
    t = np.where(disc >= 0, t, np.nan)
    p = o + t[..., None] * d
    return t, (p - np.asarray(centre, float)) / radius


def hit_plane(o, d, normal, offset):
    """Plane n·x = offset."""
    n = np.asarray(normal, float)
    n = n / np.linalg.norm(n)
    den = (d * n).sum(-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (offset - (o * n).sum(-1)) / den
    return t, np.broadcast_to(n, o.shape)


def hit_box(o, d, lo, hi):
    """Axis-aligned box (slab method): nearest entry t and the face normal."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        t1, t2 = (lo - o) / d, (hi - o) / d
    tmin = np.nanmax(np.minimum(t1, t2), axis=-1)
    tmax = np.nanmin(np.maximum(t1, t2), axis=-1)
    t = np.where((tmax >= tmin) & (tmax > 0), tmin, np.nan)
    axis = np.nanargmax(np.minimum(t1, t2), axis=-1)
    n = np.zeros(o.shape)
    sign = -np.sign(np.take_along_axis(d, axis[..., None], -1)[..., 0])
    np.put_along_axis(n, axis[..., None], sign[..., None], -1)
    return t, n


def encode_depth(t, cam: Cam, d_max: int, dtype):
    """AMD1-2 inverted and rounded; 0 where the ray misses or leaves [near, far]."""
    ok = np.isfinite(t) & (t >= cam.near) & (t <= cam.far)
    d = np.zeros(t.shape, dtype)
    d[ok] = np.round(1 + (1 - (t[ok] - cam.near) / (cam.far - cam.near)) * (d_max - 1))
    return d


def encode_normals(n, dtype=np.uint8):
    cmax = np.iinfo(dtype).max
    return np.round((np.nan_to_num(n) + 1) / 2 * cmax).astype(dtype)
