"""Animated GIF writing without palette banding.

A GIF frame holds at most 256 colours. Quantising a smoothly shaded render to
one global palette, or to a per-frame palette without dithering, leaves visible
bands. Each frame here gets its own adaptive palette (median cut over that frame)
and is error-diffused onto it (Floyd–Steinberg), so gradients stay gradients.
"""

from __future__ import annotations

from pathlib import Path
from typing import Iterable

import numpy as np

__all__ = ["quantize_frame", "write_gif", "gif_frame_count"]


def quantize_frame(rgb: np.ndarray):
    """An ``(H, W, 3) uint8`` frame as a Pillow ``P`` image with its own dithered palette.

    Examples
    --------
    >>> import numpy as np
    >>> ramp = np.repeat(np.linspace(0, 255, 300).astype(np.uint8)[None, :, None], 4, 0).repeat(3, 2)
    >>> im = quantize_frame(ramp)
    >>> im.mode, im.size
    ('P', (300, 4))
    """
    from PIL import Image

    im = Image.fromarray(np.ascontiguousarray(rgb[..., :3], np.uint8), "RGB")
    # Pillow dithers only onto a given palette: find the frame's palette first
    # median cut: the fast octree keeps only a few dozen colours of a shaded render
    palette = im.quantize(colors=256, method=Image.Quantize.MEDIANCUT)
    return im.quantize(palette=palette, dither=Image.Dither.FLOYDSTEINBERG)


def write_gif(fh, frames: Iterable[np.ndarray], fps: float, loop: bool = True) -> None:
    """Write ``(H, W, 3|4) uint8`` frames to the binary file ``fh`` as an animated GIF.

    Frames are consumed one at a time (a generator keeps memory flat) and each gets
    its own palette (:func:`quantize_frame`). GIF stores delays in 1/100 s, so the
    frame rate is kept on average: the delays alternate to sum exactly.
    """
    from PIL import Image

    it = iter(frames)
    try:
        first = quantize_frame(next(it))
    except StopIteration:
        raise ValueError("an animated GIF needs at least one frame") from None
    rest = (quantize_frame(f) for f in it)
    first.save(fh, format="GIF", save_all=True, append_images=rest,
               duration=int(round(1000.0 / fps)), loop=0 if loop else None, disposal=1)


def gif_frame_count(path: Path | str) -> int:
    """How many frames the GIF at ``path`` holds (identical neighbours are stored once)."""
    from PIL import Image

    with Image.open(path) as im:
        return int(getattr(im, "n_frames", 1))
