"""EWA surface splatting of :class:`~pyafx.drawables.Surfels` into a :class:`Framebuffer`.

The method is Zwicker, Pfister, van Baar & Gross, "Surface Splatting" (SIGGRAPH 2001),
with the perspective-correct kernel evaluation of Botsch, Hornung, Zwicker & Kobbelt,
"High-quality surface splatting on today's GPUs" (PBG 2005). docs/standard.md §2 fixes the
kernel: a surfel's axes ``axis_u, axis_v`` span the *cutoff* ellipse
``{p + a·axis_u + b·axis_v : a² + b² <= 1}`` and the Gaussian inside has σ = ½ (in
``(a, b)`` units), so the cutoff sits at 2σ.

The maths, per surfel k (camera space, everything float64)
--------------------------------------------------------
* ``J`` (2×2, px per unit of ``(a, b)``): Jacobian of the screen projection applied
  to the tangent axes at the centre.
* Screen-space resampling filter (Zwicker 2001 eq. 13): covariance
  ``S = σ² J Jᵀ + λ I`` with λ = ``lowpass_var_px2``.
* Perspective-correct evaluation (Botsch 2005): each pixel's ray is intersected
  with the surfel's tangent plane, giving exact tangent coordinates ``d = (a, b)``
  and the fragment depth. The screen-space filter is pulled back into the tangent
  plane, ``M = Jᵀ S⁻¹ J``, and ``r² = dᵀ M d``. Where the projection is affine
  (orthographic, or small splats) this equals Zwicker's ``xᵀ S⁻¹ x`` exactly,
  because ``x = J d``; for large or close splats the ray/plane intersection keeps
  the reconstruction kernel where the surface really is, while ``M`` stays finite
  even for edge-on splats (``J`` singular), where the pull-back of a plain
  object-space evaluation would blow up.
* ``lowpass_mode="max"`` replaces the sum by Botsch et al.'s combination: ``S`` keeps
  the eigenvectors of ``σ²JJᵀ`` and takes ``max(eigenvalue, λ)`` along each (measured
  in docs/ewa-quality.md; off by default, docs/standard.md §2 specifies the convolution).
* Weight ``w = A·exp(-r²/2)`` inside the cutoff ``r² <= 1/σ_rel²`` (= 4), with
  ``A = σ²|det J| / sqrt(det S)``: the 2-D Gaussian's normalisation relative to a
  splat much larger than a pixel (``A → 1``), so sub-pixel splats weigh in by their
  screen area and the accumulated colour is an area-weighted average.

Passes (all deterministic: the screen is cut into tiles, each tile is owned by one
thread, and within a tile the surfels are visited in input order)
* setup: per surfel coefficients, culling, bounding box; binning into tiles;
* pass 1, visibility: nearest tangent-plane depth per pixel (in front of what
  ``fb.depth`` already holds), taken from the kernel cores (inside the cutoff
  ellipse) where any reach the pixel, so that extrapolated low-pass fringes of
  tilted splats cannot pull the surface forward;
* pass 2, accumulation of ``w``, ``w·rgba``, ``w·normal`` over the fragments within
  the depth tolerance of that front surface. Passes 1 and 2 run fused, tile by tile
  (a pixel's front depth depends on its own tile's surfels only), pass 2 reading the
  fragments that pass 1 cached instead of solving the ray/plane intersection again;
* pass 3, normalisation (divide by ``w``), optional deferred shading, compositing.

``quality="basic"`` draws screen-aligned opaque discs with a z-buffer instead (the
standard's basic rendering).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np
from pyafx.base.numba_cache import njit, prange, run_ranges  # numba itself: on first call

from pyafx.drawables import Surfels
from pyafx.base.errors import RenderError
from pyafx.draw.camera import Camera
from pyafx.draw.framebuffer import Framebuffer

#: Side of the square screen tiles that the threads own (pixels), a power of two.
TILE_PX = 32
_TILE_SHIFT = 5
assert TILE_PX == 1 << _TILE_SHIFT

#: Default Gaussian σ relative to the cutoff radius (docs/standard.md §2.2: cutoff at 2σ).
KERNEL_SIGMA_REL = 0.5

#: Default anti-aliasing low-pass: Botsch et al.'s max rule with λ = 0.15 px², chosen by
#: measurement (docs/ewa-quality.md, ``python -m benchmarks.bench_ewa_quality --sweep``):
#: the best mean PSNR against the 16×16 box reference of the candidates that beat no
#: low-pass by ≥ 3 dB where minification dominates and never lose more than 0.5 dB
#: where the plane is magnified. Zwicker et al.'s convolution with λ = 1 px² (the
#: earlier default) stays available: ``lowpass_mode="convolve", lowpass_var_px2=1``.
DEFAULT_LOWPASS_MODE = "max"
DEFAULT_LOWPASS_VAR_PX2 = 0.15

#: LLVM fast-math flags for the hot kernels: contraction into FMAs, reassociation,
#: reciprocals — but not 'nnan'/'ninf': depth buffers hold inf, inputs may hold NaN.
_FAST = {"contract", "reassoc", "arcp", "nsz", "afn"}

#: Per-surfel status codes written by the setup kernel.
STATUS_DRAWN, STATUS_CULLED, STATUS_INVALID = 0, 1, 2

# Column layout of the per-surfel coefficient table. Module constants are
# compile-time constants to numba. The table is float32 (half the memory traffic of
# the three passes); every product is formed in float64, and the ray/plane solve
# works on offsets from the centre's ray, so float32 storage costs < 1e-6 px.
COEF_DTYPE = np.float32
_MX, _MY = 0, 1          # projected centre (px)
_TC = 2                  # centre depth
_NX, _NY, _DEN0 = 3, 4, 5        # tangent-plane normal terms of the ray/plane solve
_UDX, _UDY, _CA = 6, 7, 8        # dual axis for a   (x, y terms are per pixel offset)
_VDX, _VDY, _CB = 9, 10, 11      # dual axis for b
_M00, _M01, _M11 = 12, 13, 14    # pulled-back resampling filter
_AMP = 15                # ±A: Gaussian normalisation, signed to flip the shading normal
_ZLO, _ZHI = 16, 17      # depth range of the cutoff ellipse (clamps the plane depth)
_TOL = 18                # depth tolerance of pass 2 (camera units)
_QW = 19                 # view-quality weight q^p of the sample (see VIEW_WEIGHT_POWER)
_R2PX = _M00             # basic: squared disc radius (px²)
_NCOEF = 20

#: Default exponent p of the view-quality weight ``q^p`` (``view_weight=``). ``q`` is
#: the ratio of the smaller to the larger singular value of the splat axes
#: ``[axis_u axis_v]``: a DIBR pixel-footprint splat is stretched by 1/cos θ across
#: the tilt of its reference view, so ``q = cos θ`` — a sample its view saw
#: frontally weighs more than a grazing, stretched one where both cover a pixel.
#: Chosen by measurement (docs/dibr-quality.md).
VIEW_WEIGHT_POWER = 2.0

#: Expected pass-2 weight inside a surface sampled once per cutoff radius (DIBR
#: footprint splats: the sample's cell is the unit square in kernel units):
#: ``∫ exp(-r²/2)`` over the cutoff ``= 2π σ² (1 − exp(−1/(2σ²)))`` with σ = ½.
#: ``edge_alpha`` makes a pixel's coverage ``x = w/W0`` below ½ and
#: ``½ + EDGE_SLOPE·(x − ½)`` above (clamped to 1): ½ where the weight is half the
#: surface's (the silhouette), opaque inside, and never 0 where a kernel reaches
#: (a sparsely sampled region fades instead of opening a hole).
EDGE_W0 = 2.0 * math.pi * KERNEL_SIGMA_REL ** 2 * (1.0 - math.exp(-0.5 / KERNEL_SIGMA_REL ** 2))
EDGE_SLOPE = 2.0

#: Solid cores of magnified splats (``edge_alpha``): where splats cover several pixels,
#: the weight rule reads a surface sampled more sparsely than once per radius (a
#: capped grazing footprint, the rim of a PointTexture) as partly transparent, and its
#: ½-contour follows the sparse samples into a ragged, fuzzy rim. There the pixel is
#: also covered wherever it lies inside a splat's ellipse shrunk to EDGE_SOLID_RHO of
#: its cutoff (anti-aliased over one pixel). The shrink ramps in with magnification
#: M (px per cutoff radius) from EDGE_SOLID_MAG[0] to [1], so at 1:1 sampling the
#: calibrated weight rule alone decides (docs/dibr-quality.md: its figures unchanged).
EDGE_SOLID_RHO = 0.8
EDGE_SOLID_MAG = (1.5, 3.0)


@dataclass
class SplatStats:
    """What one :func:`splat` call did.

    Attributes
    ----------
    n_splats : int
        Surfels rasterised.
    n_culled : int
        Surfels dropped by clipping (behind the eye, outside near/far, off-screen),
        back-face culling, or as edge-on.
    n_invalid : int
        Surfels with NaN/inf values, zero-length or parallel axes.
    n_fragments : int
        (surfel, pixel) pairs inside the kernel cutoff and in front of the near plane.
    t_setup_s, t_bin_s, t_raster_s, t_resolve_s : float
        Wall time (seconds) of the per-surfel setup, the tile binning, passes 1 and 2
        (fused per tile; basic: the z-buffer pass) and pass 3 (resolve, shading).
    """

    n_splats: int = 0
    n_culled: int = 0
    n_invalid: int = 0
    n_fragments: int = 0
    t_setup_s: float = 0.0
    t_bin_s: float = 0.0
    t_raster_s: float = 0.0
    t_resolve_s: float = 0.0

    @property
    def t_total_s(self) -> float:
        """Sum of the pass times (seconds)."""
        return self.t_setup_s + self.t_bin_s + self.t_raster_s + self.t_resolve_s


# --------------------------------------------------------------------------- setup

@njit(cache=True)
def _max_with_isotropic(k00, k01, k11, lam):
    """Covariance with the eigenvectors of ``K`` and eigenvalues ``max(e_i, lam)``.

    Botsch et al. 2005's "max(object, screen)" rule for an elliptical kernel: along
    each principal axis the wider of the reconstruction kernel and the low-pass
    wins, instead of their sum. Spectral form ``S = E2·I + (E1 − E2)·P1`` with the
    projector ``P1 = (K − e2·I) / (e1 − e2)``; ``E1 − E2 <= e1 − e2`` (max is
    monotone and 1-Lipschitz), so the ratio stays in [0, 1] and a round K (e1 = e2)
    needs no eigenvector at all.
    """
    m = 0.5 * (k00 + k11)
    d = math.sqrt(0.25 * (k00 - k11) ** 2 + k01 * k01)
    e1, e2 = m + d, m - d
    big, small = max(e1, lam), max(e2, lam)
    if not d > 0.0:
        return small, 0.0, small
    g = (big - small) / (2.0 * d)
    return small + g * (k00 - e2), g * k01, small + g * (k11 - e2)


def _setup_kernel(pos, col, au, av, nrm, has_nrm, view, ortho, f_px, s_px, cx, cy,
                  width_px, height_px, near, far, lowpass_var_px2, sigma_rel,
                  depth_tolerance, two_sided, basic, lowpass_max, view_power,
                  coef, box, status):
    """Fill the per-surfel coefficients ``coef (N, _NCOEF) COEF_DTYPE``, pixel boxes
    ``box (N, 4) i32`` (x0, x1, y0, y1 inclusive) and ``status (N,) i8``.

    The caller allocates the outputs with numpy (``_setup_outputs``); rows of culled
    surfels stay unset. :func:`_setup_range` does the work over chunks of surfels on
    numba's threads (``run_ranges``: no parfor to compile, issue 25).
    """
    run_ranges(_setup_range, pos.shape[0], pos, col, au, av, nrm, has_nrm, view, ortho, f_px,
               s_px, cx, cy, width_px, height_px, near, far, lowpass_var_px2, sigma_rel,
               depth_tolerance, two_sided, basic, lowpass_max, view_power, coef, box, status)


@njit(cache=True, nogil=True, error_model="numpy", fastmath=_FAST)
def _setup_range(lo, hi, pos, col, au, av, nrm, has_nrm, view, ortho, f_px, s_px, cx, cy,
                 width_px, height_px, near, far, lowpass_var_px2, sigma_rel,
                 depth_tolerance, two_sided, basic, lowpass_max, view_power,
                 coef, box, status):
    """Surfels ``lo..hi-1`` of :func:`_setup_kernel`, serially."""
    sig2 = sigma_rel * sigma_rel
    cut2 = 1.0 / sig2
    # the view matrix in locals: the stores into coef could alias it for all the
    # compiler knows, which would reload its entries for every surfel
    v00, v01, v02, v03 = view[0, 0], view[0, 1], view[0, 2], view[0, 3]
    v10, v11, v12, v13 = view[1, 0], view[1, 1], view[1, 2], view[1, 3]
    v20, v21, v22, v23 = view[2, 0], view[2, 1], view[2, 2], view[2, 3]
    for k in range(np.uint64(lo), np.uint64(hi)):   # unsigned: no wrap-around tests
        status[k] = STATUS_CULLED
        # x·0 is NaN exactly when x is NaN or ±inf: one test per surfel, no branches
        probe = (pos[k, 0] * 0.0 + pos[k, 1] * 0.0 + pos[k, 2] * 0.0
             + au[k, 0] * 0.0 + au[k, 1] * 0.0 + au[k, 2] * 0.0
             + av[k, 0] * 0.0 + av[k, 1] * 0.0 + av[k, 2] * 0.0
             + col[k, 0] * 0.0 + col[k, 1] * 0.0 + col[k, 2] * 0.0 + col[k, 3] * 0.0)
        if has_nrm:
            probe += nrm[k, 0] * 0.0 + nrm[k, 1] * 0.0 + nrm[k, 2] * 0.0
        if not probe == 0.0:
            status[k] = STATUS_INVALID
            continue
        # world -> camera
        px = v00 * pos[k, 0] + v01 * pos[k, 1] + v02 * pos[k, 2] + v03
        py = v10 * pos[k, 0] + v11 * pos[k, 1] + v12 * pos[k, 2] + v13
        pz = v20 * pos[k, 0] + v21 * pos[k, 1] + v22 * pos[k, 2] + v23
        ux = v00 * au[k, 0] + v01 * au[k, 1] + v02 * au[k, 2]
        uy = v10 * au[k, 0] + v11 * au[k, 1] + v12 * au[k, 2]
        uz = v20 * au[k, 0] + v21 * au[k, 1] + v22 * au[k, 2]
        vx = v00 * av[k, 0] + v01 * av[k, 1] + v02 * av[k, 2]
        vy = v10 * av[k, 0] + v11 * av[k, 1] + v12 * av[k, 2]
        vz = v20 * av[k, 0] + v21 * av[k, 1] + v22 * av[k, 2]
        nx = uy * vz - uz * vy
        ny = uz * vx - ux * vz
        nz = ux * vy - uy * vx
        lu2 = ux * ux + uy * uy + uz * uz
        lv2 = vx * vx + vy * vy + vz * vz
        n2 = nx * nx + ny * ny + nz * nz
        # zero or (nearly) parallel axes span no ellipse; 1e-6 rad of opening angle
        if not (lu2 > 0.0 and lv2 > 0.0 and n2 > 1e-12 * lu2 * lv2 and math.isfinite(n2)):
            status[k] = STATUS_INVALID
            continue
        tc = -pz
        if not (tc >= near and tc <= far):
            continue                                   # clipped (incl. behind the eye)
        # view vector, surface point -> eye
        if ortho:
            ex, ey, ez = 0.0, 0.0, 1.0
        else:
            ex, ey, ez = -px, -py, -pz
        if has_nrm:
            fx = v00 * nrm[k, 0] + v01 * nrm[k, 1] + v02 * nrm[k, 2]
            fy = v10 * nrm[k, 0] + v11 * nrm[k, 1] + v12 * nrm[k, 2]
            fz = v20 * nrm[k, 0] + v21 * nrm[k, 1] + v22 * nrm[k, 2]
        else:
            fx, fy, fz = nx, ny, nz
        facing = fx * ex + fy * ey + fz * ez
        if not two_sided and not facing > 0.0:
            continue                                   # back face
        le = math.sqrt(ex * ex + ey * ey + ez * ez)
        cos_view = abs(nx * ex + ny * ey + nz * ez) / (math.sqrt(n2) * le)
        if cos_view < 1e-9:
            continue                                   # edge-on: plane contains the rays
        radius = math.sqrt(max(lu2, lv2))
        # Jacobian of the projection applied to the axes (px per unit of a, b)
        if ortho:
            mx = cx + s_px * px
            my = cy - s_px * py
            scale = 1.0 / s_px
            j00, j01 = s_px * ux, s_px * vx
            j10, j11 = -s_px * uy, -s_px * vy
            r_px = s_px * radius
        else:
            inv = 1.0 / tc
            mx = cx + f_px * px * inv
            my = cy - f_px * py * inv
            scale = tc / f_px
            j00 = f_px * inv * (ux + px * uz * inv)
            j01 = f_px * inv * (vx + px * vz * inv)
            j10 = -f_px * inv * (uy + py * uz * inv)
            j11 = -f_px * inv * (vy + py * vz * inv)
            r_px = f_px * radius * inv
        c = coef[k]
        c[_MX] = mx
        c[_MY] = my
        c[_TC] = tc
        sign = 1.0 if facing >= 0.0 else -1.0
        if basic:
            c[_R2PX] = r_px * r_px
            c[_AMP] = sign
            bx0, bx1 = mx - r_px, mx + r_px
            by0, by1 = my - r_px, my + r_px
            # the pixel holding the centre is always drawn (no holes from tiny discs)
            bx0 = min(bx0, math.floor(mx) + 0.5)
            bx1 = max(bx1, math.floor(mx) + 0.5)
            by0 = min(by0, math.floor(my) + 0.5)
            by1 = max(by1, math.floor(my) + 0.5)
        else:
            k00 = sig2 * (j00 * j00 + j01 * j01)       # the kernel's screen covariance
            k01 = sig2 * (j00 * j10 + j01 * j11)
            k11 = sig2 * (j10 * j10 + j11 * j11)
            if lowpass_max:
                s00, s01, s11 = _max_with_isotropic(k00, k01, k11, lowpass_var_px2)
            else:
                s00, s01, s11 = k00 + lowpass_var_px2, k01, k11 + lowpass_var_px2
            det_s = s00 * s11 - s01 * s01
            if not (det_s > 0.0 and math.isfinite(det_s)):
                continue                               # edge-on without low-pass
            i00, i01, i11 = s11 / det_s, -s01 / det_s, s00 / det_s
            c[_M00] = j00 * (i00 * j00 + i01 * j10) + j10 * (i01 * j00 + i11 * j10)
            c[_M01] = j00 * (i00 * j01 + i01 * j11) + j10 * (i01 * j01 + i11 * j11)
            c[_M11] = j01 * (i00 * j01 + i01 * j11) + j11 * (i01 * j01 + i11 * j11)
            c[_AMP] = sign * sig2 * abs(j00 * j11 - j01 * j10) / math.sqrt(det_s)
            # view quality: smaller / larger singular value of [u v] (Gram eigenvalues)
            if view_power > 0.0:
                uv = ux * vx + uy * vy + uz * vz
                gm = 0.5 * (lu2 + lv2)
                gd = math.sqrt(0.25 * (lu2 - lv2) ** 2 + uv * uv)
                q2 = max(gm - gd, 0.0) / (gm + gd)
                # the default p = 2 is q² itself: no pow() per splat (measured: the
                # weighting's whole set-up cost, bench_splat_weighting)
                c[_QW] = q2 if view_power == 2.0 else q2 ** (0.5 * view_power)
            else:
                c[_QW] = 1.0
            # ray/plane solve: dual axes (dot(U, Ud) = 1, dot(V, Ud) = 0, dot(n, Ud) = 0)
            inv_n2 = 1.0 / n2
            udx = (vy * nz - vz * ny) * inv_n2
            udy = (vz * nx - vx * nz) * inv_n2
            udz = (vx * ny - vy * nx) * inv_n2
            vdx = (ny * uz - nz * uy) * inv_n2
            vdy = (nz * ux - nx * uz) * inv_n2
            vdz = (nx * uy - ny * ux) * inv_n2
            # x, y terms per pixel offset (x right, y down) = camera units × scale
            c[_NX], c[_NY] = nx * scale, -ny * scale
            c[_UDX], c[_UDY] = udx * scale, -udy * scale
            c[_VDX], c[_VDY] = vdx * scale, -vdy * scale
            if ortho:
                c[_DEN0] = nz
                c[_CA] = udz
                c[_CB] = vdz
            else:
                c[_DEN0] = px * nx + py * ny + pz * nz
                c[_CA] = px * udx + py * udy + pz * udz
                c[_CB] = px * vdx + py * vdy + pz * vdz
            ext = math.sqrt(uz * uz + vz * vz)
            c[_ZLO] = tc - ext
            c[_ZHI] = tc + ext
            # Tolerance = depth_tolerance cutoff radii, measured along the view ray:
            # a sheet sampled at spacing h (radius ~h..2h) cannot hold features
            # thinner than ~h, so surfaces closer than one radius are one surface,
            # while neighbouring tangent planes disagree by much less (~R²·curvature).
            # Both the sheet separation and that disagreement grow as 1/cos(view
            # angle) along the ray, hence the division (capped at 4: grazing views).
            c[_TOL] = depth_tolerance * radius / max(cos_view, 0.25)
            # box: affine ellipse of the resampling filter, united (perspective) with
            # the projected corners of the cutoff parallelogram, which bound the
            # true (non-affine) footprint of large, close or tilted splats
            hx = math.sqrt(cut2 * s00)
            hy = math.sqrt(cut2 * s11)
            bx0, bx1, by0, by1 = mx - hx, mx + hx, my - hy, my + hy
            if not ortho:
                for corner in range(4):
                    su = 1.0 if corner & 1 else -1.0
                    sv = 1.0 if corner & 2 else -1.0
                    qx = px + su * ux + sv * vx
                    qy = py + su * uy + sv * vy
                    qd = -(pz + su * uz + sv * vz)
                    if qd < near:
                        # the ellipse crosses the near plane: its projection is
                        # unbounded; pixels are clipped one by one instead
                        bx0, bx1, by0, by1 = -1.0, width_px + 1.0, -1.0, height_px + 1.0
                        break
                    qsx = cx + f_px * qx / qd
                    qsy = cy - f_px * qy / qd
                    bx0, bx1 = min(bx0, qsx), max(bx1, qsx)
                    by0, by1 = min(by0, qsy), max(by1, qsy)
        # pixel centres (x + 0.5) inside the box, clipped to the screen
        bx0 = max(bx0, -1.0)
        by0 = max(by0, -1.0)
        bx1 = min(bx1, width_px + 1.0)
        by1 = min(by1, height_px + 1.0)
        x0 = max(int(math.ceil(bx0 - 0.5)), 0)
        x1 = min(int(math.floor(bx1 - 0.5)), width_px - 1)
        y0 = max(int(math.ceil(by0 - 0.5)), 0)
        y1 = min(int(math.floor(by1 - 0.5)), height_px - 1)
        if x0 > x1 or y0 > y1:
            continue                                   # off-screen
        box[k, 0], box[k, 1], box[k, 2], box[k, 3] = x0, x1, y0, y1
        status[k] = STATUS_DRAWN


def _setup_outputs(n: int):
    """Empty ``coef, box, status`` for :func:`_setup_kernel`, allocated by numpy.

    Numpy asks the kernel for transparent huge pages on large arrays (madvise); numba's
    allocator does not, so its 97 MB for a million surfels took one page fault per
    4 KiB on every frame: 65 vs 17 ms of CPU to allocate and fill them once
    (docs/speed.md, EWA splatting).
    """
    return (np.empty((n, _NCOEF), COEF_DTYPE), np.empty((n, 4), np.int32),
            np.empty(n, np.int8))


#: Surfels are binned in this many contiguous chunks in parallel; a fixed number,
#: so that the tile lists (and hence the image) do not depend on the thread count.
_BIN_CHUNKS = 16


@njit(cache=True, nogil=True, error_model="numpy")
def _bin_chunks(lo, hi, box, status, tiles_x, fill, count, n_status, items):
    """Chunks ``lo..hi-1`` of :func:`_bin_kernel`'s surfels, serially: count each
    status and each tile's surfels of chunk ch into ``count[ch]``, or (``fill``)
    write them to ``items`` at the positions ``count[ch]`` holds, advancing them."""
    n = box.shape[0]
    for ch in range(lo, hi):
        cnt = count[ch]
        for k in range(ch * n // _BIN_CHUNKS, (ch + 1) * n // _BIN_CHUNKS):
            if not fill:
                n_status[ch, status[k]] += 1
            if status[k] != STATUS_DRAWN:
                continue
            # box corners are >= 0: shifts are the floor divisions
            for ty in range(box[k, 2] >> _TILE_SHIFT, (box[k, 3] >> _TILE_SHIFT) + 1):
                for tx in range(box[k, 0] >> _TILE_SHIFT, (box[k, 1] >> _TILE_SHIFT) + 1):
                    t = ty * tiles_x + tx
                    if fill:
                        items[cnt[t]] = k
                    cnt[t] += 1


def _bin_kernel(box: np.ndarray, status: np.ndarray, tiles_x: int, tiles_y: int):
    """Tile lists in input order: ``offsets (T+1,) i64``, ``items (sum,) i32``, and the
    number of surfels of each status ``(3,) i64``.

    :data:`_BIN_CHUNKS` chunks of surfels are counted in parallel (``run_ranges``),
    the tile lists laid out in numpy (chunk ch of tile t after all earlier tiles and
    the earlier chunks of t), then filled in parallel.
    """
    n_tiles = tiles_x * tiles_y
    count = np.zeros((_BIN_CHUNKS, n_tiles), np.int64)
    n_status = np.zeros((_BIN_CHUNKS, 3), np.int64)
    run_ranges(_bin_chunks, _BIN_CHUNKS, box, status, tiles_x, False, count, n_status,
               np.empty(1, np.int32), per_thread=_BIN_CHUNKS)
    sizes = count.T.ravel()                      # tile-major, chunk-minor
    ends = np.cumsum(sizes)
    start = np.ascontiguousarray((ends - sizes).reshape(n_tiles, _BIN_CHUNKS).T)
    offsets = np.empty(n_tiles + 1, np.int64)
    offsets[:-1] = start[0]
    offsets[-1] = ends[-1] if len(ends) else 0
    items = np.empty(offsets[-1], np.int32)
    run_ranges(_bin_chunks, _BIN_CHUNKS, box, status, tiles_x, True, start, n_status, items,
               per_thread=_BIN_CHUNKS)
    return offsets, items, n_status.sum(axis=0)


# ------------------------------------------------------------------ passes 1 and 2

#: Entries of the Gaussian look-up table over r² in [0, cutoff] (as Zwicker et al.
#: 2001 tabulate it). exp is the most expensive step of pass 2; linear interpolation
#: in 1024 steps is exact to 5e-7 of the peak, below the float32 accumulation.
GAUSS_LUT_SIZE = 1024


def _gauss_lut(sigma_rel: float) -> np.ndarray:
    """``exp(-r²/2)`` at ``GAUSS_LUT_SIZE + 2`` even steps of r² over [0, 1/σ_rel²], f64."""
    r2 = np.linspace(0.0, 1.0 / sigma_rel ** 2, GAUSS_LUT_SIZE + 1)
    return np.append(np.exp(-0.5 * r2), 0.0)      # a spare entry: r² == cutoff exactly


#: Channels of the accumulation buffer: weight (view-quality weighted), weighted
#: RGBA, the cores' weighted depth offset and their weight, the plain kernel weight
#: (coverage), and (only when shading needs them) the weighted normal — last, so
#: that unlit splatting moves 8 floats per pixel, not 11.
_ACC_W, _ACC_RGBA, _ACC_DZ, _ACC_WC, _ACC_COV, _ACC_GEO, _ACC_NRM = 0, 1, 5, 6, 7, 8, 9

#: A fragment cached by pass 1 for pass 2: the pixel's index inside its tile, plus
#: this flag when the hit lies inside the kernel's own cutoff ellipse (a core).
_CORE_FLAG = TILE_PX * TILE_PX


def _ewa_kernel(coef, box, offsets, items, tiles_x, ortho, near, sigma_rel, lut,
                z_prior, z_front, z_any, acc, col, nrm, has_nrm):
    """Passes 1 and 2 of the EWA splatting, fused per tile.

    Pass 1 lowers ``z_front`` to the nearest depth of a fragment inside a kernel's
    cutoff ellipse (``a² + b² <= 1``: there the tangent plane *is* the surface) and
    ``z_any`` to the nearest fragment of any kind (the low-pass fringe included,
    whose depth is an extrapolation of the plane, clamped to the ellipse's depth
    range); pixels that no core reaches (sparse sub-pixel splats) fall back to
    ``z_any``. Pass 2 adds ``w, w·rgba, w·normal`` and, for kernel cores,
    ``w·Δz, w`` into ``acc (H, W, 8 or 11) f32`` (see ``_ACC_*``) for fragments with
    ``z <= z_front + tol`` and in front of ``z_prior`` (what was in the framebuffer).

    Fusing is legal because a pixel's front depth depends only on the surfels of its
    own tile: once pass 1 has visited the tile's list, pass 2 may run on it. Pass 1
    caches each fragment's pixel, ``r²`` and depth, so pass 2 neither solves the
    ray/plane intersection again nor visits box pixels outside the cutoff, and reads
    the cache while it is still in the core's caches. Returns the fragment count
    of each tile.

    :func:`_ewa_tiles` does the work over chunks of tiles on numba's threads
    (``run_ranges``: no parfor to compile, issue 25).
    """
    frags = np.zeros(offsets.shape[0] - 1, np.int64)
    run_ranges(_ewa_tiles, len(frags), coef, box, offsets, items, tiles_x, ortho, near, sigma_rel,
               lut, z_prior, z_front, z_any, acc, col, nrm, has_nrm, frags, per_thread=16)
    return frags


@njit(cache=True, nogil=True, error_model="numpy", fastmath=_FAST)
def _ewa_tiles(lo, hi, coef, box, offsets, items, tiles_x, ortho, near, sigma_rel, lut,
               z_prior, z_front, z_any, acc, col, nrm, has_nrm, frags):
    """Tiles ``lo..hi-1`` of :func:`_ewa_kernel`, serially."""
    for t in range(lo, hi):
        frags[t] = _ewa_tile(t, coef, box, offsets, items, tiles_x, ortho, near, sigma_rel,
                             lut, z_prior, z_front, z_any, acc, col, nrm, has_nrm)


@njit(cache=True, inline="always", fastmath=_FAST)
def _ewa_tile(t, coef, box, offsets, items, tiles_x, ortho, near, sigma_rel, lut,
              z_prior, z_front, z_any, acc, col, nrm, has_nrm):
    """Tile t of :func:`_ewa_kernel`: passes 1 and 2 over its list; returns its
    fragment count."""
    height, width = z_front.shape
    cut2 = 1.0 / (sigma_rel * sigma_rel)
    lut_step = (lut.shape[0] - 2) / cut2
    kappa = 0.0 if ortho else 1.0
    tx0 = (t % tiles_x) * TILE_PX
    ty0 = (t // tiles_x) * TILE_PX
    first, last = offsets[t], offsets[t + 1]
    cap = 0                                    # box pixels: a bound on the fragments
    for idx in range(first, last):
        k = items[idx]
        cap += (min(box[k, 1], tx0 + TILE_PX - 1) - max(box[k, 0], tx0) + 1) * \
            (min(box[k, 3], ty0 + TILE_PX - 1) - max(box[k, 2], ty0) + 1)
    f_pix = np.empty(cap, np.int32)
    f_r2 = np.empty(cap, np.float64)
    f_z = np.empty(cap, np.float64)
    f_end = np.empty(last - first, np.int64)   # end of each item's fragments
    nfr = 0
    # ---- pass 1: visibility, and the fragment cache
    for idx in range(first, last):
        k = items[idx]
        x0 = max(box[k, 0], tx0)
        x1 = min(box[k, 1], tx0 + TILE_PX - 1)
        y0 = max(box[k, 2], ty0)
        y1 = min(box[k, 3], ty0 + TILE_PX - 1)
        c = coef[k]
        mx, my, tc = np.float64(c[_MX]), np.float64(c[_MY]), np.float64(c[_TC])
        nx, ny, den0 = np.float64(c[_NX]), np.float64(c[_NY]), np.float64(c[_DEN0])
        udx, udy, ca = np.float64(c[_UDX]), np.float64(c[_UDY]), np.float64(c[_CA])
        vdx, vdy, cb = np.float64(c[_VDX]), np.float64(c[_VDY]), np.float64(c[_CB])
        m00, m01, m11 = np.float64(c[_M00]), np.float64(c[_M01]), np.float64(c[_M11])
        zlo, zhi = np.float64(c[_ZLO]), np.float64(c[_ZHI])
        cz = -1.0 if ortho else tc         # depth term: z = tc - s·cz
        # relative ray/plane solve: offsets from the centre's own ray, so that
        # nothing cancels when the splat is tiny compared with its distance
        tiny = 1e-12 * abs(den0)
        for y in range(y0, y1 + 1):
            dy = y + 0.5 - my
            ua_y = dy * udy
            vb_y = dy * vdy
            dn_y = dy * ny
            row = (y - ty0) * TILE_PX - tx0
            for x in range(x0, x1 + 1):
                dx = x + 0.5 - mx
                ua = ua_y + dx * udx
                vb = vb_y + dx * vdx
                dn = dn_y + dx * nx
                den = den0 + kappa * dn
                if abs(den) <= tiny:
                    continue                       # ray parallel to the plane
                s = dn / den
                a = ua - s * (kappa * ua + ca)
                b = vb - s * (kappa * vb + cb)
                r2 = m00 * a * a + 2.0 * m01 * a * b + m11 * b * b
                if r2 > cut2:
                    continue
                z = tc - s * cz
                if z < near:
                    continue                       # near-plane clip, per pixel
                z = min(max(z, zlo), zhi)
                core = a * a + b * b <= 1.0
                if z < z_any[y, x]:
                    z_any[y, x] = z
                if core and z < z_front[y, x]:
                    z_front[y, x] = z
                f_pix[nfr] = row + x + (_CORE_FLAG if core else 0)
                f_r2[nfr] = r2
                f_z[nfr] = z
                nfr += 1
        f_end[idx - first] = nfr
    for y in range(ty0, min(ty0 + TILE_PX, height)):
        for x in range(tx0, min(tx0 + TILE_PX, width)):
            if not z_front[y, x] < z_prior[y, x]:
                z_front[y, x] = z_any[y, x]
    # ---- pass 2: accumulation over the cached fragments, into a tile-local
    # buffer (contiguous, cache-resident) written out once at the end
    tacc = np.zeros((TILE_PX, TILE_PX, acc.shape[2]), np.float32)
    f = 0
    for idx in range(first, last):
        k = items[idx]
        tol, amp_signed = np.float64(coef[k, _TOL]), np.float64(coef[k, _AMP])
        amp = abs(amp_signed)
        qw = np.float64(coef[k, _QW])
        nsign = 1.0 if amp_signed >= 0.0 else -1.0
        # locals: acc may alias col/nrm for all the compiler knows
        c0, c1, c2, c3 = col[k, 0], col[k, 1], col[k, 2], col[k, 3]
        n0 = n1 = n2 = 0.0
        if has_nrm:
            n0, n1, n2 = nsign * nrm[k, 0], nsign * nrm[k, 1], nsign * nrm[k, 2]
        for f in range(f, f_end[idx - first]):
            pix = f_pix[f]
            local = pix & (_CORE_FLAG - 1)
            ly = local >> _TILE_SHIFT
            lx = local & (TILE_PX - 1)
            z = f_z[f]
            zf = z_front[ty0 + ly, tx0 + lx]
            if not (z <= zf + tol and z < z_prior[ty0 + ly, tx0 + lx]):
                continue
            fi = f_r2[f] * lut_step
            i = int(fi)
            w = amp * (lut[i] + (fi - i) * (lut[i + 1] - lut[i]))
            tacc[ly, lx, _ACC_COV] += w
            gm = cut2 - f_r2[f]
            if gm > tacc[ly, lx, _ACC_GEO]:
                tacc[ly, lx, _ACC_GEO] = gm
            w *= qw
            tacc[ly, lx, _ACC_W] += w
            tacc[ly, lx, _ACC_RGBA] += w * c0
            tacc[ly, lx, _ACC_RGBA + 1] += w * c1
            tacc[ly, lx, _ACC_RGBA + 2] += w * c2
            tacc[ly, lx, _ACC_RGBA + 3] += w * c3
            if pix >= _CORE_FLAG:
                # depth only from cores: the fringe's depth is clamped, not the plane's
                tacc[ly, lx, _ACC_DZ] += w * (z - zf)   # relative: float32 keeps it exact
                tacc[ly, lx, _ACC_WC] += w
            if has_nrm:
                tacc[ly, lx, _ACC_NRM] += w * n0
                tacc[ly, lx, _ACC_NRM + 1] += w * n1
                tacc[ly, lx, _ACC_NRM + 2] += w * n2
        f = f_end[idx - first]
    for y in range(ty0, min(ty0 + TILE_PX, height)):
        for x in range(tx0, min(tx0 + TILE_PX, width)):
            for j in range(acc.shape[2]):
                acc[y, x, j] = tacc[y - ty0, x - tx0, j]
    return nfr


@njit(cache=True, parallel=True)
def _basic_kernel(coef, box, offsets, items, tiles_x, z_front, winner):
    """Opaque screen-aligned discs at the centre depth, nearest wins (z-buffer)."""
    n_tiles = offsets.shape[0] - 1
    frags = np.zeros(n_tiles, np.int64)
    for t in prange(n_tiles):
        tx0 = (t % tiles_x) * TILE_PX
        ty0 = (t // tiles_x) * TILE_PX
        nfr = 0
        for idx in range(offsets[t], offsets[t + 1]):
            k = items[idx]
            c = coef[k]
            mx, my, tc, r2px = c[_MX], c[_MY], c[_TC], c[_R2PX]
            cxp, cyp = math.floor(mx), math.floor(my)
            for y in range(max(box[k, 2], ty0), min(box[k, 3], ty0 + TILE_PX - 1) + 1):
                dy = y + 0.5 - my
                for x in range(max(box[k, 0], tx0), min(box[k, 1], tx0 + TILE_PX - 1) + 1):
                    dx = x + 0.5 - mx
                    if dx * dx + dy * dy <= r2px or (x == cxp and y == cyp):
                        nfr += 1
                        if tc < z_front[y, x]:
                            z_front[y, x] = tc
                            winner[y, x] = k
        frags[t] = nfr
    return frags


@njit(cache=True, parallel=True)
def _winner_to_acc(winner, coef, col, nrm, has_nrm, acc):
    """Basic mode: the winning surfel's colour and normal with weight 1."""
    for y in prange(winner.shape[0]):
        for x in range(winner.shape[1]):
            k = winner[y, x]
            if k < 0:
                continue
            acc[y, x, 0] = 1.0
            for j in range(4):
                acc[y, x, 1 + j] = col[k, j]
            if has_nrm:
                for j in range(3):
                    acc[y, x, _ACC_NRM + j] = coef[k, _AMP] * nrm[k, j]


