"""Frames over time → animated GIF (Pillow) or MP4 (PyAV, optional)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import RenderError
from ..scene.scene import Scene


def animation_length_s(scene: Scene) -> float:
    """How long the scene's animation lasts: last timed command + 1 s, weight tracks, or 2 s."""
    from ..scene.timeline import duration_s

    t = 0.0
    if scene.commands:
        t = max(b.time_ms for b in scene.commands) / 1000.0 + 1.0
    try:
        t = max(t, duration_s(scene))
    except Exception:  # no tracks
        pass
    return t if t > 0 else 2.0


def orbit_camera(scene_camera, center, angle_rad: float):
    """The camera rotated by ``angle_rad`` about the vertical axis through ``center``."""
    from dataclasses import replace

    from ..geometry import rotation_from_matrix, rotation_matrix

    R = rotation_matrix((0, 1, 0, angle_rad))
    eye = np.asarray(scene_camera.position, np.float64) - center
    new_eye = center + R @ eye
    new_R = R @ scene_camera.rotation
    return replace(scene_camera, position=tuple(new_eye), orientation=tuple(rotation_from_matrix(new_R)))


def animate(scene: Scene, output, *, duration_s: float | None = None, fps: int = 12, orbit: bool = False,
            progress: bool = False, **render_options) -> int:
    """Render ``scene`` from t = 0 to ``duration_s`` and write a GIF or MP4; returns the frame count.

    Examples
    --------
    >>> import pyafx, tempfile, os
    >>> s = pyafx.loads('#VRML V2.0 utf8\\nShape { geometry Box { } }')
    >>> out = os.path.join(tempfile.mkdtemp(), "a.gif")
    >>> animate(s, out, duration_s=0.25, fps=8, size=(16, 16))
    2
    """
    from ..io import atomic_write
    from .scene import render

    out = Path(output)
    ext = out.suffix.lower()
    if ext not in (".gif", ".mp4"):
        raise RenderError(f"{out}: pyafx animate writes .gif or .mp4")
    if ext == ".mp4":
        try:
            import av  # noqa: F401
        except ImportError:
            raise RenderError("writing MP4 needs PyAV: pip install 'pyafx[video]' (or write a .gif)") from None
    dur = animation_length_s(scene) if duration_s is None else float(duration_s)
    if not dur > 0:
        raise RenderError(f"duration must be positive, got {dur}")
    n = max(1, int(round(dur * fps)))
    cache: dict = {}       # decoded textures shared by all frames
    render_options = dict(render_options, texture_cache=cache)
    base_cam = center = None
    if orbit:
        from .scene import choose_camera, scene_bounds

        opts = {k: render_options.get(k) for k in ("camera", "viewpoint")}
        size = render_options.get("size") or (512, 512)
        base_cam = choose_camera(scene, size, allow_outside=render_options.get("allow_outside", False), **opts)
        # orbit around the centre of what is drawn: DIBR samples, else the geometry's bounds
        from ..dibr import decode
        from ..scene.bounds import scene_bounds as geometry_bounds

        surf = decode(scene, 0.0, allow_outside=render_options.get("allow_outside", False),
                      base_dir=scene.base_dir)
        bb = scene_bounds([], [surf]) if len(surf) else geometry_bounds(scene)
        center = (np.asarray(bb[0]) + np.asarray(bb[1])) / 2 if bb is not None else np.zeros(3)
    frames = []

    def frame(i: int) -> np.ndarray:
        t = i / fps
        opts = dict(render_options)
        if orbit:
            opts["camera"] = orbit_camera(base_cam, center, 2 * np.pi * i / n)
            opts.pop("viewpoint", None)
        img = render(scene, time_s=t, **opts)
        return (np.clip(np.asarray(img), 0, 1) * 255 + 0.5).astype(np.uint8)

    # the first frame before the progress bar: a bad camera or viewpoint is then one
    # error line, not a half-drawn bar followed by the error
    frames.append(frame(0))
    if progress:
        from rich.progress import Progress

        with Progress() as bar:
            task = bar.add_task(f"rendering {n} frames", total=n, completed=1)
            for i in range(1, n):
                frames.append(frame(i))
                bar.advance(task)
    else:
        frames += [frame(i) for i in range(1, n)]
    if ext == ".gif":
        from PIL import Image

        ims = [Image.fromarray(f[:, :, :3]) for f in frames]
        with atomic_write(out, "wb") as fh:
            ims[0].save(fh, format="GIF", save_all=True, append_images=ims[1:],
                        duration=int(round(1000 / fps)), loop=0)
    else:
        _write_mp4(out, frames, fps)
    return n


def _write_mp4(out: Path, frames: list[np.ndarray], fps: int) -> None:
    import av

    from ..io import atomic_write

    with atomic_write(out, "wb") as fh:
        with av.open(fh, mode="w", format="mp4") as container:
            stream = container.add_stream("libx264" if "libx264" in av.codecs_available else "mpeg4", rate=fps)
            h, w = frames[0].shape[:2]
            stream.width, stream.height = w - w % 2, h - h % 2
            stream.pix_fmt = "yuv420p"
            for f in frames:
                vf = av.VideoFrame.from_ndarray(np.ascontiguousarray(f[:h - h % 2, :w - w % 2, :3]), format="rgb24")
                for packet in stream.encode(vf):
                    container.mux(packet)
            for packet in stream.encode():
                container.mux(packet)
