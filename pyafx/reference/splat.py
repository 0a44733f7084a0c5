"""Slow, obvious twin of :mod:`pyafx.draw.splat` (numpy, one Python loop per surfel).

The same maths written plainly — full ray/tangent-plane intersection with explicit
ray origins and directions, 3×3 solves for the tangent coordinates, matrices for the
Jacobian and the resampling filter — so that the fast kernel's algebraic shortcuts
(offsets from the centre's ray, dual axes, tiling) can be checked against it. Only
for small images and a few hundred surfels.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from pyafx.drawables import Surfels
from pyafx.draw.camera import Camera
from pyafx.draw.framebuffer import Framebuffer

#: The kernel's Gaussian σ relative to the splat radius: the same value as
#: :data:`pyafx.draw.splat.KERNEL_SIGMA_REL` (a test checks), written again here
#: so that the twin imports nothing from the fast module.
KERNEL_SIGMA_REL = 0.5
#: The view-quality exponent, the coverage rule and the default low-pass of
#: :mod:`pyafx.draw.splat` (VIEW_WEIGHT_POWER, EDGE_*, DEFAULT_LOWPASS_*), written
#: again here for the same reason (tests/dibr/test_make.py checks they agree).
VIEW_WEIGHT_POWER = 2.0
EDGE_SLOPE = 2.0
EDGE_SOLID_RHO = 0.8
EDGE_SOLID_MAG = (1.5, 3.0)
DEFAULT_LOWPASS_MODE = "max"
DEFAULT_LOWPASS_VAR_PX2 = 0.15


@dataclass
class SplatStats:
    """What one :func:`splat_reference` call did (the counting fields of
    :class:`pyafx.draw.splat.SplatStats`; the twin keeps no timings)."""

    n_splats: int = 0
    n_culled: int = 0
    n_invalid: int = 0
    n_fragments: int = 0


def _camera_rays(camera: Camera, xs: np.ndarray, ys: np.ndarray):
    """Camera-space ray origins and directions ``(M, 3)`` through pixel centres.

    Directions have ``z = -1`` so the ray parameter is the view depth.
    """
    x = xs + 0.5 - 0.5 * camera.width_px
    y = ys + 0.5 - 0.5 * camera.height_px
    zeros, ones = np.zeros_like(x), np.ones_like(x)
    if camera.orthographic:
        s = camera.px_per_unit
        return np.stack([x / s, -y / s, zeros], 1), np.stack([zeros, zeros, -ones], 1)
    f = camera.focal_px
    return np.zeros((len(x), 3)), np.stack([x / f, -y / f, -ones], 1)


def _project(camera: Camera, p: np.ndarray) -> np.ndarray:
    """Camera-space point → screen ``(x_px, y_px)``."""
    if camera.orthographic:
        s = camera.px_per_unit
        return np.array([0.5 * camera.width_px + s * p[0], 0.5 * camera.height_px - s * p[1]])
    f = camera.focal_px
    return np.array([0.5 * camera.width_px + f * p[0] / -p[2],
                     0.5 * camera.height_px - f * p[1] / -p[2]])


def _projection_jacobian(camera: Camera, p: np.ndarray) -> np.ndarray:
    """2×3 derivative of the screen position with respect to the camera-space point."""
    if camera.orthographic:
        s = camera.px_per_unit
        return np.array([[s, 0.0, 0.0], [0.0, -s, 0.0]])
    f, d = camera.focal_px, -p[2]
    return (f / d) * np.array([[1.0, 0.0, p[0] / d], [0.0, -1.0, -p[1] / d]])


def _pixel_box(camera: Camera, lo, hi):
    """Inclusive pixel index ranges whose centres lie in the screen box [lo, hi]."""
    w, h = camera.width_px, camera.height_px
    lo = np.maximum(lo, -1.0)
    hi = np.minimum(hi, [w + 1.0, h + 1.0])
    x0, y0 = np.maximum(np.ceil(lo - 0.5).astype(int), 0)
    x1, y1 = np.minimum(np.floor(hi - 0.5).astype(int), [w - 1, h - 1])
    return x0, x1, y0, y1


def _surfel_setup(s: Surfels, k: int, camera: Camera, view: np.ndarray, *, basic: bool,
                  lowpass_var_px2: float, sigma_rel: float, depth_tolerance: float,
                  two_sided: bool, lowpass_mode: str = "convolve", view_weight: float = 0.0):
    """Returns ("invalid" | "culled", None) or ("drawn", dict of the surfel's terms)."""
    rows = [s.positions[k], s.axis_u[k], s.axis_v[k], s.colors[k]]
    if s.normals is not None:
        rows.append(s.normals[k])
    if not all(np.all(np.isfinite(r)) for r in rows):
        return "invalid", None
    R, t = view[:3, :3], view[:3, 3]
    p = R @ s.positions[k].astype(np.float64) + t
    u = R @ s.axis_u[k].astype(np.float64)
    v = R @ s.axis_v[k].astype(np.float64)
    n = np.cross(u, v)
    if not (u @ u > 0 and v @ v > 0 and n @ n > 1e-12 * (u @ u) * (v @ v)):
        return "invalid", None
    depth = -p[2]
    if not camera.near <= depth <= camera.far:
        return "culled", None
    to_eye = np.array([0.0, 0.0, 1.0]) if camera.orthographic else -p
    facing_normal = R @ s.normals[k] if s.normals is not None else n
    facing = facing_normal @ to_eye
    if not two_sided and not facing > 0:
        return "culled", None
    cos_view = abs(n @ to_eye) / (np.linalg.norm(n) * np.linalg.norm(to_eye))
    if cos_view < 1e-9:
        return "culled", None
    radius = max(np.linalg.norm(u), np.linalg.norm(v))
    centre = _project(camera, p)
    J = _projection_jacobian(camera, p) @ np.stack([u, v], 1)          # 2×2
    terms = dict(p=p, u=u, v=v, n=n, depth=depth, centre=centre,
                 sign=1.0 if facing >= 0 else -1.0)
    if basic:
        px_per_unit = camera.px_per_unit if camera.orthographic else camera.focal_px / depth
        r_px = radius * px_per_unit
        terms["r_px"] = r_px
        pix = np.floor(centre) + 0.5
        lo = np.minimum(centre - r_px, pix)
        hi = np.maximum(centre + r_px, pix)
    else:
        cut2 = 1.0 / sigma_rel ** 2
        K = sigma_rel ** 2 * J @ J.T
        if lowpass_mode == "max":
            # per principal axis of the kernel, the wider of kernel and low-pass
            e, Q = np.linalg.eigh(K)
            S = Q @ np.diag(np.maximum(e, lowpass_var_px2)) @ Q.T
        else:
            S = K + lowpass_var_px2 * np.eye(2)
        if not np.linalg.det(S) > 0:
            return "culled", None
        terms["M"] = J.T @ np.linalg.inv(S) @ J
        terms["amp"] = sigma_rel ** 2 * abs(np.linalg.det(J)) / np.sqrt(np.linalg.det(S))
        # view quality: smaller over larger singular value of the axes [u v]
        sv = np.linalg.svd(np.stack([u, v], 1), compute_uv=False)
        terms["q"] = (sv[1] / sv[0]) ** view_weight
        ext = np.hypot(u[2], v[2])
        terms["zrange"] = (depth - ext, depth + ext)
        terms["tol"] = depth_tolerance * radius / max(cos_view, 0.25)
        half = np.sqrt(cut2 * np.diag(S))
        lo, hi = centre - half, centre + half
        if not camera.orthographic:
            corners = [p + su * u + sv * v for su in (-1, 1) for sv in (-1, 1)]
            if any(-q[2] < camera.near for q in corners):
                # crosses the near plane: unbounded projection, clip per pixel
                lo, hi = np.array([-1e30, -1e30]), np.array([1e30, 1e30])
            else:
                for q in corners:
                    qs = _project(camera, q)
                    lo, hi = np.minimum(lo, qs), np.maximum(hi, qs)
    x0, x1, y0, y1 = _pixel_box(camera, lo, hi)
    if x0 > x1 or y0 > y1:
        return "culled", None
    terms["box"] = (x0, x1, y0, y1)
    return "drawn", terms


def _ewa_fragments(terms: dict, camera: Camera, sigma_rel: float):
    """Fragments of one surfel inside the filter cutoff: pixels ``xs, ys``, depth ``z``,
    ``r²`` and whether the hit lies inside the kernel's own cutoff ellipse (``core``)."""
    x0, x1, y0, y1 = terms["box"]
    ys, xs = np.mgrid[y0:y1 + 1, x0:x1 + 1]
    xs, ys = xs.ravel(), ys.ravel()
    origin, direction = _camera_rays(camera, xs.astype(np.float64), ys.astype(np.float64))
    p, n = terms["p"], terms["n"]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = ((p - origin) @ n) / (direction @ n)                       # ray parameter
    hit = origin + t[:, None] * direction
    # tangent coordinates (a, b) of the hit point in the (axis_u, axis_v) basis
    basis = np.stack([terms["u"], terms["v"], n], 1)
    ab = np.linalg.solve(basis, (hit - p).T).T[:, :2]
    r2 = np.einsum("mi,ij,mj->m", ab, terms["M"], ab)
    z = -hit[:, 2]
    keep = np.isfinite(r2) & (r2 <= 1.0 / sigma_rel ** 2) & (z >= camera.near)
    z = np.clip(z[keep], *terms["zrange"])
    core = (ab[keep] ** 2).sum(1) <= 1.0          # inside the cutoff ellipse itself
    return xs[keep], ys[keep], z, r2[keep], core


def _coverage(cov: np.ndarray, near2: np.ndarray, sigma_rel: float) -> np.ndarray:
    """Coverage ``(H, W)`` from the plain kernel weight and the nearest fragment's r²
    (see :data:`pyafx.draw.splat.EDGE_SOLID_RHO` for the rule)."""
    s2 = sigma_rel ** 2
    # weight rule: ½ where the weight is half that of a surface sampled once per
    # cutoff radius, W0 = ∫ exp(-r²/2) over the cutoff (kernel units, σ = σ_rel)
    c = cov / (2 * np.pi * s2 * (1 - np.exp(-0.5 / s2)))
    # distance to the nearest splat centre in cutoff radii, and its screen gradient
    d = np.sqrt(np.clip(s2 * near2, 0, 1))
    p = np.pad(d, 1, mode="edge")
    gx = np.maximum(np.abs(p[1:-1, 2:] - d), np.abs(d - p[1:-1, :-2]))
    gy = np.maximum(np.abs(p[2:, 1:-1] - d), np.abs(d - p[:-2, 1:-1]))
    g = np.hypot(gx, gy)
    mag = np.divide(1.0, g, out=np.ones_like(g), where=g > 0)
    lo_m, hi_m = EDGE_SOLID_MAG
    t = np.where(g > 0, np.clip((mag - lo_m) / (hi_m - lo_m), 0, 1), 0.0)
    lo = np.maximum(1.0, t * mag)
    hi = np.maximum(EDGE_SLOPE, t * mag)
    alpha = np.clip(np.where(c > 0.5, 0.5 + hi * (c - 0.5), 0.5 - lo * (0.5 - c)), 0, 1)
    solid = np.clip(0.5 + (t * EDGE_SOLID_RHO - d) * mag, 0, 1)
    return np.where(t > 0, np.maximum(alpha, solid), alpha)


def splat_reference(surfels: Surfels, camera: Camera, fb: Framebuffer, *,
                    quality: str = "ewa", lowpass_var_px2: float = DEFAULT_LOWPASS_VAR_PX2,
                    two_sided: bool = False, depth_tolerance: float = 1.0,
                    shade: Callable | None = None,
                    kernel_sigma_rel: float = KERNEL_SIGMA_REL, lowpass_mode: str = DEFAULT_LOWPASS_MODE,
                    weight_out: np.ndarray | None = None, view_weight: float = VIEW_WEIGHT_POWER,
                    edge_alpha: bool = True) -> SplatStats:
    """Slow twin of :func:`pyafx.draw.splat.splat`; same arguments and result.

    Examples
    --------
    >>> from pyafx.drawables import Surfels
    >>> s = Surfels(positions=[[0, 0, 0]], colors=[[1, 0, 0, 1]],
    ...             axis_u=[[0.5, 0, 0]], axis_v=[[0, 0.5, 0]])
    >>> cam = Camera(position=(0, 0, 5), width_px=32, height_px=32)
    >>> fb = Framebuffer.create(32, 32)
    >>> splat_reference(s, cam, fb, edge_alpha=False).n_splats, fb.color[16, 16].tolist()
    (1, [1.0, 0.0, 0.0, 1.0])
    """
    h, w = fb.height_px, fb.width_px
    stats = SplatStats()
    basic = quality == "basic"
    view = camera.view_matrix()
    drawn = []
    for k in range(len(surfels)):
        state, terms = _surfel_setup(surfels, k, camera, view, basic=basic,
                                     lowpass_var_px2=lowpass_var_px2,
                                     sigma_rel=kernel_sigma_rel,
                                     depth_tolerance=depth_tolerance, two_sided=two_sided,
                                     lowpass_mode=lowpass_mode, view_weight=view_weight)
        if state == "invalid":
            stats.n_invalid += 1
        elif state == "culled":
            stats.n_culled += 1
        else:
            drawn.append((k, terms))
    stats.n_splats = len(drawn)
    z_prior = fb.depth.astype(np.float64)
    z_front = z_prior.copy()
    acc = np.zeros((h, w, 10))
    cov = np.zeros((h, w))          # plain kernel weight (acc[..., 0] is view-weighted)
    near2 = np.full((h, w), np.inf)  # smallest r² of the accepted fragments
    has_nrm = surfels.normals is not None
    if basic:
        winner = np.full((h, w), -1)
        for k, terms in drawn:
            x0, x1, y0, y1 = terms["box"]
            for y in range(y0, y1 + 1):
                for x in range(x0, x1 + 1):
                    d = np.array([x + 0.5, y + 0.5]) - terms["centre"]
                    inside = d @ d <= terms["r_px"] ** 2
                    at_centre = (x, y) == tuple(np.floor(terms["centre"]).astype(int))
                    if inside or at_centre:
                        stats.n_fragments += 1
                        if terms["depth"] < z_front[y, x]:
                            z_front[y, x] = terms["depth"]
                            winner[y, x] = k
        signs = {k: terms["sign"] for k, terms in drawn}
        for y, x in zip(*np.nonzero(winner >= 0)):
            k = winner[y, x]
            acc[y, x, 0] = 1.0
            acc[y, x, 1:5] = surfels.colors[k]
            if has_nrm:
                acc[y, x, 5:8] = signs[k] * surfels.normals[k]
    else:
        # pass 1: nearest tangent-plane depth per pixel, from kernel cores if any
        z_any = z_prior.copy()
        for k, terms in drawn:
            xs, ys, z, _, core = _ewa_fragments(terms, camera, kernel_sigma_rel)
            stats.n_fragments += len(xs)
            for x, y, zz, cc in zip(xs, ys, z, core):
                z_any[y, x] = min(z_any[y, x], zz)
                if cc:
                    z_front[y, x] = min(z_front[y, x], zz)
        no_core = ~(z_front < z_prior)
        z_front[no_core] = z_any[no_core]
        # pass 2: blend the fragments of the front surface
        for k, terms in drawn:
            xs, ys, z, r2, cores = _ewa_fragments(terms, camera, kernel_sigma_rel)
            for x, y, zz, rr, core in zip(xs, ys, z, r2, cores):
                if zz <= z_front[y, x] + terms["tol"] and zz < z_prior[y, x]:
                    wt = terms["amp"] * np.exp(-0.5 * rr)
                    cov[y, x] += wt
                    near2[y, x] = min(near2[y, x], rr)
                    wt *= terms["q"]
                    acc[y, x, 0] += wt
                    acc[y, x, 1:5] += wt * surfels.colors[k]
                    if core:
                        acc[y, x, 8] += wt * (zz - z_front[y, x])
                        acc[y, x, 9] += wt
                    if has_nrm:
                        acc[y, x, 5:8] += wt * terms["sign"] * surfels.normals[k]
    if weight_out is not None:
        weight_out[...] = acc[..., 0] if basic else cov
    # pass 3: normalise, shade, composite
    ys, xs = np.nonzero(acc[..., 0] > 0)
    wt = acc[ys, xs, 0][:, None]
    rgba = acc[ys, xs, 1:5] / wt
    if shade is not None and has_nrm and len(ys):
        nrm = acc[ys, xs, 5:8]
        nrm = nrm / np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), 1e-30)
        pos = camera.unproject(xs, ys, z_front[ys, xs])
        rgba = np.asarray(shade(pos.astype(np.float32), nrm.astype(np.float32),
                                rgba.astype(np.float32)), np.float64)
    alpha = rgba[:, 3:4]
    if edge_alpha and not basic:
        alpha = alpha * _coverage(cov, near2, kernel_sigma_rel)[ys, xs][:, None]
    dst = fb.color[ys, xs].astype(np.float64)
    fb.color[ys, xs, :3] = rgba[:, :3] * alpha + dst[:, :3] * (1 - alpha)
    fb.color[ys, xs, 3] = alpha[:, 0] + dst[:, 3] * (1 - alpha[:, 0])
    wc = acc[ys, xs, 9]
    mean_dz = np.divide(acc[ys, xs, 8], wc, out=np.zeros_like(wc), where=wc > 0)
    fb.depth[ys, xs] = z_front[ys, xs] + mean_dz    # weighted mean depth of kernel cores
    return stats
