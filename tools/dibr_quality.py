"""DIBR rendering quality against the source mesh: writes docs/dibr-quality.md.

Run from the repository root::

    python tools/dibr_quality.py [--views 24] [--res 256 512] [--only torus,cavity]

For every object (generated: sphere, checker torus, textured box, cavity block;
Khronos glTF: AnimatedMorphCube, AnimatedMorphSphere, MorphStressTest from
``tests/conftest.TESTDATA``), every layout (box, point) and resolution (256², 512²),
``pyafx.make_dibr`` encodes the mesh; the DIBR object is rendered with the default
settings from ``--views`` novel viewpoints (a Fibonacci sphere around the object) at
the layout's resolution, and the mesh with the same camera, supersampled 4× (box
filter), is the reference. Reported per row (mean and worst view):

* silhouette IoU (alpha > ½ in each image);
* PSNR (dB, RGB over the union of the two silhouettes, on black);
* holes: pixels inside the mesh's silhouette eroded by one pixel where the DIBR
  image shows background.

One picture per row (mesh | DIBR | ×4 error, for the worst view) goes to
docs/images/dibr_quality_<object>_<layout>_<res>.png.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import pyafx  # noqa: E402
import pyafx.dibr  # noqa: E402,F401  (pyafx.make_dibr)
from pyafx.base.geometry import rotation_from_matrix  # noqa: E402
from pyafx.draw.camera import Camera  # noqa: E402
from pyafx.pipeline.render_scene import save_png  # noqa: E402

BG = (0.0, 0.0, 0.0, 0.0)


def fibonacci_dirs(n: int) -> np.ndarray:
    """``n`` unit vectors spread evenly over the sphere (golden-angle spiral)."""
    k = np.arange(n) + 0.5
    y = 1.0 - 2.0 * k / n
    r = np.sqrt(1.0 - y * y)
    phi = k * np.pi * (3.0 - np.sqrt(5.0))
    return np.stack([r * np.cos(phi), y, r * np.sin(phi)], 1)


def novel_cameras(lo, hi, n: int, size: int, fov_rad: float = 0.6) -> list[Camera]:
    """Cameras on a sphere around the box, looking at its centre, framing its bounding sphere."""
    return [camera_towards(d, lo, hi, size, fov_rad) for d in fibonacci_dirs(n)]


def camera_towards(direction, lo, hi, size: int, fov_rad: float = 0.6) -> Camera:
    """A camera on the ray from the box's centre along ``direction``, looking back at it."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    c = (lo + hi) / 2
    radius = np.linalg.norm(hi - lo) / 2
    dist = radius / np.sin(fov_rad / 2) * 1.05
    cams = []
    for d in [np.asarray(direction, float) / np.linalg.norm(direction)]:
        eye = c + dist * d
        f = -d
        up = np.array([0.0, 1, 0]) if abs(f[1]) < 0.95 else np.array([1.0, 0, 0])
        x = np.cross(f, up)
        x /= np.linalg.norm(x)
        R = np.stack([x, np.cross(x, f), -f], 1)
        cams.append(Camera(position=tuple(eye), orientation=tuple(rotation_from_matrix(R)),
                           fov_rad=fov_rad, width_px=size, height_px=size,
                           near=max(dist - 2 * radius, 1e-3), far=dist + 2 * radius))
    return cams[0]


def erode(mask: np.ndarray, r: int = 1) -> np.ndarray:
    out = mask.copy()
    for dy in range(-r, r + 1):
        for dx in range(-r, r + 1):
            out &= np.roll(np.roll(mask, dy, 0), dx, 1)
    return out


def compare(ref: np.ndarray, img: np.ndarray) -> dict:
    """IoU, PSNR and holes of ``img`` against ``ref`` ((H, W, 4) straight-alpha RGBA)."""
    a, b = ref[..., 3] > 0.5, img[..., 3] > 0.5
    union = a | b
    iou = float((a & b).sum() / max(union.sum(), 1))
    pa = ref[..., :3] * ref[..., 3:4]
    pb = img[..., :3] * img[..., 3:4]
    mse = float(np.mean((pa[union] - pb[union]) ** 2)) if union.any() else 0.0
    psnr = 10 * np.log10(1.0 / mse) if mse > 0 else float("inf")
    holes = int((erode(a, 1) & (img[..., 3] == 0)).sum())
    return {"iou": iou, "psnr": psnr, "holes": holes}


