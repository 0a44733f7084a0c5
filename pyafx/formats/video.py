"""MovieTexture frames for animated DIBR (docs/standard.md §2.2: depth still + texture movie,
depth movie + texture still, both movies, or a movie whose alpha carries depth).

A MovieTexture url names either

* a **video file** (any container/codec FFmpeg reads), decoded with PyAV — the
  optional ``video`` extra (``pip install av``); or
* an **image sequence**: a url with one printf-style integer field, e.g.
  ``"frames/depth_%04d.png"``, optionally followed by ``#fps=N`` (default
  :data:`DEFAULT_SEQUENCE_FPS`). Frames are numbered consecutively from 0 or from
  1 (whichever exists); the first missing number ends the sequence. Each frame is
  an ordinary image file (16-bit PNG keeps 16-bit depth, which lossy video cannot);
  every frame path passes the same security checks as an ImageTexture url.

The frame shown at scene time ``t`` follows VRML97 MovieTexture semantics
(:func:`movie_position_s`).
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

from pyafx.base.errors import AccessError, FormatError, PyafxError, ResourceError
from pyafx.media.images import DEFAULT_MAX_PIXELS, load_image, resolve_url

#: Frame rate of an image sequence whose url has no ``#fps=N``.
DEFAULT_SEQUENCE_FPS = 25.0
#: Longest image sequence searched for (frames).
MAX_SEQUENCE_FRAMES = 1 << 20

_FIELD = re.compile(r"%0?(\d*)d")
_FPS = re.compile(r"#fps=([0-9]*\.?[0-9]+)$")


def movie_position_s(time_s: float, *, start_time_s: float, stop_time_s: float, speed: float,
                     loop: bool, duration_s: float) -> float:
    """Position in the movie (seconds from its first frame) shown at scene time ``time_s``.

    VRML97 MovieTexture: before ``startTime`` the movie is inactive and shows its
    first frame (its last for negative ``speed``); it plays from ``startTime`` at
    ``speed`` (negative: backwards from the end), wrapping when ``loop`` is TRUE;
    it stops at ``stopTime`` when that is later than ``startTime``, or, without
    ``loop``, at the end; a stopped movie keeps showing the frame it stopped on.
    ``speed = 0`` holds the first frame.

    Examples
    --------
    >>> kw = dict(start_time_s=1.0, stop_time_s=0.0, speed=1.0, duration_s=2.0)
    >>> [movie_position_s(t, loop=False, **kw) for t in (0.0, 1.5, 9.0)]
    [0.0, 0.5, 2.0]
    >>> movie_position_s(4.5, loop=True, **kw)
    1.5
    >>> movie_position_s(1.5, loop=False, start_time_s=1.0, stop_time_s=0.0, speed=-1.0,
    ...                  duration_s=2.0)
    1.5
    """
    dur = max(float(duration_s), 0.0)
    if speed == 0.0 or dur == 0.0:
        return 0.0
    if time_s < start_time_s:
        return 0.0 if speed > 0 else dur
    t = time_s
    if stop_time_s > start_time_s:
        t = min(t, stop_time_s)
    played = (t - start_time_s) * abs(speed)
    if loop:
        played = math.fmod(played, dur)
    else:
        played = min(played, dur)
    return played if speed > 0 else dur - played


def _frame_index(position_s: float, fps: float, n_frames: int) -> int:
    # a position exactly on a frame boundary shows that frame (tolerance: float noise)
    return int(min(max(math.floor(position_s * fps + 1e-6), 0), n_frames - 1))


# ------------------------------------------------------------ image sequences
def is_sequence_url(url: str) -> bool:
    """Does ``url`` name an image sequence (one ``%d`` / ``%04d`` field)?

    Examples
    --------
    >>> is_sequence_url("frames/d_%04d.png#fps=30"), is_sequence_url("movie.mp4")
    (True, False)
    """
    return len(_FIELD.findall(url.split("#", 1)[0])) == 1


def _sequence(url: str, base_dir: Path, allow_outside: bool):
    """``(path_of(k), first, count, fps)`` of an image-sequence url."""
    m = _FPS.search(url)
    fps = float(m.group(1)) if m else DEFAULT_SEQUENCE_FPS
    pattern = url[:m.start()] if m else url.split("#", 1)[0]
    if fps <= 0:
        raise FormatError(f"image sequence {url!r}: fps must be positive")

    def path(k: int) -> Path:
        return resolve_url(_FIELD.sub(lambda mm: f"{k:0{mm.group(1) or 0}d}", pattern), base_dir,
                           allow_outside=allow_outside)

    first = next((k for k in (0, 1) if path(k).is_file()), None)
    if first is None:
        raise FormatError(f"image sequence {url!r}: neither frame 0 nor frame 1 exists "
                          f"({path(0)})")
    # frames are consecutive: grow a bracket, then bisect for the first missing one
    hi = 1
    while hi < MAX_SEQUENCE_FRAMES and path(first + hi).is_file():
        hi *= 2
    lo = hi // 2
    hi = min(hi, MAX_SEQUENCE_FRAMES)
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if path(first + mid).is_file():
            lo = mid
        else:
            hi = mid
    count = lo + 1 if path(first + lo).is_file() else lo
    return path, first, count, fps


# ---------------------------------------------------------------- video files
def _av():
    try:
        import av  # noqa: F401
    except ImportError:
        raise FormatError("decoding a video MovieTexture needs PyAV (pip install av, or the "
                          "'video' extra); an image sequence url such as 'frames/d_%04d.png' "
                          "works without it") from None
    return av


def _video_frame(path: Path, position_s: float, grey: bool, max_pixels: int) -> np.ndarray:
    av = _av()
    try:
        with av.open(str(path)) as container:
            if not container.streams.video:
                raise FormatError(f"{path}: no video stream")
            st = container.streams.video[0]
            w, h = st.codec_context.width, st.codec_context.height
            if w * h > max_pixels:
                raise ResourceError(f"{path}: video frames of {w}x{h} exceed the limit of "
                                    f"{max_pixels} pixels")
            tb = float(st.time_base) if st.time_base else 0.0
            if position_s > 0 and tb > 0:
                container.seek(int(position_s / tb), stream=st, backward=True, any_frame=False)
            chosen = None
            for frame in container.decode(st):
                ft = frame.time if frame.time is not None else 0.0
                if chosen is not None and ft > position_s + 1e-6:
                    break
                chosen = frame
            if chosen is None:
                raise FormatError(f"{path}: no decodable frame")
            return _frame_array(chosen, grey)
    except PyafxError:
        raise
    except Exception as e:  # PyAV raises its own error family
        raise FormatError(f"{path}: cannot decode video ({e})") from None


def _video_info(path: Path) -> tuple[float, float]:
    """(duration_s, fps) of the first video stream."""
    av = _av()
    try:
        with av.open(str(path)) as container:
            st = container.streams.video[0]
            fps = float(st.average_rate or st.guessed_rate or DEFAULT_SEQUENCE_FPS)
            if st.duration and st.time_base:
                dur = float(st.duration * st.time_base)
            elif container.duration:
                dur = container.duration / 1e6
            else:
                dur = (st.frames or 1) / fps
            return dur, fps
    except Exception as e:
        raise FormatError(f"{path}: cannot read video ({e})") from None


def _frame_array(frame, grey: bool) -> np.ndarray:
    """Decoded frame → (H, W, C) uint8/uint16, VRML order (row 0 = bottom)."""
    comps = frame.format.components
    deep = max(c.bits for c in comps) > 8
    alpha = any(getattr(c, "is_alpha", False) for c in comps)
    if grey:
        fmt = "gray16le" if deep else "gray"
    elif alpha:
        fmt = "rgba64le" if deep else "rgba"
    else:
        fmt = "rgb48le" if deep else "rgb24"
    a = frame.to_ndarray(format=fmt)
    if a.ndim == 2:
        a = a[:, :, None]
    return np.ascontiguousarray(a[::-1])


# --------------------------------------------------------------------- public
def movie_frame(node, base_dir: Path | str, time_s: float, *, grey: bool,
                allow_outside: bool = False, max_pixels: int = DEFAULT_MAX_PIXELS) -> np.ndarray:
    """The MovieTexture frame at scene time ``time_s``, as an image array.

    Parameters
    ----------
    node : Node
        A MovieTexture (url, startTime, stopTime, speed, loop).
    grey : bool
        Decode video to grey (a depth movie) rather than colour.

    Returns
    -------
    (H, W, C) uint8 or uint16
        VRML order (row 0 = bottom), like :func:`pyafx.media.images.load_image`.

    Examples
    --------
    >>> import tempfile, numpy as np, pyafx
    >>> from pyafx.media.images import save_image
    >>> d = tempfile.mkdtemp()
    >>> for k in range(3):
    ...     save_image(f"{d}/f_{k:02d}.png", np.full((1, 1, 1), 10 * k, np.uint8))
    >>> mt = pyafx.Node("MovieTexture", url=["f_%02d.png#fps=1"], loop=True)
    >>> int(movie_frame(mt, d, 4.2, grey=True)[0, 0, 0])    # 4.2 s mod 3 s -> frame 1
    10
    """
    base_dir = Path(base_dir)
    urls = list(node.get("url"))
    if not urls:
        raise FormatError("the url field is empty")
    problems = []
    kw = dict(start_time_s=float(node.get("startTime")), stop_time_s=float(node.get("stopTime")),
              speed=float(node.get("speed")), loop=bool(node.get("loop")))
    for url in urls:
        try:
            if is_sequence_url(url):
                path_of, first, count, fps = _sequence(url, base_dir, allow_outside)
                pos = movie_position_s(time_s, duration_s=count / fps, **kw)
                return load_image(path_of(first + _frame_index(pos, fps, count)),
                                  max_pixels=max_pixels)
            p = resolve_url(url.split("#", 1)[0], base_dir, allow_outside=allow_outside)
            if not p.is_file():
                problems.append(f"{url!r}: no such file in {base_dir}")
                continue
            if p.suffix.lower() in (".png", ".jpg", ".jpeg", ".bmp", ".gif", ".tif", ".tiff"):
                return load_image(p, max_pixels=max_pixels)     # a still: every time, one frame
            dur, fps = _video_info(p)
            pos = movie_position_s(time_s, duration_s=dur, **kw)
            # the last frame starts one frame before the end
            return _video_frame(p, min(pos, max(dur - 1.0 / fps, 0.0)), grey, max_pixels)
        except AccessError as e:
            problems.append(e.message)
    raise FormatError("cannot load any URL: " + "; ".join(problems))