# ------------------------------------------------------------------------ pass 3

@njit(cache=True)
def _core_distance(acc, y, x, sig2):
    """Distance of pixel (y, x) to the nearest accepted splat centre in kernel units
    (the cutoff ellipse is 1; 1 where no fragment reaches), from the ``_ACC_GEO`` channel."""
    return math.sqrt(max(1.0 - sig2 * acc[y, x, _ACC_GEO], 0.0))


@njit(cache=True)
def _edge_coverage(acc, y, x, edge_w0, edge_slope, sig2, solid_rho, mag0, mag1):
    """Coverage of pixel (y, x): the larger of the weight rule and the solid-core rule.

    Weight rule: ``c = w/W0`` below ½, ``½ + slope·(c − ½)`` above (see :data:`EDGE_W0`).
    Where splats are magnified — ``M`` px per cutoff radius, from the screen gradient
    of the distance to the nearest splat centre, and ``t`` ramping from 0 at
    ``M = mag0`` to 1 at ``mag1`` — both slopes steepen to ``t·M`` (the weight falls
    over one radius, ``M`` px: the ramp stays ~1 px wide), and the pixel is also
    covered inside the splats' ellipses shrunk to ``t·solid_rho`` of their cutoff,
    anti-aliased over one pixel (:data:`EDGE_SOLID_RHO`).
    """
    h, w = acc.shape[0], acc.shape[1]
    c = acc[y, x, _ACC_COV] / edge_w0
    if c >= 0.5 + 0.5 / edge_slope:
        return 1.0                       # opaque by the weight rule already (most pixels)
    lo, hi = 1.0, edge_slope             # slopes of the weight rule below and above ½
    t = 0.0
    mag = 1.0
    d = 1.0
    if solid_rho > 0.0 and c > 0.0:
        d = _core_distance(acc, y, x, sig2)
        # one-sided differences, the larger of each pair: never 0 at a splat's centre
        gx = max(abs(_core_distance(acc, y, min(x + 1, w - 1), sig2) - d),
                 abs(d - _core_distance(acc, y, max(x - 1, 0), sig2)))
        gy = max(abs(_core_distance(acc, min(y + 1, h - 1), x, sig2) - d),
                 abs(d - _core_distance(acc, max(y - 1, 0), x, sig2)))
        g = math.sqrt(gx * gx + gy * gy)
        if g > 0.0:
            mag = 1.0 / g
            t = min(max((mag - mag0) / (mag1 - mag0), 0.0), 1.0)
            # the weight falls over about one radius, M px: steepen to ~1 px
            lo = max(lo, t * mag)
            hi = max(hi, t * mag)
    if c > 0.5:
        c = 0.5 + hi * (c - 0.5)
    else:
        c = 0.5 - lo * (0.5 - c)
    c = min(max(c, 0.0), 1.0)
    if t > 0.0:
        c = max(c, min(max(0.5 + (t * solid_rho - d) * mag, 0.0), 1.0))
    return c


