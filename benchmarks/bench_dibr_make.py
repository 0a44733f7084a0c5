"""Benchmark of DIBR authoring (``pyafx.make_dibr``).

* **BoxTexture from a mesh**: a textured sphere of ``--triangles`` (default 1M)
  triangles (UV-mapped ImageTexture, lit) → six 512² SimpleTextureV2 views: capture
  (rasterise + albedo texturing + normals) and encode, in memory, then the same with
  the 18 PNG files written. Baseline in the same run: drawing the mesh once per view
  with ``draw_mesh`` (the renderer's own cost for the same pixels).
* **Point cloud → PointTextureV2**: ``--points`` (default 1M) points on a sphere with
  colours, with normals given and with normals estimated (cKDTree + PCA). Baseline:
  one ``np.lexsort`` of the same number of two-key samples (the sort a layered depth
  image is built around).

Each figure is the best of ``--repeats`` warm runs (numba compiled before), wall time,
with the process CPU time beside it and the load average: on the shared 2-core machine
the wall time of a parallel kernel is up to twice its CPU time when the other core is
taken. The EWA frame with and without view weighting: ``bench_splat_weighting``.

Run: ``python -m benchmarks.bench_dibr_make [--triangles 1000000] [--points 1000000]``
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from benchmarks.common import best_of


def best_wall_cpu(fn, repeat: int) -> tuple[float, float]:
    """Best wall time and the CPU time of that same run, seconds (after a warm-up call)."""
    fn()
    best = (np.inf, np.inf)
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        best = min(best, (time.perf_counter() - t0, time.process_time() - c0))
    return best


def textured_sphere(n_triangles: int, tex_px: int = 256):
    """A lit, UV-textured sphere TriangleMesh with about ``n_triangles`` triangles."""
    from pyafx.drawables import Material, TriangleMesh
    from pyafx.drawables.texture import Texture

    n_v = int(np.sqrt(n_triangles / 4))
    n_u = 2 * n_v
    u = np.linspace(0, 1, n_u + 1)
    v = np.linspace(0, 1, n_v + 1)
    U, V = np.meshgrid(u, v, indexing="ij")
    th, ph = 2 * np.pi * U, np.pi * V
    P = np.stack([np.sin(ph) * np.sin(th), np.cos(ph), np.sin(ph) * np.cos(th)], -1)
    T = np.stack([U, 1 - V], -1)
    i, j = np.meshgrid(np.arange(n_u), np.arange(n_v), indexing="ij")
    a, b, c, d = (i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)
    corners = np.stack([np.stack([a, d, c], 0), np.stack([a, c, b], 0)], 0)   # (2, 3, 2, nu, nv)
    ci = corners.transpose(3, 4, 0, 1, 2).reshape(-1, 3, 2)
    pos = P[ci[..., 0], ci[..., 1]].reshape(-1, 3)
    tc = T[ci[..., 0], ci[..., 1]].reshape(-1, 2)
    s = (np.arange(tex_px) + 0.5) / tex_px
    S, Tt = np.meshgrid(s, s)
    img = np.stack([0.5 + 0.4 * np.sin(12 * np.pi * S), 0.5 + 0.4 * np.cos(8 * np.pi * Tt),
                    np.full_like(S, 0.5), np.ones_like(S)], -1).astype(np.float32)
    tex = Texture(img)
    return TriangleMesh(pos, normals=pos.copy(), texcoords=[tc], material=Material(), textures=[tex])


def bench_box(n_triangles: int, res: int, repeat: int) -> None:
    from pyafx.pipeline.authoring import capture_views, encode_meshes, render_camera
    from pyafx.dibr.encode import box_cameras, encode_views
    from pyafx.draw.framebuffer import Framebuffer
    from pyafx.draw.mesh_draw import draw_mesh

    mesh = textured_sphere(n_triangles)
    cams = box_cameras((-1, -1, -1), (1, 1, 1), res)

    def encode_only():
        d, c, n = capture_views([mesh], cams)
        encode_views(cams, d, c, n)

    def with_files():
        with tempfile.TemporaryDirectory() as tmp:
            encode_meshes([mesh], cams, Path(tmp), maps=("color", "depth", "normal"),
                          prefix="bench", def_prefix="B")

    def baseline():
        for _, cam in cams:
            rc = render_camera(cam)
            draw_mesh(mesh, rc, Framebuffer.create(rc.width_px, rc.height_px))

    t_enc, c_enc = best_wall_cpu(encode_only, repeat)
    t_files, c_files = best_wall_cpu(with_files, max(1, repeat // 2))
    t_base = best_of(baseline, repeat)
    print(f"BoxTexture 6x{res}² from a {mesh.n_triangles / 1e6:.2f} M-triangle textured mesh: "
          f"{t_enc:.2f} s in memory (CPU {c_enc:.2f} s), {t_files:.2f} s with 18 PNGs written "
          f"(CPU {c_files:.2f} s; target <= 2 s); baseline draw_mesh x6 {t_base:.2f} s, "
          f"ratio {t_enc / t_base:.2f}")


def bench_points(n_points: int, repeat: int) -> None:
    from pyafx.pipeline.authoring import PointSamples, encode_point_cloud

    rng = np.random.default_rng(0)
    p = rng.normal(size=(n_points, 3))
    p /= np.linalg.norm(p, axis=1, keepdims=True)
    col = np.concatenate([rng.uniform(0, 1, (n_points, 3)), np.ones((n_points, 1))], 1).astype(np.float32)
    res = int(np.sqrt(n_points / 4))            # about one point per pixel per hemisphere
    given = PointSamples(p, col, p.astype(np.float32))
    bare = PointSamples(p, col, None)
    t_given, c_given = best_wall_cpu(lambda: encode_point_cloud(given, resolution=res, axes="3"),
                                     repeat)
    t_est, c_est = best_wall_cpu(lambda: encode_point_cloud(bare, resolution=res, axes="3"),
                                 max(1, repeat // 2))
    keys = rng.integers(0, 1 << 30, (2, n_points))
    t_base = best_of(lambda: np.lexsort(keys), repeat)
    print(f"{n_points / 1e6:.2f} M-point cloud -> PointTextureV2 x3 ({res}²): {t_given:.2f} s with "
          f"normals given (CPU {c_given:.2f} s), {t_est:.2f} s estimating them (CPU {c_est:.2f} s; "
          f"target <= 2 s); baseline lexsort {t_base:.3f} s, ratio {t_given / t_base:.1f}")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--triangles", type=int, default=1_000_000)
    ap.add_argument("--points", type=int, default=1_000_000)
    ap.add_argument("--res", type=int, default=512)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--skip", default="", help="comma list of box,points to skip")
    a = ap.parse_args(argv)
    skip = set(a.skip.split(",")) - {""}
    t0 = time.perf_counter()
    print(f"load average at start: {os.getloadavg()[0]:.2f}")
    if "box" not in skip:
        bench_box(a.triangles, a.res, a.repeats)
    if "points" not in skip:
        bench_points(a.points, a.repeats)
    print(f"load average at end: {os.getloadavg()[0]:.2f} (total {time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
