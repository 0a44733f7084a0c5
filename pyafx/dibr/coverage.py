"""How much of a mesh the captured views of ``pyafx dibr make`` see.

A box layout's six orthographic views miss surfaces that face a view but are hidden
from it (a torus's inner ring, a well's walls, the sides of bars standing in a row):
no sample lies there, and the render shows holes (docs/dibr-quality.md). At make
time :func:`unseen_area_fraction` scatters points over the mesh uniformly by area and
asks each view's captured distance map whether it sampled the surface there: the
point projects inside the view, faces it (a back face of a solid mesh is culled) and
lies within a pixel footprint of the distance the view stored.

Pure numpy: one projection per view of a fixed number of points (default 100 000,
so the fraction has a standard error under 0.03 % near the 0.5 % threshold).
"""

from __future__ import annotations

import numpy as np

__all__ = ["unseen_area_fraction", "surface_samples"]

_MIN_COS = 0.1          # a view that meets the surface this obliquely samples too little of it


def surface_samples(meshes, n: int, seed: int = 0):
    """``n`` points uniform by area over the triangles of ``meshes``, with their unit
    face normals and whether the face is two-sided.

    Examples
    --------
    >>> import numpy as np
    >>> from pyafx.drawables import TriangleMesh
    >>> m = TriangleMesh(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32))
    >>> p, nrm, two = surface_samples([m], 1000)
    >>> bool(np.all(p[:, 0] + p[:, 1] <= 1 + 1e-9)), nrm[0].tolist(), bool(two.any())
    (True, [0.0, 0.0, 1.0], False)
    """
    tris, two = [], []
    for m in meshes:
        t = np.asarray(m.positions, np.float64).reshape(-1, 3, 3)
        tris.append(t)
        two.append(np.full(len(t), not m.solid))
    if not tris:
        return np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0, bool)
    t = np.concatenate(tris)
    two_sided = np.concatenate(two)
    cross = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
    area = np.linalg.norm(cross, axis=1)
    ok = np.isfinite(area) & (area > 0)
    if not ok.any():
        return np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0, bool)
    t, cross, area, two_sided = t[ok], cross[ok], area[ok], two_sided[ok]
    rng = np.random.default_rng(seed)
    k = rng.choice(len(t), size=int(n), p=area / area.sum())
    r1, r2 = np.sqrt(rng.random(int(n))), rng.random(int(n))
    a, b, c = t[k, 0], t[k, 1], t[k, 2]
    p = (1 - r1)[:, None] * a + (r1 * (1 - r2))[:, None] * b + (r1 * r2)[:, None] * c
    return p, cross[k] / area[k, None], two_sided[k]


def unseen_area_fraction(meshes, cameras, dist_maps, *, n: int = 100_000, seed: int = 0) -> float:
    """Share of the mesh area that no view sampled.

    Parameters
    ----------
    meshes : list of TriangleMesh
        World space, as captured.
    cameras : list of (name, DepthCamera)
    dist_maps : list of (H, W) float arrays
        Each view's captured distance along its axis, VRML order (row 0 = bottom),
        ``inf`` where it saw nothing (:func:`pyafx.pipeline.authoring.capture_views`).
    n : int
        Surface points tested.

    Returns
    -------
    float in [0, 1]

    Examples
    --------
    >>> import numpy as np
    >>> from pyafx.dibr.camera import DepthCamera
    >>> from pyafx.drawables import TriangleMesh
    >>> quad = TriangleMesh(np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, -1, 0], [1, 1, 0],
    ...                               [-1, 1, 0]], np.float32))
    >>> cam = DepthCamera.from_fields(position=(0, 0, 2), orientation=(0, 0, 1, 0), fov=(2, 2),
    ...                               near=0.5, far=4, orthographic=True, width_px=8, height_px=8,
    ...                               d_max=65535)
    >>> seen, left_half = np.full((8, 8), 2.0), np.full((8, 8), 2.0)
    >>> left_half[:, 4:] = np.inf                  # the view saw only x < 0
    >>> unseen_area_fraction([quad], [("f", cam)], [seen], n=4000)
    0.0
    >>> round(unseen_area_fraction([quad], [("f", cam)], [left_half], n=4000), 1)
    0.5
    """
    p, nrm, two = surface_samples(meshes, n, seed)
    if not len(p):
        return 0.0
    seen = np.zeros(len(p), bool)
    for (_, cam), dmap in zip(cameras, dist_maps):
        todo = np.flatnonzero(~seen)
        if not len(todo):
            break
        q = p[todo]
        i, j, _ = cam.local_to_pixel(q)
        ii, jj = np.floor(i + 0.5).astype(np.int64), np.floor(j + 0.5).astype(np.int64)
        inside = (ii >= 0) & (ii < cam.width_px) & (jj >= 0) & (jj < cam.height_px)
        dist = -np.einsum("ni,i->n", q - cam.position, cam.rotation[:, 2])
        cos = -np.einsum("ni,ni->n", nrm[todo], cam.view_directions(q))
        cos = np.where(two[todo], np.abs(cos), cos)
        facing = cos > _MIN_COS
        stored = np.full(len(q), np.inf)
        stored[inside] = np.asarray(dmap)[jj[inside], ii[inside]]
        # within a pixel a slanted surface's distance runs over h·tan(θ); the stored one
        # is at the pixel centre, the point anywhere in the pixel
        h = cam.pixel_spacing(dist).max(axis=1)
        tan = np.sqrt(np.clip(1 - cos ** 2, 0, None)) / np.maximum(cos, _MIN_COS)
        tol = h * (1.0 + tan) + cam.quantum()
        seen[todo] = inside & facing & (np.abs(stored - dist) <= tol)
    return float(1.0 - seen.mean())
