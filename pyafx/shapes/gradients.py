"""MPEG-4 LinearGradient and RadialGradient texture nodes → pixel arrays.

A gradient is a texture defined in texture coordinates: (0, 0) is the lower left of
the shape's texture space and (1, 1) its upper right (for 2D shapes, the bounding
box). Like GPAC, pyafx draws it into an image once and textures the shape with it,
so it takes every path an ImageTexture takes (2D and 3D shapes, lighting, texture
transforms).

* ``key`` / ``keyValue`` / ``opacity``: colour stops (one opacity for all, or one per
  key); fewer than two keys, or fewer colours than keys, draws nothing (as GPAC).
* ``spreadMethod`` 0 PAD, 1 REFLECT, 2 REPEAT: what lies beyond the first and last stop.
* LinearGradient: the stop fraction is the projection on ``startPoint`` → ``endPoint``.
* RadialGradient: fraction 0 at ``focalPoint``, 1 on the circle of ``radius`` around
  ``center`` (SVG's focal radial gradient; a focal point outside the circle is moved
  onto it, as SVG 1.1 does).
* ``transform`` (Transform2D or TransformMatrix2D) maps gradient space into texture
  space.
"""

from __future__ import annotations

import numpy as np

from pyafx.base.errors import FormatError
from pyafx.scene.node import Node

#: The gradient nodes this module draws.
GRADIENTS = ("LinearGradient", "RadialGradient")
#: Side of the drawn gradient image, in pixels (GPAC uses 128).
SIZE = 256


def _transform(node: Node | None) -> np.ndarray:
    """3x3 matrix of a gradient's ``transform`` (gradient space → texture space)."""
    m = np.eye(3)
    if node is None:
        return m
    if node.type_name == "TransformMatrix2D":
        m[0] = [node.get("mxx"), node.get("mxy"), node.get("tx")]
        m[1] = [node.get("myx"), node.get("myy"), node.get("ty")]
        return m
    if node.type_name == "Transform2D":
        def rot(a):
            c, s = np.cos(a), np.sin(a)
            return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])

        def move(v):
            return np.array([[1, 0, v[0]], [0, 1, v[1]], [0, 0, 1.0]])
        sx, sy = (float(v) for v in node.get("scale"))
        so = float(node.get("scaleOrientation"))
        c = np.asarray(node.get("center"), float)
        scale = rot(so) @ np.diag([sx, sy, 1.0]) @ rot(-so)
        return (move(np.asarray(node.get("translation"), float)) @ move(c)
                @ rot(float(node.get("rotationAngle"))) @ move(-c) @ scale)
    return m


def _spread(t: np.ndarray, method: int) -> np.ndarray:
    if method == 1:                       # REFLECT
        t = np.mod(t, 2.0)
        return np.where(t > 1.0, 2.0 - t, t)
    if method == 2:                       # REPEAT
        return np.mod(t, 1.0)
    return np.clip(t, 0.0, 1.0)           # PAD


def gradient_fraction(node: Node, pts: np.ndarray) -> np.ndarray:
    """The gradient's stop fraction (before the spread method) at texture points ``(N, 2)``.

    Examples
    --------
    >>> import pyafx.scene.nodes
    >>> g = Node("LinearGradient", startPoint=[0, 0], endPoint=[1, 0])
    >>> gradient_fraction(g, np.array([[0.0, 0.3], [0.25, 0.9], [2.0, 0.0]])).tolist()
    [0.0, 0.25, 2.0]
    >>> r = Node("RadialGradient", center=[0.5, 0.5], focalPoint=[0.5, 0.5], radius=0.5)
    >>> gradient_fraction(r, np.array([[0.5, 0.5], [1.0, 0.5], [0.5, 0.75]])).tolist()
    [0.0, 1.0, 0.5]
    """
    inv = np.linalg.inv(_transform(node.get("transform")))
    p = pts @ inv[:2, :2].T + inv[:2, 2]
    if node.type_name == "LinearGradient":
        s = np.asarray(node.get("startPoint"), float)
        e = np.asarray(node.get("endPoint"), float)
        d = e - s
        n2 = float(d @ d)
        if n2 == 0.0:
            return np.ones(len(p))
        return (p - s) @ d / n2
    c = np.asarray(node.get("center"), float)
    f = np.asarray(node.get("focalPoint"), float)
    r = float(node.get("radius"))
    if r <= 0:
        return np.ones(len(p))
    off = f - c
    if np.hypot(*off) > r * 0.999:        # SVG 1.1: a focal point outside the circle moves onto it
        f = c + off * (r * 0.999 / np.hypot(*off))
    # p = f + (q - f) t with q on the circle: t = 1 / s, s the positive root of
    # |d|^2 s^2 + 2 s d.(f - c) + |f - c|^2 - r^2 = 0, d = p - f
    d = p - f
    fc = f - c
    a = np.einsum("ij,ij->i", d, d)
    b = 2.0 * d @ fc
    cc = float(fc @ fc) - r * r           # < 0: the focal point is inside
    with np.errstate(divide="ignore", invalid="ignore"):
        s = (-b + np.sqrt(b * b - 4 * a * cc)) / (2 * a)
        t = np.where(a > 0, 1.0 / s, 0.0)
    return t


def gradient_pixels(node: Node, size: int = SIZE) -> np.ndarray:
    """``(size, size, 4) uint8`` RGBA of a gradient node, VRML order (row 0 = t near 0).

    Examples
    --------
    >>> import pyafx.scene.nodes
    >>> g = Node("LinearGradient", key=[0, 1], keyValue=[[1, 0, 0], [0, 0, 1]])
    >>> px = gradient_pixels(g, 8)
    >>> px[0, 0].tolist(), px[0, -1].tolist()
    ([239, 0, 16, 255], [16, 0, 239, 255])
    """
    key = np.asarray(node.get("key"), float).ravel()
    colors = np.asarray(node.get("keyValue"), float).reshape(-1, 3)
    opacity = np.asarray(node.get("opacity"), float).ravel()
    if len(key) < 2 or len(colors) < len(key):
        raise FormatError(f"{node.label()}: a gradient needs at least two keys and a keyValue "
                          f"for each (has {len(key)} keys, {len(colors)} colours)")
    if np.any(np.diff(key) < 0):
        raise FormatError(f"{node.label()}: key must not decrease")
    colors = colors[:len(key)]
    alpha = np.full(len(key), opacity[0] if len(opacity) else 1.0)
    if len(opacity) >= len(key):
        alpha = opacity[:len(key)]
    u = (np.arange(size) + 0.5) / size                        # pixel centres
    s, t = np.meshgrid(u, u)                                  # row i: t = u[i] (bottom first)
    frac = _spread(gradient_fraction(node, np.stack([s.ravel(), t.ravel()], axis=1)),
                   int(node.get("spreadMethod")))
    rgba = np.empty((frac.size, 4))
    for ch in range(3):
        rgba[:, ch] = np.interp(frac, key, colors[:, ch])
    rgba[:, 3] = np.interp(frac, key, alpha)
    return np.round(np.clip(rgba, 0, 1) * 255).astype(np.uint8).reshape(size, size, 4)