def _resolve_kernel(acc, z_front, color, depth, edge_alpha, edge_w0, edge_slope, sig2, solid_rho, mag0, mag1):
    """Normalise ``acc`` and composite it (straight-alpha "over") into the framebuffer.

    With ``edge_alpha`` the alpha is multiplied by the pixel's coverage (see
    :data:`EDGE_W0`). Rows in parallel (``run_ranges``).
    """
    run_ranges(_resolve_rows, acc.shape[0], acc, z_front, color, depth, edge_alpha, edge_w0,
               edge_slope, sig2, solid_rho, mag0, mag1)


@njit(cache=True, nogil=True, error_model="numpy")
def _resolve_rows(lo, hi, acc, z_front, color, depth, edge_alpha, edge_w0, edge_slope, sig2,
                  solid_rho, mag0, mag1):
    """Rows ``lo..hi-1`` of :func:`_resolve_kernel`, serially."""
    for y in range(lo, hi):
        for x in range(acc.shape[1]):
            w = acc[y, x, 0]
            if not w > 0.0:
                continue
            a = acc[y, x, 4] / w
            if edge_alpha:
                a *= _edge_coverage(acc, y, x, edge_w0, edge_slope, sig2, solid_rho, mag0, mag1)
            for j in range(3):
                color[y, x, j] = acc[y, x, 1 + j] / w * a + color[y, x, j] * (1.0 - a)
            color[y, x, 3] = a + color[y, x, 3] * (1.0 - a)
            # The weighted mean of the accepted fragments' depths, like every other
            # attribute: the front-most tangent plane alone lies up to r²/2R in front
            # of a curved surface, the normalised mean converges onto it.
            wc = acc[y, x, _ACC_WC]
            depth[y, x] = z_front[y, x] + (acc[y, x, _ACC_DZ] / wc if wc > 0.0 else 0.0)


