"""Benchmark of DIBR authoring (``pyafx.dibr.make``) and of the EWA frame with view weighting.

* **BoxTexture from a mesh**: a textured sphere of ``--triangles`` (default 1M)
  triangles (UV-mapped ImageTexture, lit) → six 512² SimpleTextureV2 views: capture
  (rasterise + shade albedo + normals) and encode, in memory, then the same with the
  18 PNG files written. Baseline in the same run: drawing the mesh once per view with
  ``draw_mesh`` (the renderer's own cost for the same pixels).
* **Point cloud → PointTextureV2**: ``--points`` (default 1M) points on a sphere with
  colours, with normals given and with normals estimated (cKDTree). Baseline: one
  ``np.lexsort`` of the same number of keys (the sort the layout cannot avoid).
* **EWA frame with view weighting**: the scene of ``bench_splat`` rendered with the
  defaults (view weight q², coverage alpha) and with both off, with the new and with
  the earlier low-pass, interleaved in one run, best of N.

Run: ``python -m benchmarks.bench_dibr_make [--triangles 1000000] [--points 1000000]``
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from benchmarks.common import best_of


def textured_sphere(n_triangles: int, tex_px: int = 256):
    """A lit, UV-textured sphere TriangleMesh with about ``n_triangles`` triangles."""
    from pyafx.drawables import Material, TriangleMesh
    from pyafx.render.texture import Texture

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
    from pyafx.authoring import capture_views, encode_meshes, render_camera
    from pyafx.dibr.encode import box_cameras, encode_views
    from pyafx.render.framebuffer import Framebuffer
    from pyafx.render.mesh_draw import draw_mesh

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

    t_enc = best_of(encode_only, repeat)
    t_files = best_of(with_files, max(1, repeat // 2))
    t_base = best_of(baseline, repeat)
    print(f"BoxTexture 6x{res}² from a {mesh.n_triangles / 1e6:.2f} M-triangle textured mesh: "
          f"{t_enc:.2f} s in memory, {t_files:.2f} s with 18 PNGs written "
          f"(target <= 2 s); baseline draw_mesh x6 {t_base:.2f} s, ratio {t_enc / t_base:.2f}")


def bench_points(n_points: int, repeat: int) -> None:
    from pyafx.authoring import PointSamples, encode_point_cloud

    rng = np.random.default_rng(0)
    p = rng.normal(size=(n_points, 3))
    p /= np.linalg.norm(p, axis=1, keepdims=True)
    col = np.concatenate([rng.uniform(0, 1, (n_points, 3)), np.ones((n_points, 1))], 1).astype(np.float32)
    res = int(np.sqrt(n_points / 4))            # about one point per pixel per hemisphere
    given = PointSamples(p, col, p.astype(np.float32))
    bare = PointSamples(p, col, None)
    t_given = best_of(lambda: encode_point_cloud(given, resolution=res, axes="3"), repeat)
    t_est = best_of(lambda: encode_point_cloud(bare, resolution=res, axes="3"), max(1, repeat // 2))
    keys = rng.integers(0, 1 << 30, (2, n_points))
    t_base = best_of(lambda: np.lexsort(keys), repeat)
    print(f"{n_points / 1e6:.2f} M-point cloud -> PointTextureV2 x3 ({res}²): {t_given:.2f} s with "
          f"normals given, {t_est:.2f} s estimating them (target <= 2 s); baseline lexsort "
          f"{t_base:.3f} s, ratio {t_given / t_base:.1f}")


def bench_ewa(repeat: int) -> None:
    from benchmarks.bench_splat import make_scene
    from pyafx.render.framebuffer import Framebuffer
    from pyafx.render.splat import splat

    surfels, cam = make_scene(1000, 1024)
    configs = {
        "defaults (view weight q², coverage alpha, max rule 0.15 px²)": {},
        "same low-pass, view weighting and coverage off": dict(view_weight=0.0, edge_alpha=False),
        "earlier default blending (convolve 1 px², no view weight, no coverage)":
            dict(view_weight=0.0, edge_alpha=False, lowpass_mode="convolve", lowpass_var_px2=1.0),
        "earlier low-pass with view weighting + coverage": dict(lowpass_mode="convolve",
                                                                lowpass_var_px2=1.0),
    }
    times = {k: [] for k in configs}
    for kw in configs.values():                      # warm-up
        splat(surfels, cam, Framebuffer.create(1024, 1024), **kw)
    for _ in range(repeat):                          # interleaved: the load drifts
        for name, kw in configs.items():
            fb = Framebuffer.create(1024, 1024)
            t0 = time.perf_counter()
            splat(surfels, cam, fb, **kw)
            times[name].append(time.perf_counter() - t0)
    best = {k: min(v) for k, v in times.items()}
    names = list(configs)
    print("EWA frame, bench_splat scene (1M surfels, 1024²), best of", repeat)
    for k in names:
        print(f"  {best[k] * 1e3:8.1f} ms  {k}")
    print(f"  view weighting + coverage cost: {best[names[0]] / best[names[1]]:.3f}x with the new "
          f"low-pass, {best[names[3]] / best[names[2]]:.3f}x with the earlier one (target <= 1.10); "
          f"the new default frame vs the earlier default: {best[names[0]] / best[names[2]]:.3f}x")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--triangles", type=int, default=1_000_000)
    ap.add_argument("--points", type=int, default=1_000_000)
    ap.add_argument("--res", type=int, default=512)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--skip", default="", help="comma list of box,points,ewa to skip")
    a = ap.parse_args(argv)
    skip = set(a.skip.split(",")) - {""}
    t0 = time.perf_counter()
    if "box" not in skip:
        bench_box(a.triangles, a.res, a.repeats)
    if "points" not in skip:
        bench_points(a.points, a.repeats)
    if "ewa" not in skip:
        bench_ewa(a.repeats)
    print(f"(total {time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