def error_image(ref: np.ndarray, img: np.ndarray, gain: float = 4.0) -> np.ndarray:
    pa = ref[..., :3] * ref[..., 3:4]
    pb = img[..., :3] * img[..., 3:4]
    e = np.clip(np.abs(pa - pb).max(axis=2, keepdims=True) * gain, 0, 1)
    out = np.concatenate([e, e, e, np.ones_like(e)], 2)
    return out.astype(np.float32)


def on_white(img: np.ndarray) -> np.ndarray:
    out = img.copy()
    out[..., :3] = img[..., :3] * img[..., 3:4] + (1 - img[..., 3:4])
    out[..., 3] = 1
    return out


def sources(work: Path, only=None) -> dict:
    """name -> (scene, kind of colouring) for every object of the table."""
    sys.path.insert(0, str(ROOT / "tests"))
    from tests.conftest import TESTDATA
    from tests.dibr import mesh_shapes as ms

    out = {
        "sphere": (lambda: ms.sphere(), "smooth, unlit"),
        "torus": (lambda: ms.torus(), "hard checker, unlit"),
        "box": (lambda: ms.textured_box(work / "box"), "textured, lit"),
        "cavity": (lambda: ms.cavity_block(), "smooth, unlit, a well"),
    }
    for name in ("AnimatedMorphCube", "AnimatedMorphSphere", "MorphStressTest"):
        folder = Path(TESTDATA) / "gltf-morph" / name / "glTF"
        files = sorted(folder.glob("*.gltf")) if folder.exists() else []
        if files:
            out[name] = ((lambda f=files[0]: pyafx.load(f)), "glTF, lit")
    return {k: v for k, v in out.items() if only is None or k in only}


#: Variance (px², at the view's resolution) of the Gaussian that bounds a Gaussian
#: reconstruction at 1:1 sampling: the kernel's own σ = ½ of a one-pixel cutoff radius
#: (0.25 px²), which the default low-pass (max rule, 0.15 px²) does not widen.
BOUND_VAR_PX2 = 0.25


def references(scene, cams, ss: int = 4):
    """Per camera: the 4× supersampled mesh image (box filtered) and the same image
    filtered by the Gaussian of :data:`BOUND_VAR_PX2` first (docs/ewa-quality.md's
    "ideal G": the best any Gaussian reconstruction at 1:1 sampling can score)."""
    from scipy.ndimage import gaussian_filter

    from pyafx.draw.raster import downsample_box

    out = []
    for cam in cams:
        hi = np.asarray(pyafx.render(scene, camera=cam.with_size(cam.width_px * ss, cam.height_px * ss),
                                     background=BG), np.float64)
        pre = hi.copy()
        pre[..., :3] *= pre[..., 3:4]
        sig = np.sqrt(BOUND_VAR_PX2) * ss
        blur = np.stack([gaussian_filter(pre[..., k], sig) for k in range(4)], -1)
        blur[..., :3] /= np.maximum(blur[..., 3:4], 1e-9)
        out.append((downsample_box(hi.astype(np.float32), ss), downsample_box(blur.astype(np.float32), ss)))
    return out


