"""Anti-aliasing quality of EWA splatting: a checkerboard plane at grazing angles.

A plane z = 0 carrying an analytic checkerboard is sampled as a regular grid of
surfels (the colour of each is the checker value at its centre; cutoff radius =
spacing, as DIBR's pixel-footprint splats) and seen from height 1 with the camera
pitched ``pitch`` degrees away from straight down. Each renderer variant is compared
(PSNR, grey channel) with an independent reference: 16×16 rays per pixel — a 1-px
box filter — intersected analytically with the same finite plane; rays that miss it
(above the horizon, ``t <= 0``, or past its far edge) see the background.

Prints one table row per scene and writes, per scene, the reference, every variant
and a ×4 error image as PNGs to the folder it prints (default: a temporary one),
and ``*__compare.png``: reference, EWA, basic, no low-pass, EWA max on top and their
errors below. Two more columns put the numbers in context: ``nearest`` (the plane
coloured by its nearest sample, box-filtered: what the samples hold) and ``ideal G
λ=1`` (the exact plane filtered with a Gaussian of variance 1 px²: the best any
renderer with EWA's default low-pass can do against this box reference).

Run: ``python -m benchmarks.bench_ewa_quality [--out DIR] [--quick]``
"""

from __future__ import annotations

import argparse
import math
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pyafx.drawables import Surfels
from pyafx.draw.camera import Camera
from pyafx.draw.framebuffer import Framebuffer
from pyafx.draw.splat import splat

#: Grey of the background (and of rays that miss the plane).
BACKGROUND = 0.5
#: Checker values (dark, light).
DARK, LIGHT = 0.1, 0.9


@dataclass(frozen=True)
class Scene:
    """One grazing-checkerboard configuration (lengths in plane units, angles in degrees)."""

    size: int = 128          # image side, px
    square: float = 0.25     # checker square side
    spacing: float = 0.02    # surfel grid spacing
    pitch: float = 75.0      # view axis angle from the plane's normal
    fov: float = 24.0        # full vertical (= horizontal) field of view
    far_edge: float = 20.0   # the plane ends at y = far_edge
    height: float = 1.0      # eye height above the plane

    def camera(self) -> Camera:
        return Camera(position=(0.0, 0.0, self.height),
                      orientation=(1.0, 0.0, 0.0, np.radians(self.pitch)),
                      fov_rad=np.radians(self.fov), width_px=self.size, height_px=self.size,
                      near=0.05, far=10.0 * self.far_edge)

    def label(self) -> str:
        return (f"{self.size}px sq{self.square:g} h{self.spacing:g} "
                f"pitch{self.pitch:g} fov{self.fov:g}")


def checker(x: np.ndarray, y: np.ndarray, square: float) -> np.ndarray:
    """Analytic checkerboard value at plane points ``(x, y)``."""
    return np.where((np.floor(x / square) + np.floor(y / square)) % 2 == 0, LIGHT, DARK)


def _plane_hits(cam: Camera, sc: Scene, px: np.ndarray, py: np.ndarray):
    """World (x, y) where the rays through screen points (px, py) meet z = 0, and a hit mask."""
    f = cam.focal_px
    d = np.stack([(px - 0.5 * sc.size) / f, -(py - 0.5 * sc.size) / f, -np.ones_like(px)], -1)
    d = d @ cam.rotation.T
    with np.errstate(divide="ignore", invalid="ignore"):
        t = -sc.height / d[..., 2]
    x, y = t * d[..., 0], t * d[..., 1]
    hit = (d[..., 2] < 0) & (t > 0) & (y <= sc.far_edge)
    return np.where(hit, x, 0.0), np.where(hit, y, 0.0), hit


def reference_image(sc: Scene, ss: int = 16) -> np.ndarray:
    """``(size, size)`` grey image: ``ss × ss`` box-filtered rays against the analytic plane."""
    cam = sc.camera()
    rows, cols = np.mgrid[0:sc.size, 0:sc.size].astype(np.float64)
    ref = np.zeros((sc.size, sc.size))
    for j in range(ss):
        for i in range(ss):
            x, y, hit = _plane_hits(cam, sc, cols + (i + 0.5) / ss, rows + (j + 0.5) / ss)
            ref += np.where(hit, checker(x, y, sc.square), BACKGROUND)
    return ref / (ss * ss)


