"""The framebuffer every drawable writes into: colour and one shared depth buffer.

Triangles (``raster.py``) and splats (``splat.py``) share ``depth`` so that a DIBR
object and a mesh occlude each other correctly. Depth is the positive distance
along the view axis (see ``camera.py``); ``inf`` means nothing drawn.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pyafx.base.errors import RenderError

#: Refuse images with more pixels than this unless the caller raises the limit.
DEFAULT_MAX_PIXELS = 8192 * 8192


@dataclass
class Framebuffer:
    """Colour ``(H, W, 4) float32`` (straight RGBA in [0, 1]) and depth ``(H, W) float32``.

    Examples
    --------
    >>> fb = Framebuffer.create(4, 3, background=(0, 0, 0, 1))
    >>> fb.color.shape, fb.depth.shape
    ((3, 4, 4), (3, 4))
    """

    color: np.ndarray
    depth: np.ndarray

    @property
    def width_px(self) -> int:
        return self.color.shape[1]

    @property
    def height_px(self) -> int:
        return self.color.shape[0]

    @staticmethod
    def create(width_px: int, height_px: int, background=(0.0, 0.0, 0.0, 0.0),
               max_pixels: int = DEFAULT_MAX_PIXELS) -> "Framebuffer":
        """An empty framebuffer; sizes are checked before any memory is allocated."""
        w, h = int(width_px), int(height_px)
        if w < 1 or h < 1:
            raise RenderError(f"image size must be at least 1x1, got {w}x{h}")
        if w * h > max_pixels:
            raise RenderError(f"image size {w}x{h} = {w * h} pixels exceeds the limit of "
                              f"{max_pixels} pixels (raise max_pixels to allow it)")
        color = np.empty((h, w, 4), np.float32)
        color[...] = np.asarray(background, np.float32)
        depth = np.full((h, w), np.inf, np.float32)
        return Framebuffer(color, depth)

    def to_uint8(self) -> np.ndarray:
        """``(H, W, 4) uint8`` image, rounded."""
        return (np.clip(self.color, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)
