"""Frames over time → animated GIF (Pillow) or MP4 (PyAV, optional).

Every frame goes through :func:`pyafx.pipeline.render_scene.render` with one texture cache
shared by all frames; the orbit's camera and centre come from one
:func:`pyafx.pipeline.prepare.prepare` at t = 0 (its drawn bounds), using that same cache.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pyafx.base.errors import RenderError
from pyafx.scene.scene import Scene


def animation_length_s(scene: Scene) -> float:
    """How long the scene's animation lasts: last timed command + 1 s, weight tracks, or 2 s."""
    from pyafx.scene.timeline import duration_s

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

    from pyafx.base.geometry import rotation_from_matrix, rotation_matrix

    R = rotation_matrix((0, 1, 0, angle_rad))
    eye = np.asarray(scene_camera.position, np.float64) - center
    new_eye = center + R @ eye
    new_R = R @ scene_camera.rotation
    return replace(scene_camera, position=tuple(new_eye), orientation=tuple(rotation_from_matrix(new_R)))


def animate(scene: Scene, output, *, duration_s: float | None = None, fps: int = 12, orbit: bool = False,
            progress: bool = False, max_frames: int | None = None, **render_options) -> int:
    """Render ``scene`` from t = 0 to ``duration_s`` and write a GIF or MP4; returns the frame count.

    Frames are written as they are rendered (:class:`pyafx.media.frames.FrameWriter`),
    so memory does not grow with the frame count; the file appears only when complete.

    Parameters
    ----------
    duration_s : float, optional
        Default: the scene's animation length (:func:`animation_length_s`).
    fps : int
    orbit : bool
        Circle the camera once around the scene.
    progress : bool
        A progress bar with the time remaining, on stderr.
    max_frames : int, optional
        Refuse animations of more frames (default :data:`pyafx.base.budget.DEFAULT_MAX_FRAMES`).
    **render_options
        As :func:`pyafx.render` (``size``, ``camera``, ``background``, ``max_memory`` ...).

    Examples
    --------
    >>> import pyafx, tempfile, os
    >>> s = pyafx.loads('#VRML V2.0 utf8\\nShape { geometry Box { } }')
    >>> out = os.path.join(tempfile.mkdtemp(), "a.gif")
    >>> animate(s, out, duration_s=0.25, fps=8, size=(16, 16))
    2
    """
    from pyafx.base.budget import DEFAULT_MAX_FRAMES, Budget
    from pyafx.media.frames import FrameWriter
    from pyafx.pipeline.render_scene import render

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
    if not (dur > 0 and np.isfinite(dur)):
        raise RenderError(f"duration must be a positive number of seconds, got {dur}")
    if render_options.get("background") is None:
        render_options["background"] = "scene"     # a file shows the Background, else black
    budget = Budget.of(render_options.get("max_memory"))
    render_options["max_memory"] = budget
    limit = DEFAULT_MAX_FRAMES if max_frames is None else int(max_frames)
    n = max(1, int(round(dur * fps)))
    if n > limit:
        raise RenderError(f"{n} frames ({dur:g} s at {fps} fps) is over the frame limit of {limit}; raise it "
                          f"with {budget.name('--max-frames', 'max_frames=')}, or shorten "
                          f"{budget.name('--duration', 'duration_s=')} / lower {budget.name('--fps', 'fps=')}")
    cache: dict = {}       # decoded textures shared by all frames
    render_options = dict(render_options, texture_cache=cache)
    base_cam = center = None
    if orbit:
        from pyafx.pipeline.prepare import prepare

        from pyafx.pipeline.render_scene import default_size

        size = render_options.get("size") or default_size(
            scene, camera=render_options.get("camera"), viewpoint=render_options.get("viewpoint"))
        first = prepare(scene, 0.0, size=size, camera=render_options.get("camera"),
                        viewpoint=render_options.get("viewpoint"),
                        allow_outside=render_options.get("allow_outside", False), texture_cache=cache)
        base_cam, bb = first.camera, first.bounds
        # orbit around the centre of what is drawn
        center = (np.asarray(bb[0]) + np.asarray(bb[1])) / 2 if bb is not None else np.zeros(3)

    def frame(i: int) -> np.ndarray:
        t = i / fps
        opts = dict(render_options)
        if orbit:
            opts["camera"] = orbit_camera(base_cam, center, 2 * np.pi * i / n)
            opts.pop("viewpoint", None)
        img = render(scene, time_s=t, **opts)
        return (np.clip(np.asarray(img), 0, 1) * 255 + 0.5).astype(np.uint8)

    with FrameWriter(out, fps=fps) as writer:
        # the first frame before the progress bar: a bad camera or viewpoint is then one
        # error line, not a half-drawn bar followed by the error
        writer.add(frame(0))
        if progress and n > 1:
            from rich.console import Console
            from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn,
                                       TimeElapsedColumn, TimeRemainingColumn)

            columns = (TextColumn("rendering"), BarColumn(), MofNCompleteColumn(), TextColumn("frames"),
                       TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn())
            with Progress(*columns, console=Console(stderr=True), transient=True) as bar:
                task = bar.add_task("frames", total=n, completed=1)
                for i in range(1, n):
                    writer.add(frame(i))
                    bar.advance(task)
        else:
            for i in range(1, n):
                writer.add(frame(i))
    return n