def gaussian_filtered_image(sc: Scene, var_px2: float, ss: int = 8) -> np.ndarray:
    """The analytic plane filtered with a screen-space Gaussian of variance ``var_px2``.

    What a renderer with a perfect reconstruction and that low-pass (EWA's
    resampling filter without the kernel's own blur) would show: ``ss × ss`` rays per
    pixel over the image and a 3σ margin, weighted by the Gaussian of their offset
    from each pixel centre (separable).
    """
    cam = sc.camera()
    sigma = math.sqrt(var_px2)
    margin = int(math.ceil(3 * sigma)) + 1
    n = (sc.size + 2 * margin) * ss
    sub = (np.arange(n) + 0.5) / ss - margin                 # subsample centres, px
    py, px = np.meshgrid(sub, sub, indexing="ij")
    x, y, hit = _plane_hits(cam, sc, px, py)
    hi = np.where(hit, checker(x, y, sc.square), BACKGROUND)
    centres = np.arange(sc.size) + 0.5
    # (size, n) weights of the subsamples for each pixel centre, normalised per row
    wts = np.exp(-0.5 * (sub[None, :] - centres[:, None]) ** 2 / var_px2)
    wts /= wts.sum(axis=1, keepdims=True)
    return wts @ hi @ wts.T


def sampled_reference_image(sc: Scene, ss: int = 16) -> np.ndarray:
    """The reference of what the surfels *hold*: the box-filtered image of the plane
    coloured by its nearest surfel (each grid cell takes its centre's checker value).

    It shows how much the samples themselves lose against the analytic plane (edge
    positions snapped to the grid: none when the spacing divides the square, as the
    grid starts on a checker corner). Not a strict bound: smoother reconstructions
    can do better in the mean.
    """
    cam = sc.camera()
    h = sc.spacing
    rows, cols = np.mgrid[0:sc.size, 0:sc.size].astype(np.float64)
    ref = np.zeros((sc.size, sc.size))
    for j in range(ss):
        for i in range(ss):
            x, y, hit = _plane_hits(cam, sc, cols + (i + 0.5) / ss, rows + (j + 0.5) / ss)
            # the grid of surfels_for: centres at (k + 1/2)·h from x = -half_x, y = y_lo;
            # both origins are multiples of h only by accident, so snap in surfels_for's frame
            x0, y0 = _grid_origin(sc)
            xq = x0 + (np.floor((x - x0) / h) + 0.5) * h
            yq = y0 + (np.floor((y - y0) / h) + 0.5) * h
            ref += np.where(hit, checker(xq, yq, sc.square), BACKGROUND)
    return ref / (ss * ss)


def _grid_origin(sc: Scene) -> tuple[float, float]:
    """Lower-left corner (x, y) of the surfel grid of :func:`surfels_for`."""
    cam = sc.camera()
    edge = np.concatenate([np.linspace(0, sc.size, 65)] * 2)
    other = np.repeat([0.0, float(sc.size)], 65)
    bx, by, bhit = _plane_hits(cam, sc, np.concatenate([edge, other]), np.concatenate([other, edge]))
    y_lo = max(by[bhit].min() - 4 * sc.spacing, -sc.far_edge)
    half_x = np.abs(bx[bhit]).max() + 4 * sc.spacing if bhit.all() else \
        sc.far_edge * np.tan(np.radians(sc.fov)) + 4 * sc.spacing
    # start on a checker corner: with a spacing that divides the square, no grid cell
    # straddles an edge, and the samples hold the checkerboard exactly
    return (math.floor(-half_x / sc.square) * sc.square,
            math.floor(y_lo / sc.square) * sc.square)


def surfels_for(sc: Scene) -> Surfels:
    """Grid surfels on the part of the plane the camera sees (with a margin)."""
    cam = sc.camera()
    # the footprint of the frustum on the plane, from the rays through the image border
    edge = np.concatenate([np.linspace(0, sc.size, 65)] * 2)
    other = np.repeat([0.0, float(sc.size)], 65)
    _, by, bhit = _plane_hits(cam, sc, np.concatenate([edge, other]), np.concatenate([other, edge]))
    x0, y_lo = _grid_origin(sc)
    y_hi = sc.far_edge if not bhit.all() else min(by.max() + 4 * sc.spacing, sc.far_edge)
    xs = np.arange(x0, -x0 - sc.spacing / 2, sc.spacing) + sc.spacing / 2
    ys = np.arange(y_lo, y_hi - sc.spacing / 2, sc.spacing) + sc.spacing / 2
    x, y = (g.ravel() for g in np.meshgrid(xs, ys))
    # keep only what projects near the image: the frustum's side planes, 2 % margin
    p = np.stack([x, y, np.zeros_like(x)], 1) @ cam.view_matrix()[:3, :3].T + cam.view_matrix()[:3, 3]
    depth = -p[:, 2]
    lim = np.tan(np.radians(sc.fov) / 2) * 1.02
    keep = (depth > 0) & (np.abs(p[:, 0]) <= lim * depth + 2 * sc.spacing) & \
        (np.abs(p[:, 1]) <= lim * depth + 2 * sc.spacing)
    x, y = x[keep], y[keep]
    c = checker(x, y, sc.square)
    n = len(x)
    return Surfels(np.stack([x, y, np.zeros(n)], 1), np.stack([c, c, c, np.ones(n)], 1),
                   np.tile([sc.spacing, 0.0, 0.0], (n, 1)), np.tile([0.0, sc.spacing, 0.0], (n, 1)),
                   np.tile([0.0, 0.0, 1.0], (n, 1)))


