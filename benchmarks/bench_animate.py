"""Animation speed: ``python -m benchmarks.bench_animate [--frames 12] [--size 128] [--repeat 3]``.

Renders the bundled ``examples/dibr_boxtexture_torus.bt`` (six SimpleTextureV2
views, 18 PNGs) as an orbit GIF with :func:`pyafx.pipeline.animation.animate` and prints
frames per second. Then the same orbit frames through ``pyafx.render`` with one
texture cache, and, as the baseline measured in the same run, with a fresh cache
per frame (what every frame did before one cache was shared by the mesh textures
and the DIBR loader: re-read the 18 PNGs). Also prints how many PNG files each opens.

``--against PATH`` measures another checkout's ``pyafx`` too, alternating with this
one (``--rounds``), for before/after figures across commits on a shared machine.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def _count_png_opens(fn) -> int:
    """How many times ``fn`` opens a .png file (Pillow and our readers use open())."""
    import builtins

    n = [0]
    real_open, real_path_open = builtins.open, Path.open

    def b_open(file, *a, **k):
        n[0] += str(file).lower().endswith(".png")
        return real_open(file, *a, **k)

    def p_open(self, *a, **k):
        n[0] += self.suffix.lower() == ".png"
        return real_path_open(self, *a, **k)

    builtins.open, Path.open = b_open, p_open
    try:
        fn()
    finally:
        builtins.open, Path.open = real_open, real_path_open
    return n[0]


def _measure(frames: int, size: int, repeat: int) -> float:
    """Print the figures; return animate's frames per second."""
    import warnings

    import pyafx
    import pyafx.dibr
    from pyafx.examples import EXAMPLES_DIR

    warnings.simplefilter("ignore", DeprecationWarning)
    try:
        from pyafx.pipeline.animation import animate, orbit_camera
        from pyafx.pipeline.prepare import choose_camera
    except ImportError:                      # a checkout from before pyafx/pipeline/animation.py
        from pyafx.pipeline.animation import animate, orbit_camera
        from pyafx.render.scene import choose_camera
    scene = pyafx.load(EXAMPLES_DIR / "dibr_boxtexture_torus.bt")
    out = Path(tempfile.mkdtemp()) / "torus.gif"
    fps = 12
    surf = pyafx.dibr.decode(scene)
    centre = (surf.positions.min(axis=0) + surf.positions.max(axis=0)) / 2
    cam = choose_camera(scene, (size, size))
    cams = [orbit_camera(cam, centre, 2 * np.pi * i / frames) for i in range(frames)]

    def animation():
        animate(scene, out, duration_s=frames / fps, fps=fps, orbit=True, size=(size, size))

    def frames_with(cache_per_frame: bool):
        shared: dict = {}
        for i, c in enumerate(cams):
            pyafx.render(scene, time_s=i / fps, camera=c, texture_cache={} if cache_per_frame else shared)

    # the three are timed in turn within each repetition (best of ``repeat``), so a
    # burst of load on the shared machine hits all of them alike
    runs = {"anim": animation, "shared": lambda: frames_with(False), "fresh": lambda: frames_with(True)}
    for fn in runs.values():
        fn()                                  # warm-up: numba compilation, page cache
    best = dict.fromkeys(runs, np.inf)
    for _ in range(repeat):
        for key, fn in runs.items():
            t0 = time.perf_counter()
            fn()
            best[key] = min(best[key], time.perf_counter() - t0)
    t_anim, t_shared, t_fresh = best["anim"], best["shared"], best["fresh"]
    print(f"animate torus orbit, {frames} frames {size}x{size} (GIF included): {frames / t_anim:.2f} frames/s, "
          f"{_count_png_opens(animation)} PNG opens")
    print(f"the same orbit frames, one texture cache: {frames / t_shared:.2f} frames/s, "
          f"{_count_png_opens(lambda: frames_with(False))} PNG opens")
    print(f"baseline, a fresh texture cache per frame: {frames / t_fresh:.2f} frames/s, "
          f"{_count_png_opens(lambda: frames_with(True))} PNG opens")
    print(f"ratio (one cache / baseline): {t_fresh / t_shared:.2f}x")
    print(f"ANIMATE_FPS {frames / t_anim:.4f}")
    return frames / t_anim


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=12)
    ap.add_argument("--size", type=int, default=128)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--against", help="also measure another checkout's pyafx (path to its root), "
                                      "alternating with this one, and print the ratio")
    ap.add_argument("--rounds", type=int, default=2, help="alternations with --against")
    a = ap.parse_args()
    if not a.against:
        _measure(a.frames, a.size, a.repeat)
        return
    here = Path(__file__).resolve().parent.parent
    best: dict[str, float] = {}
    for _ in range(a.rounds):
        for label, tree in (("other", Path(a.against).resolve()), ("this", here)):
            env = dict(os.environ, PYTHONPATH=str(tree))
            code = (f"import sys; sys.path.append({str(here)!r}); import benchmarks.bench_animate as b; "
                    f"import pyafx; print('pyafx from', pyafx.__file__); "
                    f"b._measure({a.frames}, {a.size}, {a.repeat})")
            run = subprocess.run([sys.executable, "-c", code], env=env, cwd=str(tree),
                                 capture_output=True, text=True)
            if run.returncode:
                sys.exit(f"{tree}: the measurement failed:\n{run.stderr}")
            print(f"--- {label}: {tree}\n{run.stdout}", end="", flush=True)
            fps = float(run.stdout.rsplit("ANIMATE_FPS", 1)[1])
            best[label] = max(best.get(label, 0.0), fps)
    print(f"animate frames/s, best of {a.rounds}: {a.against} {best['other']:.2f} -> this tree "
          f"{best['this']:.2f} ({best['this'] / best['other']:.2f}x)")


if __name__ == "__main__":
    main()
