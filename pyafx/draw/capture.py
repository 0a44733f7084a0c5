"""Capture meshes as per-pixel surface samples: the views a DIBR encoder needs.

Two kinds of capture, both sampling exactly at pixel centres (so a captured sample
is the surface point the DepthImageV2 pixel ray hits):

* :func:`capture_view`: the nearest surface per pixel, with the project's own
  rasteriser (:func:`~pyafx.draw.raster.rasterize_triangles`, shared z-buffer
  over all meshes) — distance along the view axis, albedo RGBA and the world
  normal per pixel.
* :func:`capture_layers`: *every* surface along each orthographic ray (a layered
  depth image, up to ``max_layers`` per pixel), by an all-fragments scan of the
  triangles (:func:`ortho_fragments`, a compiled kernel; its slow twin is
  :func:`pyafx.reference.capture.ortho_fragments`).

Each fragment's position, unit normal and view distance come from one compiled pass,
:func:`surface_samples` (slow twin :func:`pyafx.reference.capture.surface_samples`).

Colour is the mesh's **albedo**: ``shade_fragments`` with the material (and hence
lighting) removed, i.e. the VRML diffuse colour after texturing. Whether that is
then lit at render time is the encoder's rule (:mod:`pyafx.dibr.encode`).

Arrays come out in the camera's screen order (row 0 = top); `Capture.dense(..., bottom_up=True)`
scatters them into VRML row order.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from pyafx.base.numba_cache import njit, prange  # numba itself: on first call

from pyafx.drawables import TriangleMesh
from pyafx.draw.camera import Camera
from pyafx.draw.mesh_draw import shade_fragments
from pyafx.draw.raster import rasterize_triangles


@dataclass
class Capture:
    """Samples of one view (screen order, row 0 = top), or of all layers (flat).

    Attributes
    ----------
    pixel : (S,) int64
        ``y·W + x`` of each sample.
    dist : (S,) float64
        Distance along the view axis.
    points : (S, 3) float64
        World position.
    color : (S, 4) float32
        Albedo RGBA.
    normal : (S, 3) float32
        Unit world normal, turned towards the camera for two-sided meshes.
    layer : (S,) int32
        Front-to-back rank along the pixel's ray (0 for :func:`capture_view`).
    """

    pixel: np.ndarray
    dist: np.ndarray
    points: np.ndarray
    color: np.ndarray
    normal: np.ndarray
    layer: np.ndarray

    def dense(self, width_px: int, height_px: int, *, bottom_up: bool = False):
        """``(dist (H, W) inf where empty, color (H, W, 4), normal (H, W, 3))`` of layer 0,
        row 0 = top (screen order), or row 0 = bottom (VRML order) with ``bottom_up``."""
        W, H = int(width_px), int(height_px)
        if len(self.layer) and int(self.layer.max()) > 0:
            sel = np.flatnonzero(self.layer == 0)
            p, d, c, n = self.pixel[sel], self.dist[sel], self.color[sel], self.normal[sel]
        else:
            p, d, c, n = self.pixel, self.dist, self.color, self.normal
        if bottom_up:
            p = (H - 1 - p // W) * W + p % W
        dist = np.full(W * H, np.inf)
        col = np.zeros((W * H, 4), np.float32)
        nrm = np.zeros((W * H, 3), np.float32)
        dist[p], col[p], nrm[p] = d, c, n
        return dist.reshape(H, W), col.reshape(H, W, 4), nrm.reshape(H, W, 3)


def _albedo(mesh: TriangleMesh, t, b, camera: Camera, time_s: float) -> np.ndarray:
    """RGBA of fragments drawn unlit with the mesh's diffuse colour: the Material is
    removed and its diffuse colour (and transparency) kept as the base colour, which
    textures then replace or modulate exactly as when lit."""
    from pyafx.draw.multitexture import as_spec

    mat = mesh.material
    if mat is None:
        return shade_fragments(mesh, t, b, None, camera, (), time_s=time_s)
    spec = as_spec(mesh.textures)
    single = spec is None or spec.vrml97
    if mesh.colors is None and single:
        # white base, tinted afterwards: no per-corner colour array for the whole mesh
        rgba = shade_fragments(replace(mesh, material=None), t, b, None, camera, (), time_s=time_s)
        from pyafx.draw.mesh_draw import _stage_texture

        # as shade_fragments reads VRML97 Table 4.5: a missing texture counts as RGBA
        tex = _stage_texture(spec.stages[0], time_s) if spec is not None else None
        n_comp = 0 if spec is None else (4 if tex is None else tex.n_components)
        if n_comp < 3:                       # no texture, or a grey one: modulates diffuse
            rgba[:, :3] *= np.asarray(mat.diffuse, np.float32)
        if n_comp not in (2, 4):             # the texture has no alpha: the Material's
            rgba[:, 3] *= 1.0 - mat.transparency
        return rgba
    colors = (np.broadcast_to(np.array([*mat.diffuse, 1.0 - mat.transparency], np.float32),
                              (len(mesh.positions), 4)) if mesh.colors is None else mesh.colors)
    return shade_fragments(replace(mesh, material=None, colors=colors), t, b, None, camera, (),
                           time_s=time_s)


@njit(cache=True, parallel=True)
def _surface_kernel(pos, nrm, has_normals, tri, bary, origin, fwd, ortho, face_camera,
                    points, normal, dist):  # pragma: no cover - numba
    # One pass per fragment, no temporaries: the barycentric point (float64 from the
    # float32 corners), the interpolated (or flat) unit normal, optionally turned to
    # the side the camera sees, and the distance along the view axis.
    for m in prange(tri.shape[0]):
        i = 3 * tri[m]
        b1 = np.float64(bary[m, 0])
        b2 = np.float64(bary[m, 1])
        b0 = 1.0 - b1 - b2
        px = b0 * pos[i, 0] + b1 * pos[i + 1, 0] + b2 * pos[i + 2, 0]
        py = b0 * pos[i, 1] + b1 * pos[i + 1, 1] + b2 * pos[i + 2, 1]
        pz = b0 * pos[i, 2] + b1 * pos[i + 1, 2] + b2 * pos[i + 2, 2]
        points[m, 0] = px
        points[m, 1] = py
        points[m, 2] = pz
        if has_normals:
            nx = b0 * nrm[i, 0] + b1 * nrm[i + 1, 0] + b2 * nrm[i + 2, 0]
            ny = b0 * nrm[i, 1] + b1 * nrm[i + 1, 1] + b2 * nrm[i + 2, 1]
            nz = b0 * nrm[i, 2] + b1 * nrm[i + 1, 2] + b2 * nrm[i + 2, 2]
        else:
            ux = np.float64(pos[i + 1, 0]) - pos[i, 0]
            uy = np.float64(pos[i + 1, 1]) - pos[i, 1]
            uz = np.float64(pos[i + 1, 2]) - pos[i, 2]
            vx = np.float64(pos[i + 2, 0]) - pos[i, 0]
            vy = np.float64(pos[i + 2, 1]) - pos[i, 1]
            vz = np.float64(pos[i + 2, 2]) - pos[i, 2]
            nx = uy * vz - uz * vy
            ny = uz * vx - ux * vz
            nz = ux * vy - uy * vx
        ln = max(np.sqrt(nx * nx + ny * ny + nz * nz), 1e-30)
        nx /= ln
        ny /= ln
        nz /= ln
        dx = px - origin[0]
        dy = py - origin[1]
        dz = pz - origin[2]
        if face_camera:
            if ortho:
                vdot = nx * fwd[0] + ny * fwd[1] + nz * fwd[2]
            else:
                vdot = nx * dx + ny * dy + nz * dz
            if vdot > 0.0:
                nx, ny, nz = -nx, -ny, -nz
        normal[m, 0] = nx
        normal[m, 1] = ny
        normal[m, 2] = nz
        dist[m] = dx * fwd[0] + dy * fwd[1] + dz * fwd[2]


def surface_samples(positions: np.ndarray, normals: np.ndarray | None, tri: np.ndarray,
                    bary: np.ndarray, camera: Camera, face_camera: bool):
    """Position, unit normal and view-axis distance of fragments of one mesh.

    Parameters
    ----------
    positions : (T*3, 3) float32
        Triangle corners (world).
    normals : (T*3, 3) float32 or None
        Per-corner normals; None: the flat normal of each triangle.
    tri : (S,) int
        Triangle of each fragment.
    bary : (S, 2) float32
        Barycentrics ``(b1, b2)`` of corners 1 and 2.
    camera : Camera
    face_camera : bool
        Turn each normal to the side the camera sees (two-sided meshes).

    Returns
    -------
    points (S, 3) float64, normal (S, 3) float32, dist (S,) float64.
    The slow twin is :func:`pyafx.reference.capture.surface_samples`.

    Examples
    --------
    >>> tri = np.array([[-1, -1, 0], [1, -1, 0], [0, 1, 0]], np.float32)
    >>> p, n, d = surface_samples(tri, None, np.array([0]), np.array([[0.25, 0.5]], np.float32),
    ...                           Camera(position=(0, 0, 5)), True)
    >>> p.tolist(), n.tolist(), d.tolist()
    ([[0.0, 0.0, 0.0]], [[0.0, 0.0, 1.0]], [5.0])
    """
    S = len(tri)
    points = np.empty((S, 3), np.float64)
    normal = np.empty((S, 3), np.float32)
    dist = np.empty(S, np.float64)
    pos = np.ascontiguousarray(positions, np.float32)
    nrm = pos if normals is None else np.ascontiguousarray(normals, np.float32)
    fwd = np.ascontiguousarray(camera.rotation @ np.array([0.0, 0.0, -1.0]), np.float64)
    _surface_kernel(pos, nrm, normals is not None, np.ascontiguousarray(tri, np.int64),
                    np.ascontiguousarray(bary, np.float32),
                    np.asarray(camera.position, np.float64), fwd, bool(camera.orthographic),
                    bool(face_camera), points, normal, dist)
    return points, normal, dist


def _samples(meshes, mesh_id, tri, bary, pixel, layer, camera: Camera, time_s: float,
             towards_camera: bool = True) -> Capture:
    """Position, distance, albedo and normal of fragments (mesh, triangle, barycentrics)."""
    S = len(tri)
    if len(meshes) == 1:
        p, n, d = surface_samples(meshes[0].positions, meshes[0].normals, tri, bary, camera,
                                  towards_camera and not meshes[0].solid)
        return Capture(pixel, d, p, _albedo(meshes[0], tri, bary, camera, time_s), n, layer)
    points = np.empty((S, 3), np.float64)
    color = np.empty((S, 4), np.float32)
    normal = np.empty((S, 3), np.float32)
    dist = np.empty(S, np.float64)
    for m, mesh in enumerate(meshes):
        sel = np.flatnonzero(mesh_id == m)
        if not len(sel):
            continue
        t, b = tri[sel], bary[sel]
        points[sel], normal[sel], dist[sel] = surface_samples(
            mesh.positions, mesh.normals, t, b, camera, towards_camera and not mesh.solid)
        color[sel] = _albedo(mesh, t, b, camera, time_s)
    return Capture(pixel, dist, points, color, normal, layer)


def capture_view(meshes: list[TriangleMesh], camera: Camera, *, time_s: float = 0.0) -> Capture:
    """The nearest surface of ``meshes`` at every pixel centre of ``camera``.

    Back faces of solid meshes are culled, as the renderer does.

    Examples
    --------
    >>> tri = TriangleMesh(np.array([[-1, -1, 0], [1, -1, 0], [0, 1, 0]], np.float32))
    >>> cap = capture_view([tri], Camera(position=(0, 0, 5), width_px=8, height_px=8))
    >>> len(cap.pixel) > 0, float(cap.dist[0]), cap.normal[0].tolist()
    (True, 5.0, [0.0, 0.0, 1.0])
    """
    W, H = camera.width_px, camera.height_px
    zbuf = None
    win_mesh = np.full(W * H, -1, np.int32)
    win_tri = np.zeros(W * H, np.int64)
    win_bary = np.zeros((W * H, 2), np.float32)
    for m, mesh in enumerate(meshes):
        if mesh.n_triangles == 0:
            continue
        g = rasterize_triangles(mesh.positions, camera, zbuf, cull_back=mesh.solid)
        zbuf = g.depth
        won = np.flatnonzero(g.prim.ravel() >= 0)
        win_mesh[won] = m
        win_tri[won] = g.prim.ravel()[won]
        win_bary[won] = g.bary.reshape(-1, 2)[won]
    pix = np.flatnonzero(win_mesh >= 0)
    return _samples(meshes, win_mesh[pix], win_tri[pix], win_bary[pix], pix,
                    np.zeros(len(pix), np.int32), camera, time_s)


# ------------------------------------------------------------------ layered capture
@njit(cache=True)
def _tri_box(x0, y0, x1, y1, x2, y2, W, H):
    bx0 = max(int(np.ceil(min(x0, x1, x2) - 0.5)), 0)
    bx1 = min(int(np.floor(max(x0, x1, x2) - 0.5)), W - 1)
    by0 = max(int(np.ceil(min(y0, y1, y2) - 0.5)), 0)
    by1 = min(int(np.floor(max(y0, y1, y2) - 0.5)), H - 1)
    return bx0, bx1, by0, by1


@njit(cache=True, inline="always")
def _owns(w, ex, ey):
    # top-left rule on an edge (ex, ey) of a counter-clockwise (y down) triangle:
    # a centre exactly on it belongs to this triangle only for top / left edges
    if w > 0.0:
        return True
    if w < 0.0:
        return False
    return (ey == 0.0 and ex > 0.0) or ey < 0.0


@njit(cache=True)
def _scan_tri(t, sx, sy, sz, W, H, write, base, o_pix, o_z, o_tri, o_b):  # pragma: no cover
    x0, y0, z0 = sx[3 * t], sy[3 * t], sz[3 * t]
    x1, y1, z1 = sx[3 * t + 1], sy[3 * t + 1], sz[3 * t + 1]
    x2, y2, z2 = sx[3 * t + 2], sy[3 * t + 2], sz[3 * t + 2]
    area = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0)
    if not (area != 0.0 and np.isfinite(area) and np.isfinite(z0 + z1 + z2)):
        return 0
    if area < 0.0:           # orient counter-clockwise so the fill rule is one rule
        x1, y1, z1, x2, y2, z2 = x2, y2, z2, x1, y1, z1
        area = -area
        swap = True
    else:
        swap = False
    bx0, bx1, by0, by1 = _tri_box(x0, y0, x1, y1, x2, y2, W, H)
    n = 0
    inv = 1.0 / area
    for y in range(by0, by1 + 1):
        py = y + 0.5
        for x in range(bx0, bx1 + 1):
            px = x + 0.5
            w0 = (x2 - x1) * (py - y1) - (y2 - y1) * (px - x1)
            w1 = (x0 - x2) * (py - y2) - (y0 - y2) * (px - x2)
            w2 = (x1 - x0) * (py - y0) - (y1 - y0) * (px - x0)
            if not (_owns(w0, x2 - x1, y2 - y1) and _owns(w1, x0 - x2, y0 - y2)
                    and _owns(w2, x1 - x0, y1 - y0)):
                continue
            if write:
                b1, b2 = w1 * inv, w2 * inv
                if swap:
                    b1, b2 = b2, b1
                k = base + n
                o_pix[k] = y * W + x
                o_z[k] = (w0 * z0 + w1 * z1 + w2 * z2) * inv
                o_tri[k] = t
                o_b[k, 0] = b1
                o_b[k, 1] = b2
            n += 1
    return n


@njit(cache=True, parallel=True)
def _ortho_fragments(sx, sy, sz, W, H):  # pragma: no cover - numba
    T = sx.shape[0] // 3
    counts = np.zeros(T, np.int64)
    dummy_i = np.zeros(1, np.int64)
    dummy_f = np.zeros(1, np.float64)
    dummy_b = np.zeros((1, 2), np.float32)
    for t in prange(T):
        counts[t] = _scan_tri(t, sx, sy, sz, W, H, False, 0, dummy_i, dummy_f, dummy_i, dummy_b)
    starts = np.zeros(T + 1, np.int64)
    for t in range(T):
        starts[t + 1] = starts[t] + counts[t]
    S = starts[T]
    o_pix = np.empty(S, np.int64)
    o_z = np.empty(S, np.float64)
    o_tri = np.empty(S, np.int64)
    o_b = np.empty((S, 2), np.float32)
    for t in prange(T):
        if counts[t]:
            _scan_tri(t, sx, sy, sz, W, H, True, starts[t], o_pix, o_z, o_tri, o_b)
    return o_pix, o_z, o_tri, o_b


def _screen(positions: np.ndarray, camera: Camera):
    """Orthographic screen coordinates (px, y down) and depth of world points, float64."""
    p = np.asarray(positions, np.float64)
    v = camera.view_matrix()
    pc = np.einsum("ni,ji->nj", p, v[:3, :3]) + v[:3, 3]      # no threaded BLAS (decisions)
    s = camera.px_per_unit
    return (np.ascontiguousarray(0.5 * camera.width_px + s * pc[:, 0]),
            np.ascontiguousarray(0.5 * camera.height_px - s * pc[:, 1]),
            np.ascontiguousarray(-pc[:, 2]))


def ortho_fragments(positions: np.ndarray, camera: Camera):
    """Every (pixel centre, triangle) hit of an orthographic camera's rays, both faces.

    Parameters
    ----------
    positions : (T*3, 3) float
        Triangle corners (world).
    camera : Camera
        Orthographic.

    Returns
    -------
    pixel (S,) int64 ``y·W + x``; depth (S,) float64; tri (S,) int64; bary (S, 2) float32
    (of corners 1, 2), in triangle order. A centre on an edge shared by two triangles
    counts once (top-left rule, as the rasteriser).

    Examples
    --------
    >>> quad = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, -1, 0], [1, 1, 0], [-1, 1, 0]])
    >>> cam = Camera(position=(0, 0, 5), orthographic=True, ortho_size=2, width_px=4, height_px=4)
    >>> pix, z, tri, b = ortho_fragments(quad, cam)
    >>> len(pix), sorted(pix.tolist()) == list(range(16)), float(z[0])
    (16, True, 5.0)
    """
    if not camera.orthographic:
        raise ValueError("ortho_fragments needs an orthographic camera")
    sx, sy, sz = _screen(positions, camera)
    return _ortho_fragments(sx, sy, sz, int(camera.width_px), int(camera.height_px))


def capture_layers(meshes: list[TriangleMesh], camera: Camera, max_layers: int = 8, *,
                   time_s: float = 0.0, merge_dist: float | None = None) -> Capture:
    """Every surface along each orthographic pixel ray, front to back, up to ``max_layers``.

    Hits closer than ``merge_dist`` (default 1e-6 of the view's extent) to the previous
    one on the same ray are one surface (a ray through a shared vertex or a
    duplicated face).

    Examples
    --------
    >>> quad = lambda z: [[-1, -1, z], [1, -1, z], [1, 1, z], [-1, -1, z], [1, 1, z], [-1, 1, z]]
    >>> m = TriangleMesh(np.array(quad(0) + quad(-1), np.float32), solid=False)
    >>> cam = Camera(position=(0, 0, 5), orthographic=True, ortho_size=2, width_px=4, height_px=4)
    >>> cap = capture_layers([m], cam)
    >>> len(cap.pixel), sorted(set(cap.dist.tolist())), int(cap.layer.max())
    (32, [5.0, 6.0], 1)
    """
    parts = []
    for m, mesh in enumerate(meshes):
        if mesh.n_triangles:
            pix, z, tri, b = ortho_fragments(mesh.positions, camera)
            parts.append((np.full(len(pix), m, np.int32), pix, z, tri, b))
    if not parts:
        e = np.zeros(0, np.int64)
        return Capture(e, np.zeros(0), np.zeros((0, 3)), np.zeros((0, 4), np.float32),
                       np.zeros((0, 3), np.float32), np.zeros(0, np.int32))
    mid, pix, z, tri, b = (np.concatenate(x) for x in zip(*parts))
    order = np.lexsort((z, pix))
    mid, pix, z, tri, b = mid[order], pix[order], z[order], tri[order], b[order]
    eps = merge_dist if merge_dist is not None else 1e-6 * camera.ortho_size
    same = np.zeros(len(pix), bool)
    same[1:] = (pix[1:] == pix[:-1]) & (z[1:] - z[:-1] <= eps)
    keep = ~same
    mid, pix, z, tri, b = mid[keep], pix[keep], z[keep], tri[keep], b[keep]
    first = np.searchsorted(pix, pix, side="left")
    layer = (np.arange(len(pix)) - first).astype(np.int32)
    sel = layer < max_layers
    # normals as the mesh gives them: a back layer is seen from other directions,
    # so turning it towards this camera would be wrong
    return _samples(meshes, mid[sel], tri[sel], b[sel], pix[sel], layer[sel], camera, time_s,
                    towards_camera=False)


__all__ = ["Capture", "capture_view", "capture_layers", "ortho_fragments", "surface_samples"]
