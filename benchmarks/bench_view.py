"""Benchmark of the browser viewer (``pyafx view``) in headless Chromium.

Software GL (SwiftShader on this machine's CPU cores), so every figure is an upper
bound of what a real GPU gives. Measured:

* frame time (best of N, after a warm-up frame; each frame ends with a 1-pixel
  readback so that the GPU work is inside the timing) for a 100k- and a 1M-surfel
  DIBR object (EWA, 3 passes) and a 1M-triangle lit mesh, at ``--size`` pixels, each with
  the ratio against pyafx's CPU renderer on the same drawables and camera, measured in
  the same run (the baseline);
* the time from starting ``pyafx view --no-browser`` to the page's first frame, for
  every bundled example, with a browser already running (warm: a second start of
  the command, numba caches warm).

Run: ``python -m benchmarks.bench_view [--size 512] [--repeats 3] [--skip-big] [--startup-only]``
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from benchmarks.common import best_of
from pyafx.drawables import Material, Surfels, TriangleMesh
from pyafx.draw.camera import Camera
from pyafx.view.payload import Prepared, encode_frame
from pyafx.view.server import ViewServer

EXAMPLES = Path(__file__).resolve().parent.parent / "pyafx" / "examples"


def surfel_sheet(n: int, size_px: int) -> tuple[Surfels, Camera]:
    """``n`` surfels on a waved square filling about half of the view (as bench_splat)."""
    side = int(round(np.sqrt(n)))
    cam = Camera(position=(0.0, 0.0, 10.0), width_px=size_px, height_px=size_px, near=1.0, far=20.0)
    w = np.sqrt(0.5) * size_px / cam.focal_px * 10.0
    h = w / side
    g = (np.arange(side) + 0.5) * h - 0.5 * w
    x, y = np.meshgrid(g, g)
    amp, k = 0.02 * w, 6.0 * np.pi / w
    z = amp * np.sin(k * x) * np.cos(k * y)
    pos = np.stack([x, y, z], -1).reshape(-1, 3)
    tu = np.stack([np.ones_like(x), np.zeros_like(x), amp * k * np.cos(k * x) * np.cos(k * y)], -1).reshape(-1, 3)
    tv = np.stack([np.zeros_like(x), np.ones_like(x), -amp * k * np.sin(k * x) * np.sin(k * y)], -1).reshape(-1, 3)
    tu = tu / np.linalg.norm(tu, axis=1, keepdims=True) * h
    tv = tv / np.linalg.norm(tv, axis=1, keepdims=True) * h
    col = np.ones((len(pos), 4), np.float32)
    col[:, 0] = 0.5 + 0.5 * np.sin(x.ravel() * 3)
    col[:, 1] = 0.5 + 0.5 * np.cos(y.ravel() * 3)
    return Surfels(pos, col, tu, tv), cam


def triangle_grid(n_tri: int, size_px: int) -> tuple[TriangleMesh, Camera]:
    """A lit, waved grid of about ``n_tri`` triangles filling most of the view."""
    side = int(round(np.sqrt(n_tri / 2)))
    g = np.linspace(-2.0, 2.0, side + 1)
    x, y = np.meshgrid(g, g)
    z = 0.1 * np.sin(3 * x) * np.cos(3 * y)
    v = np.stack([x, y, z], -1)
    a, b, c, d = v[:-1, :-1], v[:-1, 1:], v[1:, 1:], v[1:, :-1]
    tri = np.stack([a, b, c, a, c, d], 2).reshape(-1, 3)
    cam = Camera(position=(0.0, 0.0, 6.0), width_px=size_px, height_px=size_px, near=1.0, far=20.0)
    return TriangleMesh(tri, material=Material(diffuse=(0.8, 0.6, 0.3), specular=(0.3, 0.3, 0.3))), cam


class _SyntheticServer(ViewServer):
    """A viewer server whose frame is given drawables (no scene file)."""

    def __init__(self, prepared: Prepared):
        import pyafx

        super().__init__(pyafx.loads("#VRML V2.0 utf8\n"))
        self._data = encode_frame(prepared)

    def frame(self, time_s, weights=None):
        return self._data


def _cpu_baseline(prepared: Prepared, repeats: int) -> float:
    from pyafx.draw import shading
    from pyafx.draw.framebuffer import Framebuffer
    from pyafx.draw.mesh_draw import draw_meshes
    from pyafx.draw.splat import splat

    cam = prepared.camera
    lights = [shading.headlight(cam)]

    def run():
        fb = Framebuffer.create(cam.width_px, cam.height_px)
        draw_meshes([m for m, _ in prepared.meshes], cam, fb, lights)
        for s in prepared.surfels:
            splat(s, cam, fb)
    return best_of(run, repeats)


def _browser_frame_ms(driver, prepared: Prepared, size_px: int, repeats: int) -> float:
    from tests.view.conftest import Page

    srv = _SyntheticServer(prepared).start()
    try:
        page = Page(driver, srv, size=(size_px, size_px))
        page.js(f"window.pyafx.setCamera({_cam_json(prepared.camera)})")
        return min(page.js(f"window.pyafx.timeDraw(1)") for _ in range(repeats))
    finally:
        srv.stop()


def _cam_json(cam) -> dict:
    return {"position": list(map(float, cam.position)), "orientation": list(map(float, cam.orientation)),
            "fov": float(cam.fov_rad), "near": float(cam.near), "far": float(cam.far)}


def _first_frame_s(driver, path: Path) -> tuple[float, float, float]:
    """Wall time from starting ``pyafx view --no-browser`` to the first frame drawn (s),
    and where it went: the page's wait for the frame (Python: timeline, tessellation,
    DIBR decoding, encoding; ms, from the browser's resource timing) and the client's
    own work after it arrived (parsing, buffers, shader compiles, the draw; ms)."""
    t0 = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-m", "pyafx.cli.main", "view", str(path), "--no-browser"],
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    try:
        url = proc.stdout.readline().split()[2]
        driver.get(url + "?size=512x512")
        driver.execute_async_script("const cb = arguments[arguments.length - 1];"
                                    "window.pyafx.ready.then(() => cb(1), e => cb(String(e)));")
        total = time.perf_counter() - t0
        wait_ms, done_ms = driver.execute_script(
            "const r = performance.getEntriesByType('resource').find(e => e.name.includes('api/frame'));"
            "return [r.responseEnd - r.startTime, window.pyafx.firstFrameAt - r.responseEnd];")
        return total, wait_ms, done_ms
    finally:
        proc.terminate()
        proc.wait(timeout=10)


def _render_cli_s(path: Path) -> float:
    """The baseline: wall time of ``pyafx render`` of the same scene to a 512² PNG (the
    same process start, scene loading and preparation, drawn on the CPU instead)."""
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "pyafx.cli.main", "render", str(path), "-o", str(Path(d) / "x.png"),
                        "--size", "512x512"], check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        return time.perf_counter() - t0


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--skip-big", action="store_true", help="Leave out the 1M-element cases.")
    ap.add_argument("--startup-only", action="store_true", help="Only the time to the first frame.")
    args = ap.parse_args(argv)
    import pytest

    from tests.view.conftest import start_browser

    try:
        driver = start_browser()
    except pytest.skip.Exception as e:
        print(f"bench_view: {e}")
        return
    try:
        cases = [] if args.startup_only else [("DIBR 100k surfels", "s", 100_000)]
        if not args.skip_big and not args.startup_only:
            cases += [("DIBR 1M surfels", "s", 1_000_000), ("mesh 1M triangles", "m", 1_000_000)]
        print(f"frame time at {args.size}x{args.size}, headless Chromium (SwiftShader, software GL)")
        for label, kind, n in cases:
            if kind == "s":
                s, cam = surfel_sheet(n, args.size)
                prep = Prepared(surfels=[s], camera=cam, headlight=True)
            else:
                m, cam = triangle_grid(n, args.size)
                prep = Prepared(meshes=[(m, None)], camera=cam, headlight=True)
            prep.bounds = (np.full(3, -2.0), np.full(3, 2.0))
            gpu_ms = _browser_frame_ms(driver, prep, args.size, args.repeats)
            cpu_s = _cpu_baseline(prep, args.repeats)
            print(f"  {label:20s} browser {gpu_ms:8.1f} ms/frame   CPU renderer {cpu_s * 1e3:8.1f} ms   "
                  f"ratio CPU/browser {cpu_s * 1e3 / gpu_ms:5.2f}")
        print("time from `pyafx view` to the first frame at 512x512 (warm: second start), and the "
              "baseline `pyafx render --size 512x512` of the same scene:")
        for path in sorted(p for p in EXAMPLES.iterdir() if p.suffix in (".bt", ".x3dv", ".glb", ".mp4")):
            _first_frame_s(driver, path)
            total, wait_ms, client_ms = _first_frame_s(driver, path)
            _render_cli_s(path)
            base = _render_cli_s(path)
            print(f"  {path.name:30s} view {total:5.2f} s (frame wait {wait_ms / 1e3:4.2f} s, client "
                  f"{client_ms / 1e3:4.2f} s)   render {base:5.2f} s   ratio view/render {total / base:4.2f}")
    finally:
        driver.quit()


if __name__ == "__main__":
    main()
