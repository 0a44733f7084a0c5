"""Benchmark of the EWA splatting kernel (``pyafx.draw.splat``).

A 1000×1000 grid of surfels on a gently waved height field fills about half of a
1024×1024 perspective view (sample spacing ≈ 0.72 px, cutoff radius = spacing, as
DIBR's pixel-footprint splats). Prints splats/s, fragments/s, fragments per splat,
the median time of each stage over ``--repeats`` (≥ 7) rounds that alternate the EWA
frame with the in-run anchor (the same surfels drawn as basic z-buffered discs,
``quality="basic"``) and the ratio of the two medians, the numba compile time of a
cold process and the load time of a cached one (subprocesses; ``--skip-compile``
leaves them out), and the speed ratio against the slow twin on a 2k-surfel subset.
Targets (issue 25): ≥ 12M splats/s, setup ≤ 20 ms.

Run: ``python -m benchmarks.bench_splat [--n-side 1000] [--size 1024] [--repeats 7]``
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

from pyafx.drawables import Surfels
from pyafx.draw.camera import Camera
from pyafx.draw.framebuffer import Framebuffer

from .common import print_load, record


def make_scene(n_side: int = 1000, size_px: int = 1024, cover: float = 0.5):
    """Surfels ``(n_side², ...)`` on a waved square covering ``cover`` of the image.

    Returns
    -------
    surfels : Surfels
    camera : Camera
        Perspective, ``size_px`` square, looking down −Z from z = 10.
    """
    cam = Camera(position=(0.0, 0.0, 10.0), width_px=size_px, height_px=size_px,
                 fov_rad=np.pi / 4)
    side_world = np.sqrt(cover) * size_px / cam.focal_px * 10.0  # width at depth 10
    h = side_world / n_side
    g = (np.arange(n_side) + 0.5) * h - 0.5 * side_world
    x, y = np.meshgrid(g, g)
    amp, k = 0.02 * side_world, 6.0 * np.pi / side_world
    z = amp * np.sin(k * x) * np.cos(k * y)
    dzdx = amp * k * np.cos(k * x) * np.cos(k * y)
    dzdy = -amp * k * np.sin(k * x) * np.sin(k * y)
    tu = np.stack([np.ones_like(x), np.zeros_like(x), dzdx], -1).reshape(-1, 3)
    tv = np.stack([np.zeros_like(x), np.ones_like(x), dzdy], -1).reshape(-1, 3)
    nrm = np.cross(tu, tv)
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    au = tu / np.linalg.norm(tu, axis=1, keepdims=True) * h
    av = np.cross(nrm, au)
    pos = np.stack([x, y, z], -1).reshape(-1, 3)
    col = np.stack([0.5 + 0.5 * np.sin(7 * x), 0.5 + 0.5 * np.cos(5 * y),
                    np.full_like(x, 0.5), np.ones_like(x)], -1).reshape(-1, 4)
    return Surfels(pos, col, au, av, nrm), cam


_COMPILE_SNIPPET = """
import time, numpy as np
t0 = time.perf_counter()
from pyafx.draw.splat import splat
from pyafx.drawables import Surfels
from pyafx.draw.camera import Camera
from pyafx.draw.framebuffer import Framebuffer
s = Surfels([[0, 0, 0]], [[1, 1, 1, 1]], [[0.1, 0, 0]], [[0, 0.1, 0]])
cam = Camera(width_px=16, height_px=16)
for q in ("ewa", "basic"):
    splat(s, cam, Framebuffer.create(16, 16), quality=q)
