"""Media carried inside an MP4 file, reached from the scene through ``od:N`` URLs.

An ImageTexture or MovieTexture whose ``od:N`` URL names an object descriptor whose
stream is a track of the same file keeps its URL as the file has it (``od:N``, as
``MP4Box -bt`` writes it); the MP4 reader records the track here, keyed by the node,
and :func:`embedded_pixels` decodes it when the texture is drawn: JPEG and PNG image
tracks with Pillow, MPEG-4 Part 2 and H.264 video tracks with PyAV (the frame shown
at the scene's time). Audio tracks are listed by ``pyafx info``, not played.

Examples
--------
>>> embedded_pixels(object(), 0.0) is None     # a node the MP4 reader registered nothing for
True
"""

from __future__ import annotations

import io
import weakref
from dataclasses import dataclass, field

import numpy as np

from pyafx.base.errors import FormatError, PyafxError, ResourceError

#: objectTypeIndication of the media pyafx decodes (14496-1 Table 5).
JPEG, PNG, MPEG4_VISUAL, AVC = 0x6C, 0x6D, 0x20, 0x21
IMAGE_TYPES = {JPEG: "JPEG", PNG: "PNG"}
VIDEO_TYPES = {MPEG4_VISUAL: "MPEG-4 Part 2", AVC: "H.264"}


@dataclass
class EmbeddedStream:
    """A media track of an MP4 file: what decoding it needs."""

    filename: str
    track_id: int
    object_type: int
    samples: list = field(default_factory=list)      # (composition time s, bytes)
    decoder_config: bytes = b""                       # VOL header / avcC record
    frames: list | None = None                        # decoded video frames, in time order

    @property
    def where(self) -> str:
        return f"{self.filename}: track {self.track_id}"


_REGISTRY: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def register(node, stream: EmbeddedStream) -> None:
    """Remember that ``node``'s texture is ``stream`` (a track of the file it came from)."""
    _REGISTRY[node] = stream


def embedded_stream(node) -> EmbeddedStream | None:
    try:
        return _REGISTRY.get(node)
    except TypeError:       # not weak-referenceable: never registered
        return None


def embedded_pixels(node, time_s: float, *, grey: bool = False,
                    max_pixels: int = 1 << 26) -> np.ndarray | None:
    """The pixels of a texture node whose media is a track of its MP4 file (None for any
    other node): ``(H, W, C)`` uint8, VRML order (row 0 = bottom)."""
    st = embedded_stream(node)
    if st is None:
        return None
    if not st.samples:
        raise FormatError(f"{st.where}: the media track has no sample")
    if st.object_type in IMAGE_TYPES:
        return _image(st, grey, max_pixels)
    if st.object_type in VIDEO_TYPES:
        return _video_frame(st, node, time_s, grey, max_pixels)
    raise FormatError(f"{st.where}: object type 0x{st.object_type:02x} is not an image or video "
                      "pyafx decodes (JPEG, PNG, MPEG-4 Part 2, H.264)")


def _image(st: EmbeddedStream, grey: bool, max_pixels: int) -> np.ndarray:
    from PIL import Image

    data = st.samples[0][1]
    try:
        im = Image.open(io.BytesIO(data))
    except Exception as e:
        raise FormatError(f"{st.where}: not a readable {IMAGE_TYPES[st.object_type]} image ({e})") from None
    with im:
        w, h = im.size
        if w * h > max_pixels:
            raise ResourceError(f"{st.where}: image claims {w}x{h} pixels, over the limit of {max_pixels}")
        try:
            mode = "L" if grey else ("RGBA" if "A" in im.mode or "transparency" in im.info else "RGB")
            a = np.asarray(im.convert(mode))
        except (OSError, ValueError, SyntaxError) as e:
            raise FormatError(f"{st.where}: cannot decode the image ({e})") from None
    if a.ndim == 2:
        a = a[:, :, None]
    return np.ascontiguousarray(a[::-1])