#: The variants compared: name -> keyword arguments of :func:`pyafx.draw.splat.splat`.
#: "EWA" is the earlier default (Zwicker's convolution, λ = 1 px²); "default" today's
#: (Botsch's max rule, λ = 0.15 px², chosen by :func:`sweep`).
_OLD = {"lowpass_mode": "convolve", "lowpass_var_px2": 1.0}
VARIANTS = {
    "default": {},
    "EWA": _OLD,
    "EWA λ=0.25": {**_OLD, "lowpass_var_px2": 0.25},
    "no low-pass": {"lowpass_var_px2": 0.0},
    "basic": {"quality": "basic"},
    "EWA max": {"lowpass_mode": "max", "lowpass_var_px2": 1.0},
    "EWA σ=0.35": {**_OLD, "kernel_sigma_rel": 0.35},
    "EWA λ=1/12": {**_OLD, "lowpass_var_px2": 1 / 12},
}


def render_variant(sc: Scene, surfels: Surfels, **kw) -> np.ndarray:
    """Grey image of ``surfels`` rendered with :func:`splat` options ``kw``."""
    fb = Framebuffer.create(sc.size, sc.size, (BACKGROUND, BACKGROUND, BACKGROUND, 1.0))
    splat(surfels, sc.camera(), fb, **kw)
    return fb.color[..., 0].astype(np.float64)


def psnr_db(img: np.ndarray, ref: np.ndarray) -> float:
    """Peak signal-to-noise ratio (peak 1) in dB."""
    mse = float(np.mean((img - ref) ** 2))
    return 10 * math.log10(1.0 / mse) if mse > 0 else math.inf


def measure(sc: Scene, variants=None, out: Path | None = None) -> dict[str, float]:
    """PSNR (dB) of each variant on scene ``sc``; writes PNGs to ``out`` if given.

    Examples
    --------
    >>> r = measure(Scene(size=32, square=0.5, spacing=0.04, pitch=60, fov=20),
    ...             {"EWA": {}})
    >>> 15 < r["EWA"] < 60
    True
    """
    variants = VARIANTS if variants is None else variants
    ref = reference_image(sc)
    surfels = surfels_for(sc)
    result = {"nearest": psnr_db(sampled_reference_image(sc), ref),
              "ideal G λ=1": psnr_db(gaussian_filtered_image(sc, 1.0), ref)}
    imgs = {"reference": ref}
    for name, kw in variants.items():
        img = render_variant(sc, surfels, **kw)
        result[name] = psnr_db(img, ref)
        imgs[name] = img
        imgs[name + " error x4"] = 0.5 + 4 * (img - ref)
    if out is not None:
        from PIL import Image

        out.mkdir(parents=True, exist_ok=True)
        stem = sc.label().replace(" ", "_")
        def to8(img):
            return (np.clip(img, 0, 1) * 255 + 0.5).astype(np.uint8)

        for name, img in imgs.items():
            safe = name.replace(' ', '_').replace('=', '').replace('λ', 'lam').replace('σ', 's')
            Image.fromarray(to8(img)).save(out / f"{stem}__{safe.replace('/', '_')}.png")
        # side by side: reference and the variants on top, their errors (×4) below
        shown = [n for n in ("EWA", "basic", "no low-pass", "EWA max") if n in variants]
        top = [ref] + [imgs[n] for n in shown]
        bottom = [np.full_like(ref, 0.5)] + [imgs[n + " error x4"] for n in shown]
        gap = np.ones((sc.size, 4))
        rows = [np.hstack(sum(([im, gap] for im in r), [])[:-1]) for r in (top, bottom)]
        sheet = np.vstack([rows[0], np.ones((4, rows[0].shape[1])), rows[1]])
        Image.fromarray(to8(sheet)).save(out / f"{stem}__compare.png")
    return result


#: The scenes of the table: the test's scene first, then sizes, squares, angles.
SCENES = [
    Scene(),                                  # the earlier test's scene (0.25 / 0.02: edges between samples)
    Scene(square=0.2),
    Scene(square=0.1),
    Scene(square=0.5, spacing=0.01),
    Scene(square=0.2, pitch=80, fov=10),
    Scene(square=0.2, pitch=80, fov=24),      # the horizon is in view (rays with t <= 0)
    Scene(square=0.5, pitch=60, fov=30),      # not grazing: mostly magnified
    Scene(square=0.2, pitch=30, fov=10),      # close-up: splats of 10-14 px
    Scene(size=512, square=0.1, spacing=0.01, pitch=78, fov=10),
    Scene(size=512, square=2.0, spacing=0.02, pitch=80, fov=20),
]


