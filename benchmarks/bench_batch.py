"""``pyafx batch`` scaling: ``python -m benchmarks.bench_batch [--frames 200] [--files 300] [--size 256]``.

Two jobs, each run serially and on a LocalCluster of 1 and 2 workers, in the same
run (wall time of the whole command, process start and cluster start included):

* **animation**: the bundled DIBR BoxTexture torus, ``--orbit``, ``--frames`` frames
  at ``--size``² to a GIF: ``pyafx animate`` against ``pyafx animate
  --frames-on-cluster --workers N`` (the outputs must be byte-identical);
* **convert**: ``--files`` generated VRML97 scenes (a 400-triangle IndexedFaceSet
  each) to X3D classic: the serial baseline converts them in one process with the
  functions ``pyafx convert`` calls (a shell loop of ``pyafx convert`` costs one
  interpreter start more per file, measured on a few files and printed too) against
  ``pyafx batch convert --workers N``.

Also measured, for the projection in docs/batch.md: Dask's own cost per task (no-op
tasks on a 1-worker LocalCluster), the LocalCluster start, and the client's GIF
encoding per frame. Prints the load average before and after: the machine is
shared, so read the ratios with it.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def _load() -> str:
    return " ".join(f"{v:.1f}" for v in os.getloadavg())


def _timed(args: list[str]) -> float:
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "pyafx", *args], cwd=REPO, capture_output=True, text=True)
    dt = time.perf_counter() - t0
    if proc.returncode:
        raise SystemExit(f"pyafx {' '.join(args)} failed:\n{proc.stderr[-2000:]}")
    return dt


def _scene(k: int) -> str:
    """A small VRML97 scene: a 21x11 grid of quads (400 triangles) bent by k."""
    import math

    pts, faces = [], []
    for j in range(11):
        for i in range(21):
            pts.append(f"{i / 10 - 1:.4f} {j / 10 - 0.5:.4f} {0.2 * math.sin(i / 3 + k):.4f}")
    for j in range(10):
        for i in range(20):
            a = j * 21 + i
            faces.append(f"{a} {a + 1} {a + 22} {a + 21} -1")
    return ("#VRML V2.0 utf8\nDEF G Transform { children [ Shape { appearance Appearance { material "
            f"Material {{ diffuseColor {k % 7 / 7:.3f} 0.5 0.5 }} }} geometry IndexedFaceSet {{ coord "
            f"Coordinate {{ point [ {', '.join(pts)} ] }} coordIndex [ {' '.join(faces)} ] }} }} ] }}\n")


def dask_costs() -> tuple[float, float]:
    """(seconds to start a 1-worker LocalCluster, Dask's seconds per no-op task)."""
    from distributed import Client, LocalCluster, wait

    t0 = time.perf_counter()
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None,
                      silence_logs=50) as cluster, Client(cluster) as client:
        start = time.perf_counter() - t0
        n = 1000
        t0 = time.perf_counter()
        wait([client.submit(abs, -k, pure=False) for k in range(n)])
        per_task = (time.perf_counter() - t0) / n
    return start, per_task


def gif_encode_per_frame(size: int) -> float:
    """The client's share of a frame: GIF encoding (its own palette, error-diffused) of
    real torus frames."""
    import pyafx
    from pyafx.pipeline.animation import frame_plan
    from pyafx.examples import EXAMPLES_DIR
    from pyafx.media.frames import FrameWriter

    scene = pyafx.load(EXAMPLES_DIR / "dibr_boxtexture_torus.bt")
    plan = frame_plan(scene, "x.gif", duration_s=1, fps=4, orbit=True, size=(size, size))
    frames = [plan.frame(scene, i) for i in range(plan.n)]
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        with FrameWriter(Path(d) / "x.gif", fps=20) as w:
            for f in frames:
                w.add(f)
        return (time.perf_counter() - t0) / len(frames)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=200)
    ap.add_argument("--files", type=int, default=300)
    ap.add_argument("--size", type=int, default=256)
    ap.add_argument("--only", choices=["animation", "convert", "costs"], default=None)
    a = ap.parse_args()
    from pyafx.examples import EXAMPLES_DIR

    print(f"cores {os.cpu_count()}; load average before: {_load()}", flush=True)
    start, per_task = dask_costs()
    enc = gif_encode_per_frame(a.size)
    print(f"LocalCluster start (1 worker) {start:.2f} s; Dask per no-op task {per_task * 1e3:.2f} ms; "
          f"GIF encoding on the client {enc * 1e3:.1f} ms/frame at {a.size}^2", flush=True)
    if a.only == "costs":
        return
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        if a.only in (None, "animation"):
            torus = str(EXAMPLES_DIR / "dibr_boxtexture_torus.bt")
            fps = 20
            common = [torus, "--orbit", "--fps", str(fps), "--duration", str(a.frames / fps),
                      "--size", f"{a.size}x{a.size}", "--max-frames", str(a.frames)]
            _timed(["render", torus, "-o", str(tmp / "warm.png"), "--size", "16x16"])   # kernels cached
            serial = _timed(["animate", *common, "-o", str(tmp / "serial.gif")])
            print(f"animation {a.frames} frames: serial {serial:.1f} s ({a.frames / serial:.2f} frames/s)",
                  flush=True)
            ref = (tmp / "serial.gif").read_bytes()
            for n in (1, 2):
                out = tmp / f"cluster{n}.gif"
                t = _timed(["animate", *common, "-o", str(out), "--frames-on-cluster", "--workers", str(n)])
                same = out.read_bytes() == ref
                print(f"animation {a.frames} frames: {n} worker(s) {t:.1f} s, {serial / t:.2f}x serial "
                      f"({'identical' if same else 'DIFFERENT'} output); load {_load()}", flush=True)
        if a.only in (None, "convert"):
            src = tmp / "scenes"
            src.mkdir()
            for k in range(a.files):
                (src / f"s{k:04d}.wrl").write_text(_scene(k))
            code = ("import sys, pathlib, pyafx\n"
                    "out = pathlib.Path(sys.argv[2]); out.mkdir()\n"
                    "for p in sorted(pathlib.Path(sys.argv[1]).glob('*.wrl')):\n"
                    "    pyafx.dump(pyafx.load(p), out / (p.stem + '.x3dv'))\n")
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-c", code, str(src), str(tmp / "serial")], check=True, cwd=REPO)
            serial = time.perf_counter() - t0
            few = 5
            per_cmd = sum(_timed(["convert", str(src / f"s{k:04d}.wrl"), str(tmp / f"one{k}.x3dv")])
                          for k in range(few)) / few
            print(f"convert {a.files} files: serial (one process) {serial:.1f} s "
                  f"({serial / a.files * 1e3:.1f} ms/file); a shell loop of pyafx convert: "
                  f"{per_cmd:.2f} s/file, {per_cmd * a.files:.0f} s projected", flush=True)
            for n in (1, 2):
                out = tmp / f"batch{n}"
                t = _timed(["batch", "convert", str(src / "*.wrl"), "-o", str(out), "--to", "x3dv",
                            "--workers", str(n), "--no-resume"])
                same = all((out / f"s{k:04d}.x3dv").read_bytes() == (tmp / "serial" / f"s{k:04d}.x3dv").read_bytes()
                           for k in range(a.files))
                print(f"convert {a.files} files: {n} worker(s) {t:.1f} s, {serial / t:.2f}x serial "
                      f"(overhead {t / serial - 1:+.0%}; {'identical' if same else 'DIFFERENT'} outputs); "
                      f"load {_load()}", flush=True)
    print(f"load average after: {_load()}")


if __name__ == "__main__":
    main()
