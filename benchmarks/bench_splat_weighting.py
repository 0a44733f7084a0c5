"""Benchmark of the EWA frame with issue 14's view-quality weighting and coverage alpha.

The same frame is rendered with the defaults (view weight ``q²``, coverage alpha)
and with both off (``view_weight=0, edge_alpha=False``: the blending of before issue
14), both with the current low-pass, in alternating rounds (the machine's load
drifts; alternation shares it between the two), and the figure is the ratio of the
**medians** (target ≤ 1.10). Two scenes:

* ``bench_splat``'s: 1M surfels of one height field filling half of a 1024² view
  (one reference view: the weight costs only its arithmetic);
* a made BoxTexture: a sphere encoded as six 512² views (``pyafx.make_dibr``),
  decoded, seen at 1024² from an oblique direction, where two or three views' samples
  overlap on every pixel (what the weighting is for).

Also printed: the earlier low-pass (convolve, 1 px²) with the old blending, the frame
before issue 14 as a whole, for reference.

Run: ``python -m benchmarks.bench_splat_weighting [--rounds 7] [--size 1024]``
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from pyafx.draw.framebuffer import Framebuffer
from pyafx.draw.splat import splat

#: name → keyword arguments of :func:`splat`.
CONFIGS = {
    "weighting on (defaults)": {},
    "weighting off (view_weight=0, edge_alpha=False)": dict(view_weight=0.0, edge_alpha=False),
    "before issue 14 (also convolve 1 px² low-pass)": dict(view_weight=0.0, edge_alpha=False,
                                                            lowpass_mode="convolve",
                                                            lowpass_var_px2=1.0),
}


def boxtexture_scene(size_px: int, res: int = 512):
    """Decoded surfels of a sphere made into a ``res``² BoxTexture, and an oblique camera."""
    import pyafx
    from pyafx.dibr.decode import decode
    from pyafx.draw.camera import Camera

    s = pyafx.loads("#VRML V2.0 utf8\nDEF BALL Shape { appearance Appearance { material "
                    "Material { diffuseColor 0.8 0.5 0.2 } } geometry Sphere { } }")
    made = pyafx.make_dibr(s, layout="box", resolution=res)
    surfels = decode(made, base_dir=made.path.parent)
    from pyafx.base.geometry import rotation_from_matrix

    back = np.array([1.0, 0.8, 0.6]) / np.linalg.norm([1.0, 0.8, 0.6])   # towards the eye
    x = np.cross((0.0, 1.0, 0.0), back)
    x /= np.linalg.norm(x)
    R = np.stack([x, np.cross(back, x), back], axis=1)
    cam = Camera(position=tuple(3.2 * back), orientation=tuple(rotation_from_matrix(R)),
                 width_px=size_px, height_px=size_px, fov_rad=0.75)
    return surfels, cam


def frame_times(surfels, cam, rounds: int) -> dict[str, list[float]]:
    """Wall time of each configuration's frame, ``rounds`` alternating rounds (after a
    warm-up frame of each: numba compilation is not measured)."""
    times = {k: [] for k in CONFIGS}
    for kw in CONFIGS.values():
        splat(surfels, cam, Framebuffer.create(cam.width_px, cam.height_px), **kw)
    for r in range(rounds):
        names = list(CONFIGS) if r % 2 == 0 else list(CONFIGS)[::-1]
        for name in names:
            fb = Framebuffer.create(cam.width_px, cam.height_px)
            t0, c0 = time.perf_counter(), time.process_time()
            splat(surfels, cam, fb, **CONFIGS[name])
            times[name].append((time.perf_counter() - t0, time.process_time() - c0))
    return times


def report(title: str, times: dict[str, list[tuple[float, float]]]) -> float:
    """Print medians (wall, CPU) per configuration; returns the wall-time cost ratio."""
    wall = {k: float(np.median([t for t, _ in v])) for k, v in times.items()}
    cpu = {k: float(np.median([c for _, c in v])) for k, v in times.items()}
    on, off, before = (wall[k] for k in CONFIGS)
    names = list(CONFIGS)
    print(f"{title}: median of {len(times[names[0]])} alternating rounds (wall, process CPU)")
    for k in names:
        print(f"  {wall[k] * 1e3:8.1f} ms  CPU {cpu[k] * 1e3:7.1f} ms  {k}")
    print(f"  weighting cost: {on / off:.3f}x wall, {cpu[names[0]] / cpu[names[1]]:.3f}x CPU "
          f"(target <= 1.10); the default frame vs before issue 14: {on / before:.3f}x")
    return on / off


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--size", type=int, default=1024)
    ap.add_argument("--n-side", type=int, default=1000)
    a = ap.parse_args(argv)
    from benchmarks.bench_splat import make_scene

    from benchmarks.common import record

    la0 = os.getloadavg()[0]
    print(f"load average at start: {la0:.2f}")
    surfels, cam = make_scene(a.n_side, a.size)
    r1 = report(f"bench_splat scene ({len(surfels) / 1e6:.2f} M surfels, {a.size}²)",
                frame_times(surfels, cam, a.rounds))
    surfels, cam = boxtexture_scene(a.size)
    r2 = report(f"made BoxTexture sphere (6 x 512², {len(surfels) / 1e6:.2f} M surfels, {a.size}²)",
                frame_times(surfels, cam, a.rounds))
    la1 = os.getloadavg()[0]
    print(f"load average at end: {la1:.2f}")
    return record("bench_splat_weighting", weighting_cost_height_field=r1, weighting_cost_boxtexture=r2,
                  load_average_start=la0, load_average_end=la1)


if __name__ == "__main__":
    main()
