"""Media files remuxed into MP4 without re-encoding (PyAV), for the BIFS writer to take
their track: MP3 / AAC audio, raw H.264 / HEVC / MPEG-4 Part 2 video, or any stream
FFmpeg demuxes and its MP4 muxer takes.

A raw video elementary stream has no timestamps: its frames get ``n / frame rate`` (the
rate FFmpeg guesses, else 25 fps), as MP4Box's import gives them.

Examples
--------
>>> remux_to_mp4("no/such/file.aac")
Traceback (most recent call last):
pyafx.base.errors.ResourceError: no/such/file.aac: cannot remux: No such file or directory
"""

from __future__ import annotations

import io
from fractions import Fraction
from pathlib import Path

from pyafx.base.errors import ResourceError


def remux_to_mp4(path: Path | str) -> bytes:
    """The first audio or video stream of ``path`` as an MP4 file in memory (packets copied)."""
    try:
        import av
    except ImportError:      # pragma: no cover - PyAV is a dependency
        raise ResourceError(f"{path}: cannot remux: PyAV is not installed") from None
    buf = io.BytesIO()
    try:
        with av.open(str(path)) as src:
            s = next((st for st in src.streams if st.type in ("video", "audio")), None)
            if s is None:
                raise ResourceError(f"{path}: cannot remux: no audio or video stream")
            out = av.open(buf, "w", format="mp4")
            o = out.add_stream_from_template(s)
            rate = None
            if s.type == "video":
                rate = getattr(s, "average_rate", None) or getattr(s, "guessed_rate", None) or Fraction(25)
            tb = s.time_base or Fraction(1, 90000)
            n = 0
            for pkt in src.demux(s):
                if pkt.size == 0:
                    continue
                if pkt.pts is None and rate:
                    pkt.pts = pkt.dts = int(round(n / rate / tb))
                    pkt.time_base = tb
                n += 1
                pkt.stream = o
                out.mux(pkt)
            out.close()
    except ResourceError:
        raise
    except (OSError, ValueError, av.error.FFmpegError) as e:
        why = getattr(e, "strerror", None) or str(e)
        raise ResourceError(f"{path}: cannot remux: {why}") from None
    return buf.getvalue()


__all__ = ["remux_to_mp4"]
