"""Animation speed: ``python -m benchmarks.bench_animate [--frames 12] [--size 128] [--repeat 3]``.

Renders the bundled ``examples/dibr_boxtexture_torus.bt`` (six SimpleTextureV2
views, 18 PNGs) as an orbit GIF with :func:`pyafx.animation.animate`, and prints
frames per second. The baseline, measured in the same run, renders the same frames
with a fresh texture cache per frame (what ``render`` did before one cache was
shared by the mesh textures and the DIBR loader: every frame re-read the 18 PNGs).
Also prints how many PNG files each way opens.

``--tree PATH`` runs the same measurement against another checkout's ``pyafx``
(for before/after figures across commits).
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


def _measure(frames: int, size: int, repeat: int) -> None:
    import warnings

    import pyafx
    from pyafx.examples import EXAMPLES_DIR

    warnings.simplefilter("ignore", DeprecationWarning)
    try:
        from pyafx.animation import animate
    except ImportError:                      # a checkout from before pyafx/animation.py
        from pyafx.render.animate import animate
    render = pyafx.render
    scene = pyafx.load(EXAMPLES_DIR / "dibr_boxtexture_torus.bt")
    out = Path(tempfile.mkdtemp()) / "torus.gif"
    fps = 12

    opened = {"n": 0}
    real_open = Path.open

    def counting_open(self, *a, **k):
        if self.suffix.lower() == ".png":
            opened["n"] += 1
        return real_open(self, *a, **k)

    def shared():
        animate(scene, out, duration_s=frames / fps, fps=fps, orbit=True, size=(size, size))

    def per_frame_cache():
        for i in range(frames):
            render(scene, time_s=i / fps, size=(size, size), texture_cache={})

    def best(fn):
        fn()                                  # warm-up: numba compilation, page cache
        t = np.inf
        for _ in range(repeat):
            t0 = time.perf_counter()
            fn()
            t = min(t, time.perf_counter() - t0)
        return t

    t_shared, t_base = best(shared), best(per_frame_cache)
    import builtins

    real_builtin_open = builtins.open

    def count(fn):
        opened["n"] = 0

        def b_open(file, *a, **k):
            if str(file).lower().endswith(".png"):
                opened["n"] += 1
            return real_builtin_open(file, *a, **k)

        Path.open, builtins.open = counting_open, b_open
        try:
            fn()
        finally:
            Path.open, builtins.open = real_open, real_builtin_open
        return opened["n"]

    n_shared, n_base = count(shared), count(per_frame_cache)
    print(f"animate torus orbit, {frames} frames {size}x{size}: {frames / t_shared:.2f} frames/s "
          f"({n_shared} PNG opens)")
    print(f"baseline, fresh texture cache per frame: {frames / t_base:.2f} frames/s ({n_base} PNG opens)")
    print(f"ratio (shared cache / baseline): {t_base / t_shared:.2f}x")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=12)
    ap.add_argument("--size", type=int, default=128)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--tree", help="measure another checkout's pyafx (path to its root)")
    a = ap.parse_args()
    if a.tree:
        env = dict(os.environ, PYTHONPATH=str(Path(a.tree).resolve()))
        code = (f"import sys; sys.path.append({str(Path(__file__).resolve().parent.parent)!r}); "
                f"import benchmarks.bench_animate as b; import pyafx; print('pyafx from', pyafx.__file__); "
                f"b._measure({a.frames}, {a.size}, {a.repeat})")
        subprocess.run([sys.executable, "-c", code], env=env, check=True, cwd=a.tree)
        return
    _measure(a.frames, a.size, a.repeat)


if __name__ == "__main__":
    main()