def measure(dibr, cams, refs):
    rows, worst = [], None
    for cam, (ref, bound) in zip(cams, refs):
        img = pyafx.render(dibr, camera=cam, background=BG)
        m = compare(ref, img)
        m["bound"] = compare(ref, bound)["psnr"]
        rows.append(m)
        if worst is None or m["psnr"] < worst[0]["psnr"]:
            worst = (m, ref, img)
    return rows, worst


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--views", type=int, default=24)
    ap.add_argument("--res", type=int, nargs="+", default=[256, 512])
    ap.add_argument("--layouts", nargs="+", default=["box", "point"])
    ap.add_argument("--only", default=None, help="comma-separated object names")
    ap.add_argument("--out", default=str(ROOT / "docs"))
    ap.add_argument("--work", default="/tmp/pyafx-dibr-quality")
    a = ap.parse_args(argv)
    docs = Path(a.out)
    (docs / "images").mkdir(parents=True, exist_ok=True)
    work = Path(a.work)
    only = set(a.only.split(",")) if a.only else None
    table = []
    for name, (build, what) in sources(work, only).items():
        scene = build()
        from pyafx.pipeline.authoring import _bounds, _scene_meshes

        lo, hi = _bounds(np.concatenate([m.positions for m in _scene_meshes(scene, 0.0)]))
        for res in a.res:
            cams = novel_cameras(lo, hi, a.views, res)
            refs = references(scene, cams)
            for layout in a.layouts:
                t0 = time.perf_counter()
                dibr = pyafx.make_dibr(scene, work / f"{name}_{layout}_{res}", layout=layout,
                                       resolution=res)
                t_make = time.perf_counter() - t0
                rows, (wm, ref, img) = measure(dibr, cams, refs)
                iou = [r["iou"] for r in rows]
                ps = [r["psnr"] for r in rows]
                holes = [r["holes"] for r in rows]
                pic = f"images/dibr_quality_{name}_{layout}_{res}.png"
                from pyafx.cli.commands.gallery import side_by_side

                save_png(docs / pic, side_by_side([on_white(ref), on_white(img), error_image(ref, img)]))
                row = dict(name=name, what=what, layout=layout, res=res, iou_mean=np.mean(iou),
                           iou_min=np.min(iou), psnr_mean=np.mean(ps), psnr_min=np.min(ps),
                           holes_max=int(np.max(holes)), holes_sum=int(np.sum(holes)), pic=pic,
                           bound=float(np.mean([r["bound"] for r in rows])),
                           t_make=t_make)
                table.append(row)
                print(f"{name:20s} {layout:6s} {res:4d}  IoU {row['iou_mean']:.4f} (min {row['iou_min']:.4f})"
                      f"  PSNR {row['psnr_mean']:.2f} (min {row['psnr_min']:.2f})  holes max {row['holes_max']}"
                      f"  bound {row['bound']:.2f}  make {t_make:.2f}s", flush=True)
                write_doc(docs / "dibr-quality.md", table, a.views)   # partial results as they come
    write_doc(docs / "dibr-quality.md", table, a.views)
    return 0


