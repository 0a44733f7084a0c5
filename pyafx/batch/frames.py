"""An animation's frames as Dask tasks (``pyafx animate --frames-on-cluster``).

The client plans the frames (:func:`pyafx.pipeline.animation.frame_plan`: count, options,
orbit camera), workers render them — each worker loads the scene once and keeps one
texture cache for all its frames, as the serial command does — and the client writes
them in order as they arrive (:class:`pyafx.media.frames.FrameWriter`). At most a
few frames per worker are in flight or waiting for an earlier one, so memory does not
grow with the frame count; the file appears, atomically, when complete. Each frame is
exactly the frame :func:`pyafx.pipeline.animation.animate` renders.
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path

__all__ = ["animate", "render_frame"]

#: Per worker process: the last scene loaded, its key and its texture cache.
_WORKER_SCENE: dict = {}


def render_frame(scene_path: str, allow_outside, plan, i: int, gif: bool = False):
    """On a worker: frame ``i`` of ``plan`` (the scene loaded once per worker) and, for
    a GIF, its quantized form (the costly part of writing it), so that the client
    only writes."""
    from pyafx.batch.tasks import _load

    st = os.stat(scene_path)
    key = (scene_path, st.st_mtime_ns, st.st_size, str(allow_outside))
    if _WORKER_SCENE.get("key") != key:
        _WORKER_SCENE.update(key=key, scene=_load(scene_path, allow_outside), cache={})
    frame = plan.frame(_WORKER_SCENE["scene"], i, _WORKER_SCENE["cache"])
    if not gif:
        return frame, None
    from pyafx.media.gif import quantize_frame

    return frame, quantize_frame(frame)


def animate(scene_path: str | Path, output: str | Path, *, duration_s: float | None = None, fps: int = 12,
            orbit: bool = False, max_frames: int | None = None, scheduler: str | None = None,
            workers: int | None = None, retries: int = 2, progress: bool = False,
            allow_outside=False, **render_options) -> int:
    """Render the scene file's animation with its frames as Dask tasks; returns the frame
    count. Arguments as :func:`pyafx.pipeline.animation.animate`, plus where it runs
    (:func:`pyafx.batch.run`'s ``scheduler``, ``workers``, ``retries``).

    Examples
    --------
    >>> import tempfile, os
    >>> d = tempfile.mkdtemp(); src = os.path.join(d, "a.wrl")
    >>> _ = open(src, "w").write('#VRML V2.0 utf8\\nShape { geometry Box { } }')
    >>> animate(src, os.path.join(d, "a.gif"), duration_s=0.5, fps=4, size=(16, 16),
    ...         workers=1)                               # doctest: +SKIP
    2
    """
    from pyafx.batch.cluster import _need_dask

    _need_dask()        # a clear error, not an ImportError, without dask[distributed]
    from distributed import as_completed

    from pyafx.pipeline.animation import frame_plan
    from pyafx.media.frames import FrameWriter
    from pyafx.batch.cluster import check_workers, connect, dashboard
    from pyafx.batch.progress import Display
    from pyafx.batch.tasks import _load

    scene_path = str(Path(scene_path).resolve())
    output = Path(output).resolve()
    scene = _load(scene_path, allow_outside)
    for msg in scene.warnings:         # the workers read the same scene: say it once, here
        warnings.warn(msg)
    plan = frame_plan(scene, output, duration_s=duration_s, fps=fps, orbit=orbit, max_frames=max_frames,
                      allow_outside=allow_outside, **render_options)
    display = Display(plan.n, "frames", enabled=progress)
    with connect(scheduler, workers, retries) as client:
        info = check_workers(client, [scene_path], str(output.parent))
        threads = sum(client.nthreads().values()) or 1
        link = dashboard(client)
        display.note(f"{plan.n} frame(s) on {len(info)} worker(s) of {scheduler or 'a LocalCluster'}"
                     + (f"; dashboard {link}" if link else ""))
        cold = sum(1 for v in info.values() if not v["cached"])
        display.note("numba kernels compile once per worker on first use, then load from the cache"
                     + (f" ({cold} worker(s) have none cached yet)" if cold else ""))
        gif = output.suffix.lower() == ".gif"
        window = 2 * threads + 2          # frames in flight or waiting: bounds the client's memory
        submitted = 0
        ac = as_completed()

        live: dict[str, tuple[object, int]] = {}     # key → (future, frame index)

        def submit() -> None:
            nonlocal submitted
            f = client.submit(render_frame, scene_path, allow_outside, plan, submitted, gif,
                              retries=retries, pure=False)
            live[f.key] = (f, submitted)
            ac.add(f)
            submitted += 1

        for _ in range(min(window, plan.n)):
            submit()
        waiting: dict[int, object] = {}
        next_i = 0
        with FrameWriter(output, fps=fps) as writer, display:
            try:
                for f in ac:
                    i = live.pop(f.key)[1]
                    waiting[i] = f.result()          # a frame's error stops the animation
                    f.release()
                    while next_i in waiting:
                        writer.add(*waiting.pop(next_i))
                        next_i += 1
                        display.update(finished=1)
                        if submitted < plan.n:
                            submit()
            except BaseException:
                client.cancel([f for f, _ in live.values()])
                raise
    return plan.n

