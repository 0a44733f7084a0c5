"""Animated GIF and MP4 written one frame at a time.

:class:`FrameWriter` takes frames as they are rendered and writes each one out
before the next arrives, so an animation's memory does not grow with its frame count
(Pillow's ``save_all`` keeps every frame until the end). The file is written to a
temporary name and renamed into place on success (:func:`pyafx.base.io.atomic_write`).

* **GIF**: every frame gets its own 256-colour palette, error-diffused
  (:func:`pyafx.media.gif.quantize_frame`: no banding); runs of identical frames are stored once with their
  summed time (as Pillow does; the writer holds one frame back for that); frame time
  in 1/100 s as GIF stores it; loops forever.
* **MP4**: H.264 (``libx264``) when PyAV's FFmpeg has it, else MPEG-4 part 2;
  ``yuv420p``, so odd widths and heights lose their last column / row.

Examples
--------
>>> import numpy as np, tempfile, os
>>> path = os.path.join(tempfile.mkdtemp(), "a.gif")
>>> with FrameWriter(path, fps=10) as w:
...     for k in range(3):
...         w.add(np.full((8, 8, 3), 80 * k, np.uint8))
>>> from PIL import Image
>>> im = Image.open(path); im.n_frames, im.info["duration"]
(3, 100)
"""

from __future__ import annotations

import struct
from contextlib import ExitStack
from pathlib import Path

import numpy as np

from pyafx.base.errors import OutputError

__all__ = ["FrameWriter", "FRAME_FORMATS"]

#: Extensions :class:`FrameWriter` writes.
FRAME_FORMATS = (".gif", ".mp4")


class FrameWriter:
    """Stream ``(H, W, 3|4) uint8`` frames into ``path`` (``.gif`` or ``.mp4``).

    Parameters
    ----------
    path : str or Path
    fps : float
        Frames per second.

    Use as a context manager; ``add(frame)`` per frame. Leaving the block with an
    exception leaves no file behind. :attr:`n_frames` counts the frames given,
    :attr:`n_stored` the frames the file holds (a GIF merges identical neighbours).
    """

    def __init__(self, path, *, fps: float):
        self.path = Path(path)
        self.ext = self.path.suffix.lower()
        if self.ext not in FRAME_FORMATS:
            raise OutputError(f"{self.path}: animations are written as .gif or .mp4")
        if self.ext == ".mp4":
            try:
                import av  # noqa: F401
            except ImportError:
                raise OutputError("writing MP4 needs PyAV: pip install 'pyafx[video]' (or write a .gif)") \
                    from None
        self.fps = float(fps)
        self.n_frames = 0
        self.n_stored = 0
        self._pending: np.ndarray | None = None     # GIF: the frame waiting for its run to end
        self._pending_start = 0
        self._size: tuple[int, int] | None = None
        self._stack = ExitStack()

    # ------------------------------------------------------------ lifecycle
    def __enter__(self) -> "FrameWriter":
        from pyafx.base.io import atomic_write

        self._fh = self._stack.enter_context(atomic_write(self.path, "wb"))
        if self.ext == ".mp4":
            import av

            self._container = self._stack.enter_context(av.open(self._fh, mode="w", format="mp4"))
            self._stream = None
        return self

    def __exit__(self, exc_type, exc, tb) -> bool:
        if exc_type is not None:
            return bool(self._stack.__exit__(exc_type, exc, tb))   # the temporary file goes
        try:
            self._finish()
        except BaseException as e:
            if not self._stack.__exit__(type(e), e, e.__traceback__):
                raise
            return False
        self._stack.__exit__(None, None, None)
        return False

    def _finish(self) -> None:
        if self.n_frames == 0:
            raise OutputError(f"{self.path}: no frames to write")
        if self.ext == ".gif":
            self._flush_gif()
            self._fh.write(b";")                              # GIF trailer
        else:
            for packet in self._stream.encode():              # flush the encoder
                self._container.mux(packet)

    # ------------------------------------------------------------ frames
    def add(self, frame: np.ndarray) -> None:
        """Write one ``(H, W, 3|4) uint8`` frame (alpha, if any, is dropped)."""
        f = np.asarray(frame)
        if f.ndim != 3 or f.shape[2] not in (3, 4) or f.dtype != np.uint8:
            raise ValueError(f"a frame must be (H, W, 3|4) uint8, got {f.shape} {f.dtype}")
        h, w = f.shape[:2]
        if self._size is None:
            self._size = (w, h)
            self._start(w, h)
        elif self._size != (w, h):
            raise ValueError(f"frame {self.n_frames} is {w}x{h}, the first was {self._size[0]}x{self._size[1]}")
        rgb = np.ascontiguousarray(f[:, :, :3])
        if self.ext == ".gif":
            if self._pending is None or not np.array_equal(rgb, self._pending):
                self._flush_gif()
                self._pending, self._pending_start = rgb.copy(), self.n_frames
        else:
            self._mp4_frame(rgb)
            self.n_stored += 1
        self.n_frames += 1

    def _start(self, w: int, h: int) -> None:
        if self.ext == ".gif":
            # header, logical screen without a global colour table, loop forever
            self._fh.write(b"GIF89a" + struct.pack("<HHBBB", w, h, 0, 0, 0))
            self._fh.write(b"!\xff\x0bNETSCAPE2.0\x03\x01\x00\x00\x00")
        else:
            import av

            codec = "libx264" if "libx264" in av.codecs_available else "mpeg4"
            self._stream = self._container.add_stream(codec, rate=int(round(self.fps)) or 1)
            self._stream.width, self._stream.height = w - w % 2, h - h % 2
            self._stream.pix_fmt = "yuv420p"

    def _flush_gif(self) -> None:
        """Write the pending frame, shown from its first frame to the current one."""
        if self._pending is None:
            return
        from PIL import GifImagePlugin

        from pyafx.media.gif import quantize_frame

        # frame k starts at round(100·k/fps) hundredths: the frame times add up to the
        # animation's length instead of drifting
        end = round(100 * self.n_frames / self.fps)
        start = round(100 * self._pending_start / self.fps)
        pal = quantize_frame(self._pending)          # its own palette, error-diffused
        self._pending = None
        self.n_stored += 1
        for chunk in GifImagePlugin.getdata(pal, duration=10 * max(end - start, 1), include_color_table=True):
            self._fh.write(chunk)

    def _mp4_frame(self, rgb: np.ndarray) -> None:
        import av

        h, w = rgb.shape[:2]
        vf = av.VideoFrame.from_ndarray(np.ascontiguousarray(rgb[:h - h % 2, :w - w % 2]), format="rgb24")
        for packet in self._stream.encode(vf):
            self._container.mux(packet)