def _annex_b(st: EmbeddedStream) -> tuple[str, bytes, list[bytes]]:
    """(codec, extradata, access units as the decoder takes them)."""
    if st.object_type == MPEG4_VISUAL:
        return "mpeg4", st.decoder_config, [d for _, d in st.samples]
    cfg = st.decoder_config
    if len(cfg) < 7:
        raise FormatError(f"{st.where}: the avcC record is missing or short")
    size = (cfg[4] & 3) + 1
    sc = b"\0\0\0\1"
    head, p = [], 6
    n_sps = cfg[5] & 31
    for count_pos in range(2):
        n = n_sps if count_pos == 0 else None
        if count_pos == 1:
            if p >= len(cfg):
                break
            n = cfg[p]
            p += 1
        for _ in range(n):
            ln = int.from_bytes(cfg[p:p + 2], "big")
            head.append(sc + cfg[p + 2:p + 2 + ln])
            p += 2 + ln
    aus = []
    for _, d in st.samples:
        out, q = [], 0
        while q + size <= len(d):
            ln = int.from_bytes(d[q:q + size], "big")
            out.append(sc + d[q + size:q + size + ln])
            q += size + ln
        aus.append(b"".join(out))
    if aus:
        aus[0] = b"".join(head) + aus[0]
    return "h264", b"", aus


def _decode_all(st: EmbeddedStream, max_pixels: int) -> list:
    try:
        import av
    except ImportError:
        raise FormatError(f"{st.where}: decoding an embedded video needs PyAV (pip install av)") from None
    codec, extra, aus = _annex_b(st)
    times = [t for t, _ in st.samples]
    try:
        ctx = av.CodecContext.create(codec, "r")
        if extra:
            ctx.extradata = extra
        frames = []
        data = [(extra + aus[0] if codec == "mpeg4" and extra else aus[0])] + aus[1:] if aus else []
        for i, au in enumerate(data):
            for fr in ctx.decode(av.Packet(au)):
                frames.append(fr)
        for fr in ctx.decode(None):
            frames.append(fr)
    except PyafxError:
        raise
    except Exception as e:      # PyAV raises its own error family
        raise FormatError(f"{st.where}: cannot decode the {VIDEO_TYPES[st.object_type]} video ({e})") from None
    if frames and frames[0].width * frames[0].height > max_pixels:
        raise ResourceError(f"{st.where}: video frames of {frames[0].width}x{frames[0].height} exceed "
                            f"the limit of {max_pixels} pixels")
    # Frames come out in presentation order: pair them with the sorted composition times.
    return list(zip(sorted(times)[:len(frames)], frames))


def _video_frame(st: EmbeddedStream, node, time_s: float, grey: bool, max_pixels: int) -> np.ndarray:
    from pyafx.media.video import _frame_array, movie_position_s

    if st.frames is None:
        st.frames = _decode_all(st, max_pixels)
    if not st.frames:
        raise FormatError(f"{st.where}: no decodable frame")
    duration = st.frames[-1][0] + (st.frames[-1][0] - st.frames[-2][0] if len(st.frames) > 1 else 0.0)
    f = node.decl.fields
    # The movie clock as for a MovieTexture's file (startTime, stopTime, speed, loop);
    # a Background or ImageTexture shows the stream from the scene's start.
    pos = movie_position_s(time_s, duration_s=duration,
                           start_time_s=float(node.get("startTime")) if "startTime" in f else 0.0,
                           stop_time_s=float(node.get("stopTime")) if "stopTime" in f else 0.0,
                           speed=float(node.get("speed")) if "speed" in f else 1.0,
                           loop=bool(node.get("loop")) if "loop" in f else False)
    chosen = st.frames[0][1]
    for t, fr in st.frames:
        if t > pos + 1e-9:
            break
        chosen = fr
    return _frame_array(chosen, grey)


__all__ = ["EmbeddedStream", "register", "embedded_stream", "embedded_pixels", "IMAGE_TYPES", "VIDEO_TYPES"]