def _shade_in_place(acc: np.ndarray, z_front: np.ndarray, camera: Camera,
                    shade: Callable) -> None:
    """Deferred shading: replace the accumulated colour by ``shade(...)`` × weight."""
    ys, xs = np.nonzero(acc[..., 0] > 0.0)
    if len(ys) == 0:
        return
    w = acc[ys, xs, 0].astype(np.float64)
    colors = (acc[ys, xs, 1:5] / w[:, None]).astype(np.float32)
    normals = acc[ys, xs, _ACC_NRM:_ACC_NRM + 3].astype(np.float64)
    normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-30)
    positions = camera.unproject(xs, ys, z_front[ys, xs])
    shaded = np.asarray(shade(positions.astype(np.float32), normals.astype(np.float32), colors),
                        dtype=np.float32).reshape(-1, 4)
    acc[ys, xs, 1:5] = shaded * w[:, None].astype(np.float32)


# ---------------------------------------------------------------------- public API

def _check_args(surfels: Surfels, camera: Camera, fb: Framebuffer, quality: str,
                lowpass_var_px2: float, depth_tolerance: float, sigma_rel: float,
                lowpass_mode: str = "convolve", view_weight: float = 0.0) -> None:
    if quality not in ("ewa", "basic"):
        raise RenderError(f"splat quality must be 'ewa' or 'basic', got {quality!r}")
    if lowpass_mode not in ("convolve", "max"):
        raise RenderError(f"lowpass_mode must be 'convolve' or 'max', got {lowpass_mode!r}")
    if (fb.width_px, fb.height_px) != (camera.width_px, camera.height_px):
        raise RenderError(f"camera is {camera.width_px}x{camera.height_px} but the "
                          f"framebuffer is {fb.width_px}x{fb.height_px}")
    for name, v in (("lowpass_var_px2", lowpass_var_px2), ("depth_tolerance", depth_tolerance),
                    ("view_weight", view_weight)):
        if not (math.isfinite(v) and v >= 0.0):
            raise RenderError(f"{name} must be finite and >= 0, got {v}")
    if not (math.isfinite(sigma_rel) and sigma_rel > 0.0):
        raise RenderError(f"kernel_sigma_rel must be > 0, got {sigma_rel}")
    if not (0.0 < camera.near < camera.far):
        raise RenderError(f"camera needs 0 < near < far, got {camera.near}, {camera.far}")


