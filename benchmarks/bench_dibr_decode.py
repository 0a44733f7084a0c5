"""DIBR decoding speed: ``python -m benchmarks.bench_dibr_decode [--size 1024] [--repeat 5]``.

1. One perspective 1024² SimpleTextureV2 (8-bit colour, 16-bit depth, 8-bit normal
   map) of a sphere, decoded to surfels; compared, in the same run, with Open3D's
   ``PointCloud.create_from_depth_image`` on the same depth image when Open3D is
   installed, and with a plain-numpy back-projection (positions only) always.
2. A BoxTexture: six orthographic 1024² views of the same kind (target < 0.3 s).

Decoding runs from images already in memory (a warm :class:`TextureLoader`);
the PNG loading time is reported separately. Figures are medians of ``--repeat``
(at least 7) rounds after one warm-up; the perspective view's decode, its depth-only
decode and the numpy anchor alternate (:func:`benchmarks.common.alternate`).
Targets (issue 25): BoxTexture ≤ 0.2 s; full decode ≤ 0.8× Open3D (not installed on
the development machine: the numpy back-projection is the stated anchor there).
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np

import pyafx
import pyafx.dibr
from pyafx.media.images import save_image

from .common import alternate, median_of, print_load, record

N = pyafx.Node


def _best(fn, repeat: int) -> float:
    """Median of at least 7 rounds (the old name: it was the best of ``repeat``)."""
    return median_of(fn, max(7, repeat))


def _rot(axis, angle):
    from pyafx.base.geometry import rotation_matrix

    return rotation_matrix((*axis, angle))


def sphere_images(size: int, *, ortho: bool, axis=(0, 1, 0), angle=0.0, dist=3.0, fov=0.9,
                  near=1.0, far=5.0):
    """Ray-cast a unit sphere: (colour u8 RGB, depth u16, normal u8 RGB), VRML order."""
    R = _rot(axis, angle)
    pos = R @ [0, 0, dist]
    j, i = np.mgrid[0:size, 0:size]
    u, v = (i + 0.5) / size, (j + 0.5) / size
    if ortho:
        o = np.stack([(u - 0.5) * 2.4, (v - 0.5) * 2.4, 0 * u], -1) @ R.T + pos
        d = np.broadcast_to(R @ [0, 0, -1.0], o.shape)
    else:
        t = np.tan(fov / 2)
        d = np.stack([(2 * u - 1) * t, (2 * v - 1) * t, -np.ones_like(u)], -1) @ R.T
        o = np.broadcast_to(pos, d.shape)
    b = (o * d).sum(-1)
    a = (d * d).sum(-1)
    disc = b * b - a * ((o * o).sum(-1) - 1)
    hit = disc > 0
    tt = np.where(hit, (-b - np.sqrt(np.maximum(disc, 0))) / a, np.nan)
    p = o + tt[..., None] * d
    depth = np.zeros((size, size, 1), np.uint16)
    depth[hit, 0] = np.round(1 + (1 - (tt[hit] - near) / (far - near)) * 65534)
    normal = np.round((np.nan_to_num(p) + 1) / 2 * 255).astype(np.uint8)
    colour = np.clip(np.nan_to_num(p) * 127 + 128, 0, 255).astype(np.uint8)
    fields = dict(position=tuple(pos), orientation=(*axis, angle), nearPlane=near, farPlane=far,
                  orthographic=ortho, fieldOfView=(2.4, 2.4) if ortho else (fov, fov))
    return colour, depth, normal, fields


def _view_node(folder: Path, name: str, size: int, **kw):
    colour, depth, normal, fields = sphere_images(size, **kw)
    for suffix, img in (("t", colour), ("d", depth), ("n", normal)):
        save_image(folder / f"{name}_{suffix}.png", img)
    st = N("SimpleTextureV2", texture=N("ImageTexture", url=[f"{name}_t.png"]),
           depth=N("ImageTexture", url=[f"{name}_d.png"]),
           normal=N("ImageTexture", url=[f"{name}_n.png"]))
    return N("DepthImageV2", diTexture=st, **fields), depth


def _numpy_backproject(depth: np.ndarray, fov: float, near: float, far: float) -> np.ndarray:
    """The plain-numpy baseline: pixels with d > 0 → camera-space points (positions only)."""
    h, w = depth.shape[:2]
    d = depth[..., 0].astype(np.float64)
    jj, ii = np.nonzero(d > 0)
    dd = d[jj, ii]
    dist = near + (1 - (dd - 1) / 65534) * (far - near)
    t = np.tan(fov / 2)
    x = (2 * (ii + 0.5) / w - 1) * t * dist
    y = (2 * (jj + 0.5) / h - 1) * t * dist
    return np.stack([x, y, -dist], 1).astype(np.float32)


def _open3d_timer(depth: np.ndarray, fov: float, far: float, repeat: int):
    try:
        import open3d as o3d
    except Exception as e:  # ImportError, or a missing system library
        return None, f"Open3D not available ({type(e).__name__}: {str(e)[:80]})"
    h, w = depth.shape[:2]
    f = (w / 2) / np.tan(fov / 2)
    intr = o3d.camera.PinholeCameraIntrinsic(w, h, f, f, w / 2 - 0.5, h / 2 - 0.5)
    # Open3D reads z = value / depth_scale: give it the same image (file row order)
    img = o3d.geometry.Image(np.ascontiguousarray(depth[::-1, :, 0]))
    pts = []

    def run():
        pts[:] = [o3d.geometry.PointCloud.create_from_depth_image(
            img, intr, depth_scale=65535.0 / far, depth_trunc=far * 2, stride=1)]

    return _best(run, repeat), f"Open3D {o3d.__version__}, {len(pts[0].points)} points"


def decode_stages(scene, loader, rounds: int, n_samples: int) -> dict[str, float]:
    """Seconds per decode by stage, from cProfile's own-time over ``rounds`` decodes,
    with the memory floor of the outputs (fresh arrays written once) beside them."""
    import cProfile
    import pstats

    pr = cProfile.Profile()
    pr.enable()
    for _ in range(rounds):
        pyafx.dibr.decode(scene, loader=loader)
    pr.disable()
    own, cum = {}, {}
    for (file, _line, fn), row in pstats.Stats(pr).stats.items():
        own[fn] = own.get(fn, 0.0) + row[2]
        cum[fn] = cum.get(fn, 0.0) + row[3]
    total = sum(own.values())
    # cumulative for the kernel: its chunks run under run_ranges (threads, and the
    # calling thread's share inside run_ranges' closure), not as _build's own time
    st = {"surfel kernel (samples._build: camera maths, colour, normal decode, splat axes)": cum.get("_build", 0.0),
          "visible-pixel list (numpy nonzero)": own.get("<method 'nonzero' of 'numpy.ndarray' objects>", 0.0),
          "8-bit images widened to 16 bits (_flat_u16)": own.get("_flat_u16", 0.0)}
    st["everything else (node checks, paths, allocation)"] = total - sum(st.values())
    st = {k: v / rounds for k, v in st.items()}

    def write_outputs():       # what any decoder of these six attributes must write
        for cols, dt in ((3, np.float32), (4, np.float32), (3, np.float32), (3, np.float32),
                         (3, np.float32), (3, np.int32)):
            np.empty((n_samples, cols), dt).fill(1)
    st["memory floor: six fresh output arrays written once (76 B/sample)"] = median_of(write_outputs, rounds)
    return st


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=1024)
    ap.add_argument("--repeat", type=int, default=7)
    args = ap.parse_args(argv)
    size, rep = args.size, args.repeat
    la0 = print_load("start")
    print(f"DIBR decode benchmark, {size}x{size} views, median of {max(7, rep)} rounds, "
          f"{os.cpu_count()} CPU(s), numba threads {__import__('numba').get_num_threads()}")
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        # ---- one perspective view
        di, depth = _view_node(folder, "p", size, ortho=False)
        scene = pyafx.Scene(roots=[N("Group", children=[di])], path=folder / "p.bt")
        loader = pyafx.dibr.TextureLoader(folder)
        t0 = time.perf_counter()
        s = pyafx.dibr.decode(scene, loader=loader)           # loads the PNGs, fills the cache
        t_first = time.perf_counter() - t0
        depth_only = pyafx.Scene(roots=[N("DepthImageV2", **{k: di.get(k) for k in (
            "position", "orientation", "fieldOfView", "nearPlane", "farPlane", "orthographic")},
            diTexture=N("SimpleTextureV2", depth=di.get("diTexture").get("depth")))],
            path=folder / "d.bt")
        med = alternate({"full": lambda: pyafx.dibr.decode(scene, loader=loader),
                         "depth": lambda: pyafx.dibr.decode(depth_only, loader=loader),
                         "numpy": lambda: _numpy_backproject(depth, 0.9, 1.0, 5.0)}, max(7, rep))
        t_ours, t_depth, t_np = med["full"], med["depth"], med["numpy"]
        t_load = max(t_first - t_ours, 0.0)
        mpx = size * size / t_ours / 1e6
        print(f"perspective SimpleTextureV2 (colour + 16-bit depth + normal map): "
              f"{len(s)} surfels in {t_ours * 1e3:.1f} ms = {mpx:.1f} Mpixel/s "
              f"(PNG loading {t_load * 1e3:.0f} ms, separate)")
        print(f"  same view, depth only: {t_depth * 1e3:.1f} ms")
        print(f"  plain numpy back-projection (positions only): {t_np * 1e3:.1f} ms -> "
              f"ratio ours/numpy {t_ours / t_np:.2f} (full), {t_depth / t_np:.2f} (depth only)")
        st = decode_stages(scene, loader, max(7, rep), len(s))
        print(f"  stages of the full decode (cProfile own time, mean of {max(7, rep)} decodes):")
        for name, t in st.items():
            print(f"    {name:<84s} {t * 1e3:6.1f} ms")
        t_o3d, note = _open3d_timer(depth, 0.9, 5.0, rep)
        if t_o3d is None:
            print(f"  {note}: skipped the Open3D comparison")
        else:
            print(f"  {note}: {t_o3d * 1e3:.1f} ms -> ratio ours/Open3D {t_ours / t_o3d:.2f} (full), "
                  f"{t_depth / t_o3d:.2f} (depth only)   target <= 1.0")

        # ---- BoxTexture: six orthographic views, one object
        faces = [((0, 1, 0), 0.0), ((0, 1, 0), np.pi), ((0, 1, 0), np.pi / 2),
                 ((0, 1, 0), -np.pi / 2), ((1, 0, 0), np.pi / 2), ((1, 0, 0), -np.pi / 2)]
        views = [_view_node(folder, f"b{k}", size, ortho=True, axis=a, angle=g, dist=2.0, near=0.5,
                            far=3.5)[0] for k, (a, g) in enumerate(faces)]
        box = pyafx.Scene(roots=[N("Transform", children=views)], path=folder / "box.bt")
        bl = pyafx.dibr.TextureLoader(folder)
        t0 = time.perf_counter()
        sb = pyafx.dibr.decode(box, loader=bl)
        t_first = time.perf_counter() - t0
        t_box = _best(lambda: pyafx.dibr.decode(box, loader=bl), rep)
        print(f"BoxTexture 6 x {size}^2 (orthographic, colour + 16-bit depth + normals): "
              f"{len(sb)} surfels in {t_box:.3f} s = {6 * size * size / t_box / 1e6:.1f} Mpixel/s "
              f"(target <= 0.2 s; PNG loading {max(t_first - t_box, 0):.2f} s, separate)")
    return record("bench_dibr_decode", view_full_s=t_ours, view_depth_only_s=t_depth, numpy_anchor_s=t_np,
                  full_vs_numpy=t_ours / t_np, open3d_s=t_o3d, open3d_note=note,
                  boxtexture_s=t_box, boxtexture_surfels=len(sb),
                  view_stages_ms={k: round(v * 1e3, 2) for k, v in st.items()},
                  load_average_start=la0, load_average_end=print_load("end"))


if __name__ == "__main__":
    main()
