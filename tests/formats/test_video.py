"""Animated DIBR: MovieTexture in texture / depth, all four cases of the standard."""

from __future__ import annotations

import numpy as np
import pytest

import pyafx
import pyafx.dibr
from pyafx.media.video import movie_position_s
from pyafx.media.images import save_image

N = pyafx.Node
W, H, FPS, FRAMES = 8, 6, 10, 5
NEAR, FAR = 1.0, 11.0


def plane_z(d: int, d_max: int) -> float:
    """z of a DepthImageV2 at z = 20 looking down −Z, for depth value d (AMD1-2)."""
    return 20.0 - (NEAR + (1 - (d - 1) / (d_max - 1)) * (FAR - NEAR))


def depth_of_frame(k: int) -> int:
    return 40 * k + 50


def write_video(path, frames, codec, pix_fmt):
    av = pytest.importorskip("av", reason="PyAV (the 'video' extra) is not installed")
    with av.open(str(path), "w") as c:
        st = c.add_stream(codec, rate=FPS)
        st.width, st.height, st.pix_fmt = W, H, pix_fmt
        for f in frames:
            for p in st.encode(av.VideoFrame.from_ndarray(f, format=pix_fmt)):
                c.mux(p)
        for p in st.encode():
            c.mux(p)


def scene_with(tmp_path, texture, depth):
    di = N("DepthImageV2", position=(0, 0, 20), fieldOfView=(2, 2), nearPlane=NEAR, farPlane=FAR,
           diTexture=N("SimpleTextureV2", texture=texture, depth=depth))
    return pyafx.Scene(roots=[N("Group", children=[di])], path=tmp_path / "anim.bt")


def grey_frames():
    return [np.full((H, W), depth_of_frame(k), np.uint8) for k in range(FRAMES)]


def colour_frames():
    return [np.full((H, W, 3), 30 * k + 10, np.uint8) for k in range(FRAMES)]


@pytest.mark.parametrize("case", ["depth still + texture movie", "depth movie + texture still",
                                  "both movies", "alpha movie"])
@pytest.mark.parametrize("source", ["sequence", "video"])
def test_four_cases(case, source, tmp_path):
    if source == "video":
        pytest.importorskip("av", reason="PyAV (the 'video' extra) is not installed")

    def movie(name, frames, grey):
        if source == "sequence":
            for k, f in enumerate(frames):
                save_image(tmp_path / f"{name}_{k:03d}.png", f, vrml_order=False)
            url = f"{name}_%03d.png#fps={FPS}"
        else:
            # lossless codecs: ffv1 (grey, Matroska), png (colour, QuickTime)
            url = f"{name}.mkv" if grey else f"{name}.mov"
            fmt = "gray" if grey else ("rgba" if frames[0].shape[-1] == 4 else "rgb24")
            write_video(tmp_path / url, frames, "ffv1" if grey else "png", fmt)
        return N("MovieTexture", url=[url], loop=True, startTime=1.0)

    save_image(tmp_path / "still_d.png", np.full((H, W, 1), 200, np.uint8))
    save_image(tmp_path / "still_t.png", np.full((H, W, 3), 99, np.uint8))
    still_d = N("ImageTexture", url=["still_d.png"])
    still_t = N("ImageTexture", url=["still_t.png"])
    if case == "depth still + texture movie":
        scene = scene_with(tmp_path, movie("tex", colour_frames(), False), still_d)
    elif case == "depth movie + texture still":
        scene = scene_with(tmp_path, still_t, movie("dep", grey_frames(), True))
    elif case == "both movies":
        scene = scene_with(tmp_path, movie("tex", colour_frames(), False),
                           movie("dep", grey_frames(), True))
    else:
        rgba = [np.dstack([c, g[..., None]]) for c, g in zip(colour_frames(), grey_frames())]
        scene = scene_with(tmp_path, movie("tex", rgba, False), None)

    # startTime 1 s, 10 fps, 5 frames, loop: t = 1.25 s -> frame 2; t = 1.75 -> frame 2 again
    for t, k in ((0.0, 0), (1.25, 2), (1.42, 4), (1.75, 2)):
        s = pyafx.dibr.decode(scene, time_s=t)
        assert len(s) == W * H
        if "depth movie" in case or case in ("both movies", "alpha movie"):
            np.testing.assert_allclose(s.positions[:, 2], plane_z(depth_of_frame(k), 255), atol=1e-4)
        else:
            np.testing.assert_allclose(s.positions[:, 2], plane_z(200, 255), atol=1e-4)
        if case == "depth movie + texture still":
            np.testing.assert_allclose(s.colors[:, 0], 99 / 255, atol=1e-6)
        else:
            np.testing.assert_allclose(s.colors[:, 0], (30 * k + 10) / 255, atol=1e-6)
            np.testing.assert_allclose(s.colors[:, 3], 1.0)


def test_sixteen_bit_depth_sequence(tmp_path):
    for k in range(3):
        save_image(tmp_path / f"d{k}.png", np.full((H, W, 1), 1000 * (k + 1), np.uint16))
    depth = N("MovieTexture", url=["d%d.png"], speed=2.0)      # default 25 fps
    s = pyafx.dibr.decode(scene_with(tmp_path, None, depth), time_s=1.0 / 25)   # 2 frames in
    np.testing.assert_allclose(s.positions[:, 2], plane_z(3000, 65535), atol=1e-4)


@pytest.mark.parametrize("t, kw, expected", [
    (0.5, dict(), 0.0),                                   # before startTime: first frame
    (1.5, dict(), 0.5),
    (9.0, dict(), 2.0),                                   # no loop: stays on the last frame
    (4.5, dict(loop=True), 1.5),                          # loop wraps
    (1.5, dict(speed=2.0), 1.0),
    (1.5, dict(speed=-1.0), 1.5),                         # backwards from the end
    (0.0, dict(speed=-1.0), 2.0),                         # inactive, negative speed: last frame
    (5.0, dict(loop=True, stop_time_s=2.25), 1.25),       # stopped: keeps the frame it stopped on
    (5.0, dict(speed=0.0), 0.0),
])
def test_movie_time_semantics(t, kw, expected):
    args = dict(start_time_s=1.0, stop_time_s=0.0, speed=1.0, loop=False, duration_s=2.0)
    args.update(kw)
    assert movie_position_s(t, **args) == pytest.approx(expected)


def test_missing_sequence_and_no_av(tmp_path, monkeypatch):
    depth = N("MovieTexture", url=["none_%04d.png"])
    with pytest.raises(pyafx.PyafxError, match="neither frame 0 nor frame 1") as e:
        pyafx.dibr.decode(scene_with(tmp_path, None, depth))
    assert e.value.path.endswith("SimpleTextureV2.depth")
    (tmp_path / "m.mp4").write_bytes(b"not a video")
    import builtins

    real_import = builtins.__import__

    def no_av(name, *a, **k):
        if name == "av":
            raise ImportError("no av")
        return real_import(name, *a, **k)

    monkeypatch.setattr(builtins, "__import__", no_av)
    with pytest.raises(pyafx.PyafxError, match="pip install av"):
        pyafx.dibr.decode(scene_with(tmp_path, None, N("MovieTexture", url=["m.mp4"])))
