"""An independent BoxTexture generator for the rendering tests: six orthographic
SimpleTextureV2 views of an analytic shape, ray-cast per pixel (no pyafx decode code).

docs/standard.md conventions, written out again here on purpose: pixel (i, j) with j from the
bottom, centre u = (i + ½)/W; camera-space x = (u − ½)·fovX; the view looks down
its local −Z; depth d = 1 + (1 − (dist − near)/(far − near))·(d_max − 1), d > 0 only
where the surface is hit.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pyafx.media.images import save_image
from pyafx.base.geometry import rotation_matrix
from pyafx.scene.node import Node
from pyafx.scene.scene import Scene

#: (name, orientation) of the six views; each camera sits at distance CAM_DIST on the
#: axis it looks down from.
FACES = [
    ("front", (0, 1, 0, 0.0)), ("back", (0, 1, 0, np.pi)),
    ("right", (0, 1, 0, np.pi / 2)), ("left", (0, 1, 0, -np.pi / 2)),
    ("top", (1, 0, 0, -np.pi / 2)), ("bottom", (1, 0, 0, np.pi / 2)),
]
CAM_DIST, NEAR, FAR = 3.0, 1.0, 5.0


def sphere_hit(o: np.ndarray, d: np.ndarray, radius: float = 1.0):
    """Ray (o + t·d, |d| = 1) against a sphere at the origin → t (inf where missed), normal."""
    b = np.einsum("...k,...k", o, d)
    c = np.einsum("...k,...k", o, o) - radius * radius
    disc = b * b - c
    t = np.where(disc >= 0, -b - np.sqrt(np.maximum(disc, 0)), np.inf)
    t = np.where(t > 0, t, np.inf)
    p = o + d * np.where(np.isfinite(t), t, 0)[..., None]
    return t, p / radius


def torus_sdf(p: np.ndarray, R: float = 0.8, r: float = 0.35) -> np.ndarray:
    q = np.sqrt(p[..., 0] ** 2 + p[..., 2] ** 2) - R
    return np.sqrt(q * q + p[..., 1] ** 2) - r


def torus_hit(o: np.ndarray, d: np.ndarray, R: float = 0.8, r: float = 0.35):
    """Sphere tracing of a torus around the Y axis, refined by bisection."""
    t = np.zeros(o.shape[:-1])
    for _ in range(200):
        s = torus_sdf(o + d * t[..., None], R, r)
        t = t + s
    p = o + d * t[..., None]
    hit = np.abs(torus_sdf(p, R, r)) < 1e-6
    t = np.where(hit, t, np.inf)
    eps = 1e-5
    n = np.stack([torus_sdf(p + e, R, r) - torus_sdf(p - e, R, r)
                  for e in np.eye(3) * eps], -1)
    n /= np.maximum(np.linalg.norm(n, axis=-1, keepdims=True), 1e-30)
    return t, n


SHAPES = {"sphere": sphere_hit, "torus": torus_hit}


def colour_of(p: np.ndarray) -> np.ndarray:
    """A smooth colour field on the surface (so colour errors show), (…, 3) in [0, 1]."""
    return np.clip(0.5 + 0.45 * np.stack([np.sin(3 * p[..., 0]), np.sin(3 * p[..., 1] + 1),
                                          np.cos(3 * p[..., 2])], -1), 0, 1)


def make_boxtexture(folder: Path, shape: str = "sphere", n_px: int = 256, bits: int = 16,
                    extent: float = 2.4, colour=colour_of) -> Scene:
    """Write six views' PNGs into ``folder`` and return the scene that uses them."""
    folder.mkdir(parents=True, exist_ok=True)
    hit = SHAPES[shape]
    d_max = (1 << bits) - 1
    c = (np.arange(n_px) + 0.5) / n_px
    X, Y = np.meshgrid((c - 0.5) * extent, (c - 0.5) * extent)     # row index = j (from bottom)
    views = []
    for name, rot in FACES:
        R = rotation_matrix(rot)
        eye = R @ np.array([0, 0, CAM_DIST])
        origin = eye + np.stack([X, Y, np.zeros_like(X)], -1) @ R.T
        direction = np.broadcast_to(R @ np.array([0.0, 0, -1]), origin.shape)
        t, n = hit(origin, direction)
        inside = np.isfinite(t)
        d = np.where(inside, np.round(1 + (1 - (t - NEAR) / (FAR - NEAR)) * (d_max - 1)), 0)
        p = origin + direction * np.where(inside, t, 0)[..., None]
        col = np.where(inside[..., None], colour(p), 0)
        nmap = np.where(inside[..., None], np.round((n * 0.5 + 0.5) * 255), 0)
        save_image(folder / f"{shape}_{name}_c.png", (col * 255 + 0.5).astype(np.uint8))
        save_image(folder / f"{shape}_{name}_d.png", d.astype(np.uint16 if bits > 8 else np.uint8))
        save_image(folder / f"{shape}_{name}_n.png", nmap.astype(np.uint8))
        views.append(Node("DepthImageV2", position=eye, orientation=rot, orthographic=True,
                          fieldOfView=[extent, extent], nearPlane=NEAR, farPlane=FAR,
                          diTexture=Node("SimpleTextureV2",
                                         texture=Node("ImageTexture", url=[f"{shape}_{name}_c.png"]),
                                         depth=Node("ImageTexture", url=[f"{shape}_{name}_d.png"]),
                                         normal=Node("ImageTexture", url=[f"{shape}_{name}_n.png"]))))
    scene = Scene(roots=[Node("Group", children=views)], format="bt", path=folder / f"{shape}.bt")
    return scene


def analytic_view(shape: str, camera) -> tuple[np.ndarray, np.ndarray]:
    """Per pixel of ``camera``: silhouette mask (H, W) and depth along the view axis."""
    dirs = camera.ray_directions()
    H, W = dirs.shape[:2]
    eye = np.broadcast_to(np.asarray(camera.position, float), dirs.shape)
    t, _ = SHAPES[shape](eye, dirs)
    forward = camera.rotation @ np.array([0.0, 0, -1])
    depth = t * (dirs @ forward)
    return np.isfinite(t), depth