print(time.perf_counter() - t0)
"""


def _first_use_s(cache_dir: str) -> float:
    env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir)
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    env["PYTHONPATH"] = root + os.pathsep + env.get("PYTHONPATH", "")
    out = subprocess.run([sys.executable, "-c", _COMPILE_SNIPPET], env=env, cwd=root,
                         capture_output=True, text=True, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n-side", type=int, default=1000)
    ap.add_argument("--size", type=int, default=1024)
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--twin-n", type=int, default=2000)
    ap.add_argument("--skip-compile", action="store_true")
    args = ap.parse_args(argv)
    la0 = print_load("start")
    res: dict = {}

    if not args.skip_compile:
        with tempfile.TemporaryDirectory() as cache:
            cold = _first_use_s(cache)
            warm = _first_use_s(cache)
        print(f"numba first use (cold cache, compile): {cold:.2f} s; "
              f"second process (cached): {warm:.2f} s")
        res.update(compile_cold_s=cold, compile_cached_s=warm)

    from pyafx.reference.splat import splat_reference
    from pyafx.draw.splat import splat

    surfels, cam = make_scene(args.n_side, args.size)
    n = len(surfels)
    for q in ("ewa", "basic"):                          # warm-up (caches, pages)
        splat(surfels, cam, Framebuffer.create(args.size, args.size), quality=q)
    runs = {"ewa": [], "basic": []}
    cpu = {"ewa": [], "basic": []}     # process CPU (all threads): what holds on a loaded machine
    for r in range(max(7, args.repeats)):
        for q in (("ewa", "basic") if r % 2 == 0 else ("basic", "ewa")):
            fb_q = Framebuffer.create(args.size, args.size)
            c0 = time.process_time()
            runs[q].append(splat(surfels, cam, fb_q, quality=q))
            cpu[q].append(time.process_time() - c0)
            if q == "ewa":
                fb = fb_q
    med = {k: float(np.median([getattr(st, k) for st in runs["ewa"]]))
           for k in ("t_total_s", "t_setup_s", "t_bin_s", "t_raster_s", "t_resolve_s")}
    basic_s = float(np.median([st.t_total_s for st in runs["basic"]]))
    last = runs["ewa"][-1]
    frame_ms = np.array([st.t_total_s for st in runs["ewa"]]) * 1e3
    covered = np.isfinite(fb.depth).mean()
    print(f"EWA, {n} surfels, {args.size}x{args.size}, covered {covered:.1%} of the image, "
          f"median of {len(frame_ms)} rounds alternating with basic discs "
          f"(frame ms: best {frame_ms.min():.1f}, worst {frame_ms.max():.1f})")
    print(f"  frame {med['t_total_s'] * 1e3:.1f} ms: setup {med['t_setup_s'] * 1e3:.1f} [target <= 20], "
          f"binning {med['t_bin_s'] * 1e3:.1f}, passes 1+2 (fused) {med['t_raster_s'] * 1e3:.1f}, "
          f"pass 3 resolve {med['t_resolve_s'] * 1e3:.1f} ms (stage medians)")
    print(f"  {n / med['t_total_s'] / 1e6:.2f} M splats/s [target >= 12], "
          f"{last.n_fragments / med['t_total_s'] / 1e6:.1f} M fragments/s (pass-1 count), "
          f"{last.n_fragments / max(last.n_splats, 1):.1f} fragments/splat, "
          f"{last.n_splats} drawn, {last.n_culled} culled")
    cpu_ewa, cpu_basic = float(np.median(cpu["ewa"])), float(np.median(cpu["basic"]))
    print(f"  anchor: basic discs {basic_s * 1e3:.1f} ms/frame; EWA / basic = "
          f"{med['t_total_s'] / basic_s:.2f}x wall; process CPU per frame {cpu_ewa * 1e3:.1f} ms "
          f"(EWA) vs {cpu_basic * 1e3:.1f} ms (basic) = {cpu_ewa / cpu_basic:.2f}x")
    res.update(ewa_cpu_s=cpu_ewa, basic_cpu_s=cpu_basic)
    res.update({f"ewa_{k}": v for k, v in med.items()})
    res.update(basic_frame_s=basic_s, ewa_vs_basic=med["t_total_s"] / basic_s,
               msplats_per_s=n / med["t_total_s"] / 1e6, n_surfels=n)

    # the twin on a subset of the same scene, on a small crop-sized image
    rng = np.random.default_rng(0)
    pick = np.sort(rng.choice(n, size=min(args.twin_n, n), replace=False))
    sub = Surfels(surfels.positions[pick], surfels.colors[pick], surfels.axis_u[pick],
                  surfels.axis_v[pick], surfels.normals[pick])
    t0 = time.perf_counter()
    st_fast = splat(sub, cam, Framebuffer.create(args.size, args.size))
    t_fast = time.perf_counter() - t0
    t0 = time.perf_counter()
    splat_reference(sub, cam, Framebuffer.create(args.size, args.size))
    t_twin = time.perf_counter() - t0
    print(f"twin on {len(sub)} surfels: fast {t_fast * 1e3:.1f} ms, twin {t_twin * 1e3:.0f} ms, "
          f"ratio {t_twin / t_fast:.0f}x ({st_fast.n_fragments} fragments)")
    res.update(twin_ratio=t_twin / t_fast, load_average_start=la0, load_average_end=print_load("end"))
    return record("bench_splat", **res)


if __name__ == "__main__":
    main()