def write_doc(path: Path, table: list[dict], n_views: int) -> None:
    lines = [
        "# DIBR made from meshes: rendering quality against the mesh",
        "",
        "Generated by `python tools/dibr_quality.py` (see its docstring for the method): each",
        "object is made into DIBR with `pyafx.make_dibr` (default maps, 16-bit depth), rendered",
        f"with default settings from {n_views} novel views at the layout's resolution, and compared",
        "with the mesh rendered by the same camera, supersampled 4×. PSNR is over the union of",
        "the two silhouettes; holes are background pixels inside the mesh silhouette eroded by",
        "1 px (worst view). *Gaussian bound*: the mesh image filtered by a Gaussian of",
        "variance 0.25 px² (a Gaussian reconstruction's own blur at 1:1 sampling) against the",
        "same reference — what any EWA renderer can at best score (docs/ewa-quality.md).",
        "Pictures: mesh | DIBR | 4× error, worst view of each row.",
        "",
        f"`make s` is the wall time of `pyafx.make_dibr` on the shared 2-core machine (other",
        "sessions running): a rough figure; benchmarks/bench_dibr_make.py measures speed.",
        "(The MorphStressTest rows come from a second run, `--only MorphStressTest`, after the",
        "point layout's default became every layer; the other objects need at most 4 layers",
        "along any axis, so their rows do not depend on that default.)",
        "",
        "| object | colouring | layout | res | IoU mean (min) | PSNR dB mean (min) | Gaussian bound dB | holes (worst view) | make s | picture |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in table:
        lines.append(f"| {r['name']} | {r['what']} | {r['layout']} | {r['res']}² | {r['iou_mean']:.4f} "
                     f"({r['iou_min']:.4f}) | {r['psnr_mean']:.2f} ({r['psnr_min']:.2f}) | {r['bound']:.2f} | "
                     f"{r['holes_max']} | {r['t_make']:.1f} | [png]({r['pic']}) |")
    lines.append("")
    lines.append(NOTES)
    path.write_text("\n".join(lines) + "\n")


def table_from_log(text: str) -> list[dict]:
    """Rows back from this tool's printed lines (to rewrite the doc without rerunning)."""
    import re

    rows = []
    pat = re.compile(r"(\S+)\s+(\S+)\s+(\d+)\s+IoU ([\d.]+) \(min ([\d.]+)\)\s+PSNR ([\d.inf]+) "
                     r"\(min ([\d.inf]+)\)\s+holes max (\d+)\s+bound ([\d.inf]+)\s+make ([\d.]+)s")
    what = {"sphere": "smooth, unlit", "torus": "hard checker, unlit", "box": "textured, lit",
            "cavity": "smooth, unlit, a well", "AnimatedMorphCube": "glTF, lit",
            "AnimatedMorphSphere": "glTF, lit", "MorphStressTest": "glTF, textured, lit"}
    for m in pat.finditer(text):
        name, layout, res = m.group(1), m.group(2), int(m.group(3))
        rows.append(dict(name=name, what=what.get(name, ""), layout=layout, res=res,
                         iou_mean=float(m.group(4)), iou_min=float(m.group(5)),
                         psnr_mean=float(m.group(6)), psnr_min=float(m.group(7)),
                         holes_max=int(m.group(8)), bound=float(m.group(9)), t_make=float(m.group(10)),
                         pic=f"images/dibr_quality_{name}_{layout}_{res}.png"))
    return rows


NOTES = """## Targets (512², box layout unless said) and why they are or are not met

| target | result |
|---|---|
| IoU ≥ 0.99, 0 holes | **met** for the sphere, the textured box, AnimatedMorphCube and AnimatedMorphSphere in both layouts; for the checker torus and the cavity block **with the point layout only**; **not met**: torus box (IoU 0.9867, 0.0033 short; 380 holes), cavity box (0.9598; 17966 holes), MorphStressTest box (0.9163; 5746 holes) and point (0.9891, 0.0009 short; 2 holes in the worst view) |
| PSNR ≥ 30 dB, smooth or textured | **met**: sphere 33.2, textured box 39.0, AnimatedMorphCube 38.6, AnimatedMorphSphere 37.0 (box and point alike), cavity with the point layout 36.5; **not met**: cavity box 28.1 (missing walls), MorphStressTest box 21.2 and point 26.8 (3.2 dB short) |
| PSNR ≥ 25 dB, checker torus | **met with the point layout** (29.1 dB; its Gaussian bound is 30.6 dB); the box layout reaches 24.4 dB (0.6 dB short): its holes |

Why the rest falls short:

- *The box-layout holes are surfaces no box view sees*, not samples whose splats are too
  small. Measured (512², 6 novel views): the mesh surface sampled at 200 000 points, a
  KD-tree on the decoded DIBR samples, and the mesh point under every hole pixel. Torus:
  1.8% of its area lies farther than 1.5 sample spacings from every sample, and 1226 of
  its 1237 hole pixels lie on such surface (the inner ring, hidden from the ±x/±z views
  by the ring's far side); cavity block: 18.6% of its area, 26912 of 26946 hole pixels
  (the well's walls); MorphStressTest: 25.1% of its area, 10549 of 10861 hole pixels (each
  bar hides its neighbours' sides from the ±x views). Under the holes the best box axis
  has a median cos θ of 0.94–1.00 if occlusion is ignored: the surfaces face a box view
  and are hidden from it. No splat-size estimate fills a surface that has no samples;
  the point layout (every surface along x, y and z rays) or an orbit layout does.
- *MorphStressTest, point layout.* Every surface is now sampled (the point layout keeps
  every layer by default; a cap of 8 dropped 48% of the x-axis samples, 16 layers through
  the bars, and left 4657 holes). What remains is edges: the base's 1-px grid lines and
  the bars' rounded rims, 4–8 samples across, and surfaces closer than a splat radius
  blending (pass-2 depth tolerance) where a bar stands on the base.
- *Gaussian bound.* A Gaussian reconstruction at 1:1 sampling blurs by its own kernel
  (σ = ½ px), so even perfect samples score at most the *Gaussian bound* column against
  the box-filtered mesh: 30.6 dB for the hard-edged checker torus at 512², 41–44 dB for
  the smooth objects. The checker's edges are the rest of its gap.
- *Silhouettes.* The remaining error of the smooth objects is a one-pixel ring at the
  silhouette (coverage alpha vs the 4×4 box-filtered mesh edge; where two box views both
  sample the rim their weights add, so the DIBR edge sits ~0.2 px outside).
"""


if __name__ == "__main__":
    raise SystemExit(main())
