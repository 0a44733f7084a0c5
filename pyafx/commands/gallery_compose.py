"""Composing gallery pictures: cameras aimed at a point, panels side by side, captions.

Shared by :mod:`pyafx.cli.commands.gallery` and :mod:`pyafx.cli.commands.gallery_dibr` (and
re-exported by the former), so neither imports the other.
"""

from __future__ import annotations

import numpy as np


def side_by_side(images: list[np.ndarray], gap_px: int = 4) -> np.ndarray:
    """Concatenate equally tall RGBA images left to right with a transparent gap.

    >>> side_by_side([np.zeros((2, 3, 4)), np.zeros((2, 5, 4))]).shape
    (2, 12, 4)
    """
    h = max(i.shape[0] for i in images)
    parts = []
    for k, im in enumerate(images):
        pad = np.zeros((h, im.shape[1], 4), np.float32)
        pad[:im.shape[0]] = im
        parts.append(pad)
        if k < len(images) - 1:
            parts.append(np.zeros((h, gap_px, 4), np.float32))
    return np.concatenate(parts, axis=1)


def captioned(img: np.ndarray, text: str, height_px: int = 22) -> np.ndarray:
    """``img`` (H, W, 4) with ``text`` written in black on an opaque white strip below it
    (the image itself composited over white).

    >>> out = captioned(np.zeros((10, 40, 4), np.float32), "mesh")
    >>> out.shape, float(out[0, 0, 0]), bool(out[10:, :, 0].min() < 0.5)
    ((32, 40, 4), 1.0, True)
    """
    from PIL import Image, ImageDraw, ImageFont

    w = img.shape[1]
    strip = Image.new("L", (w, height_px), 255)
    font = ImageFont.load_default(size=max(height_px - 8, 8))
    draw = ImageDraw.Draw(strip)
    tw = draw.textlength(text, font=font)
    draw.text((max((w - tw) / 2, 2), 3), text, font=font, fill=0)
    grey = np.asarray(strip, np.float32)[:, :, None] / 255.0
    band = np.concatenate([np.repeat(grey, 3, 2), np.ones_like(grey)], 2)
    return np.concatenate([_opaque(img), band], 0)


def look_at(eye, target=(0.0, 0.0, 0.0), fov_rad: float = 0.6, size=(256, 256)):
    """A camera at ``eye`` looking at ``target`` with +Y up."""
    from pyafx.base.geometry import rotation_from_matrix
    from pyafx.draw.camera import Camera

    eye = np.asarray(eye, float)
    f = np.asarray(target, float) - eye
    f /= np.linalg.norm(f)
    x = np.cross(f, [0.0, 1.0, 0.0])
    x /= np.linalg.norm(x)
    R = np.stack([x, np.cross(x, f), -f], 1)
    return Camera(position=tuple(eye), orientation=tuple(rotation_from_matrix(R)), fov_rad=fov_rad,
                  width_px=size[0], height_px=size[1])


def _opaque(img: np.ndarray, bg=(1.0, 1.0, 1.0)) -> np.ndarray:
    """Composite over a plain background (GIF frames and README images)."""
    a = img[..., 3:4]
    out = img.copy()
    out[..., :3] = img[..., :3] * a + np.asarray(bg, np.float32) * (1 - a)
    out[..., 3] = 1
    return out