#: Candidates for the default low-pass (issue 14, item 5): λ (px²) × combination rule.
SWEEP = {f"{mode} λ={name}": {"lowpass_mode": mode, "lowpass_var_px2": lam}
         for mode in ("convolve", "max")
         for name, lam in (("1/12", 1 / 12), ("0.15", 0.15), ("0.25", 0.25), ("0.5", 0.5), ("1", 1.0))}
NO_LOWPASS = {"lowpass_var_px2": 0.0}


def minified_fraction(sc: Scene) -> float:
    """Share of the pixels that see the plane where the surfel grid is minified: the
    projected sample spacing along its shorter screen axis is under one pixel.

    At a plane point seen at distance t, with the ray at angle θ from the normal, the
    spacing h projects to ``h·f/t`` across the tilt and ``h·f·cos θ/t`` along it
    (f: focal length in px); the smaller of the two decides.
    """
    cam = sc.camera()
    rows, cols = np.mgrid[0:sc.size, 0:sc.size].astype(np.float64) + 0.5
    x, y, hit = _plane_hits(cam, sc, cols, rows)
    if not hit.any():
        return 0.0
    d = np.stack([x, y, np.full_like(x, -sc.height)], -1)     # eye -> point, eye at height
    t = np.linalg.norm(d, axis=-1)
    cos_t = sc.height / t
    fwd = cam.rotation @ np.array([0.0, 0.0, -1.0])
    depth = np.einsum("...k,k->...", d, fwd)
    spacing_px = sc.spacing * cam.focal_px / depth * cos_t
    return float(np.mean(spacing_px[hit] < 1.0))


def choose_lowpass(rows: list[tuple[Scene, dict[str, float]]], candidates=SWEEP,
                   min_gain_db: float = 3.0, max_loss_db: float = 0.5):
    """The candidate with the best mean PSNR that beats no low-pass by ``min_gain_db``
    in every row where minification dominates (:func:`minified_fraction` > ½) and is
    never worse than it by more than ``max_loss_db`` in the others.

    Returns ``(name or None, {name: (mean, ok, reason)})``.
    """
    report = {}
    for name in candidates:
        mean = float(np.mean([r[name] for _, r in rows]))
        ok, why = True, ""
        for sc, r in rows:
            gain = r[name] - r["no low-pass"]
            if minified_fraction(sc) > 0.5:
                if gain < min_gain_db:
                    ok, why = False, f"+{gain:.2f} dB on minified {sc.label()}"
            elif gain < -max_loss_db:
                ok, why = False, f"{gain:.2f} dB on magnified {sc.label()}"
        report[name] = (mean, ok, why)
    passing = [n for n, (m, ok, _) in report.items() if ok]
    best = max(passing, key=lambda n: report[n][0]) if passing else None
    return best, report


def sweep(scenes, out: Path | None = None) -> None:
    """Print the candidates' PSNR per scene and the default the rule picks."""
    variants = {"no low-pass": NO_LOWPASS, **SWEEP}
    names = list(variants)
    print("PSNR dB against a 16x16 box-filtered analytic reference (low-pass candidates)")
    print(f"{'scene':<38}{'minified':>9}" + "".join(f"{n:>16}" for n in names))
    rows = []
    for sc in scenes:
        r = measure(sc, variants, out=out)
        rows.append((sc, r))
        print(f"{sc.label():<38}{minified_fraction(sc):>9.2f}" + "".join(f"{r[n]:>16.2f}" for n in names),
              flush=True)
    best, report = choose_lowpass(rows)
    for n, (mean, ok, why) in report.items():
        print(f"{n:<16} mean {mean:6.2f} dB  {'ok' if ok else 'fails: ' + why}")
    print(f"chosen default: {best}")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=None, help="folder for the PNGs")
    ap.add_argument("--quick", action="store_true", help="128-px scenes only")
    ap.add_argument("--sweep", action="store_true",
                    help="compare the low-pass candidates and print the default the rule picks")
    args = ap.parse_args(argv)
    out = args.out or Path(tempfile.mkdtemp(prefix="ewa_quality_"))
    scenes = [s for s in SCENES if not (args.quick and s.size > 128)]
    if args.sweep:
        sweep(scenes)
        return
    names = list(VARIANTS) + ["nearest", "ideal G λ=1"]
    print("PSNR dB against a 16x16 box-filtered analytic reference")
    print(f"{'scene':<38}" + "".join(f"{n:>13}" for n in names))
    for sc in scenes:
        r = measure(sc, out=out)
        print(f"{sc.label():<38}" + "".join(f"{r[n]:>13.2f}" for n in names), flush=True)
    print(f"images: {out}")


if __name__ == "__main__":
    main()