def _check_fragments(budget, held_bytes: int, box: np.ndarray, offsets: np.ndarray, items: np.ndarray,
                     w: int, h: int) -> None:
    """Refuse a splat whose fragment caches would not fit: each thread caches, for its
    tile, one fragment per pixel of every splat box touching the tile (the bound the
    kernel allocates), so the tiles in flight need the largest such sums at once."""
    from pyafx.base.budget import fragment_bytes

    area = ((box[:, 1] - box[:, 0] + 1).astype(np.int64) * (box[:, 3] - box[:, 2] + 1))
    per_item = area[items]
    counts = np.diff(offsets)
    cap = np.zeros(len(counts), np.int64)
    nonempty = counts > 0
    cap[nonempty] = np.add.reduceat(per_item, offsets[:-1][nonempty])
    import numba  # already imported by the kernels this runs with

    k = min(numba.get_num_threads(), len(cap))
    in_flight = int(np.sort(cap)[-k:].sum())
    budget.require(f"EWA splatting at {w}x{h} ({in_flight} cached fragments in the busiest tiles)",
                   held_bytes + fragment_bytes(in_flight),
                   hint=budget.name("or lower --size, or use --quality basic",
                                    "or lower size=, or use quality='basic'"))


def splat(surfels: Surfels, camera: Camera, fb: Framebuffer, *, quality: str = "ewa",
          lowpass_var_px2: float = DEFAULT_LOWPASS_VAR_PX2, two_sided: bool = False,
          depth_tolerance: float = 1.0, shade: Callable | None = None,
          kernel_sigma_rel: float = KERNEL_SIGMA_REL, lowpass_mode: str = DEFAULT_LOWPASS_MODE,
          weight_out: np.ndarray | None = None, view_weight: float = VIEW_WEIGHT_POWER,
          edge_alpha: bool = True, budget=None, held_bytes: int = 0) -> SplatStats:
    """Render surfels into ``fb`` by EWA surface splatting (or basic discs).

    Colour is composited and ``fb.depth`` updated wherever this surfel object is in
    front of what ``fb`` already holds, so meshes and other objects drawn before or
    after occlude correctly. All surfels of one call blend into one surface.

    Parameters
    ----------
    surfels : Surfels
        World-space samples; ``axis_u, axis_v`` span the cutoff ellipse.
    camera : Camera
        Perspective or orthographic; its size must match ``fb``.
    fb : Framebuffer
        Written in place.
    quality : {"ewa", "basic"}
        ``"basic"``: opaque screen-aligned discs of the projected cutoff radius (at
        least the pixel holding the centre), z-buffered, no blending.
    lowpass_var_px2 : float
        Variance of the screen-space low-pass (anti-aliasing) filter, px². 0 turns
        the resampling filter into plain object-space reconstruction.
    two_sided : bool
        Draw back-facing surfels too (their shading normals are flipped).
    depth_tolerance : float
        Pass-2 tolerance in cutoff radii (along the ray: divided by the cosine of the
        view angle, capped at 4×): fragments this close behind the front surface blend.
    shade : callable, optional
        ``shade(positions (M,3) f32 world, normals (M,3) f32, colors (M,4) f32) ->
        (M,4)``, applied per pixel after normalisation when the surfels have normals.
        Default: unlit (DIBR colours are the captured appearance).
    kernel_sigma_rel : float
        Gaussian σ relative to the cutoff radius (docs/standard.md §2.2 default ½).
    lowpass_mode : {"convolve", "max"}
        How the low-pass combines with the projected kernel: ``"convolve"`` (Zwicker
        et al. 2001, ``S = σ²JJᵀ + λI``) or ``"max"`` (Botsch et al. 2005: per
        principal axis the larger of the two variances, so magnified splats are not
        blurred further); see docs/ewa-quality.md.
    weight_out : (H, W) float32 array, optional
        Receives the accumulated pass-2 kernel weight (before view weighting;
        diagnostics, tests).
    view_weight : float
        Exponent p of the view-quality weight ``q^p`` (:data:`VIEW_WEIGHT_POWER`);
        0 blends all samples of the front surface by their kernels alone.
    edge_alpha : bool
        Anti-aliased silhouettes: coverage from the accumulated kernel weight
        (:data:`EDGE_W0`), instead of opaque wherever any low-pass fringe reaches.
        Meant for surfaces sampled about once per splat radius (DIBR); isolated
        splats come out smaller and softer.
    budget : pyafx.base.budget.Budget, optional
        When given, the fragment caches of the tiles processed at once are estimated
        after binning (from the splats' screen boxes) and refused over the budget,
        on top of ``held_bytes`` already in use.

    Returns
    -------
    SplatStats

    Examples
    --------
    >>> import numpy as np
    >>> from pyafx.drawables import Surfels
    >>> from pyafx.draw.camera import Camera
    >>> from pyafx.draw.framebuffer import Framebuffer
    >>> g = np.stack(np.meshgrid(np.arange(-4, 5), np.arange(-4, 5)), -1).reshape(-1, 2) * 0.1
    >>> n = len(g)                                   # a 9 × 9 patch, spacing 0.1 = radius
    >>> s = Surfels(positions=np.c_[g, np.zeros(n)], colors=np.tile([1, 0, 0, 1], (n, 1)),
    ...             axis_u=np.tile([0.1, 0, 0], (n, 1)), axis_v=np.tile([0, 0.1, 0], (n, 1)))
    >>> cam = Camera(position=(0, 0, 5), width_px=32, height_px=32)
    >>> fb = Framebuffer.create(32, 32)
    >>> stats = splat(s, cam, fb)
    >>> stats.n_splats, fb.color[16, 16].tolist()
    (81, [1.0, 0.0, 0.0, 1.0])
    """
    _check_args(surfels, camera, fb, quality, lowpass_var_px2, depth_tolerance, kernel_sigma_rel,
                lowpass_mode, view_weight)
    stats = SplatStats()
    h, w = fb.height_px, fb.width_px
    if weight_out is not None:
        weight_out[...] = 0.0
    n = len(surfels)
    if n == 0:
        return stats
    t0 = time.perf_counter()
    has_nrm = surfels.normals is not None
    nrm = surfels.normals if has_nrm else np.zeros((1, 3), np.float32)
    shaded = has_nrm and shade is not None        # normals are only needed to shade
    basic = quality == "basic"
    view = np.ascontiguousarray(camera.view_matrix()[:3, :4])
    coef, box, status = _setup_outputs(n)
    _setup_kernel(
        surfels.positions, surfels.colors, surfels.axis_u, surfels.axis_v, nrm, has_nrm,
        view, bool(camera.orthographic), float(camera.focal_px), float(camera.px_per_unit),
        0.5 * w, 0.5 * h, w, h, float(camera.near), float(camera.far),
        float(lowpass_var_px2), float(kernel_sigma_rel), float(depth_tolerance),
        bool(two_sided), basic, lowpass_mode == "max", float(view_weight),
        coef, box, status)
    tb = time.perf_counter()
    tiles_x, tiles_y = -(-w // TILE_PX), -(-h // TILE_PX)
    offsets, items, counts = _bin_kernel(box, status, tiles_x, tiles_y)
    stats.n_splats = int(counts[STATUS_DRAWN])
    stats.n_culled = int(counts[STATUS_CULLED])
    stats.n_invalid = int(counts[STATUS_INVALID])
    if budget is not None and not basic and len(items):
        _check_fragments(budget, held_bytes, box, offsets, items, w, h)
    z_prior = fb.depth
    z_front = z_prior.copy()
    z_any = z_prior.copy()
    n_acc = _ACC_NRM + 3 if shaded else _ACC_NRM
    # EWA's kernel writes every pixel of every tile; basic writes the winners only
    acc = (np.zeros if basic else np.empty)((h, w, n_acc), np.float32)
    t1 = time.perf_counter()
    stats.t_setup_s, stats.t_bin_s = tb - t0, t1 - tb
    if basic:
        winner = np.full((h, w), -1, np.int32)
        frags = _basic_kernel(coef, box, offsets, items, tiles_x, z_front, winner)
        _winner_to_acc(winner, coef, surfels.colors, nrm, shaded, acc)
    else:
        frags = _ewa_kernel(coef, box, offsets, items, tiles_x, bool(camera.orthographic),
                            float(camera.near), float(kernel_sigma_rel),
                            _gauss_lut(kernel_sigma_rel), z_prior, z_front, z_any, acc,
                            surfels.colors, nrm, shaded)
    t3 = time.perf_counter()
    stats.n_fragments = int(frags.sum())
    stats.t_raster_s = t3 - t1
    if weight_out is not None:
        weight_out[...] = acc[..., 0] if basic else acc[..., _ACC_COV]
    if shaded:
        _shade_in_place(acc, z_front, camera, shade)
    w0 = 2.0 * math.pi * kernel_sigma_rel ** 2 * (1.0 - math.exp(-0.5 / kernel_sigma_rel ** 2))
    _resolve_kernel(acc, z_front, fb.color, fb.depth, bool(edge_alpha) and not basic, w0, EDGE_SLOPE,
                    float(kernel_sigma_rel) ** 2, EDGE_SOLID_RHO, *EDGE_SOLID_MAG)
    stats.t_resolve_s = time.perf_counter() - t3
    return stats
