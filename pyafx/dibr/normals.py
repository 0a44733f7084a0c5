"""Point-cloud normals from k nearest neighbours (principal component analysis).

The neighbours come from scipy's ``cKDTree`` (queried in the tree's own point
order, so consecutive queries walk the same leaves: about twice as fast as in the
cloud's order); the covariance of each neighbourhood and its smallest principal
axis are one compiled pass (:func:`pca_normals`), the axis in closed form
(eigenvalues of a symmetric 3×3 matrix by the trigonometric method, the
eigenvector as the longest cross product of two rows of ``A − λ·I``). The slow twin
is :func:`pyafx.reference.normals.pca_normals` (stacked ``np.linalg.eigh``).
"""

from __future__ import annotations

import numpy as np
from pyafx.base.numba_cache import njit, prange  # numba itself: on first call


@njit(cache=True, inline="always")
def _smallest_axis(a00, a01, a02, a11, a12, a22):  # pragma: no cover - numba
    # Unit eigenvector of the smallest eigenvalue of a symmetric 3×3 matrix.
    s = max(abs(a00), abs(a01), abs(a02), abs(a11), abs(a12), abs(a22))
    if not s > 0.0:
        return 0.0, 0.0, 1.0
    a00 /= s; a01 /= s; a02 /= s; a11 /= s; a12 /= s; a22 /= s
    q = (a00 + a11 + a22) / 3.0
    b00 = a00 - q; b11 = a11 - q; b22 = a22 - q
    p2 = (b00 * b00 + b11 * b11 + b22 * b22 + 2.0 * (a01 * a01 + a02 * a02 + a12 * a12)) / 6.0
    if p2 < 1e-30:                       # a multiple of the identity: no preferred axis
        return 0.0, 0.0, 1.0
    pp = np.sqrt(p2)
    det = (b00 * (b11 * b22 - a12 * a12) - a01 * (a01 * b22 - a12 * a02)
           + a02 * (a01 * a12 - b11 * a02))
    r = min(max(det / (2.0 * pp * pp * pp), -1.0), 1.0)
    lam = q + 2.0 * pp * np.cos(np.arccos(r) / 3.0 + 2.0 * np.pi / 3.0)
    m00 = a00 - lam; m11 = a11 - lam; m22 = a22 - lam
    # rows (m00 a01 a02), (a01 m11 a12), (a02 a12 m22); the null vector is parallel
    # to the cross product of any two independent rows: take the longest
    c0x = a01 * a12 - a02 * m11; c0y = a02 * a01 - m00 * a12; c0z = m00 * m11 - a01 * a01
    c1x = a01 * m22 - a02 * a12; c1y = a02 * a02 - m00 * m22; c1z = m00 * a12 - a01 * a02
    c2x = m11 * m22 - a12 * a12; c2y = a12 * a02 - a01 * m22; c2z = a01 * a12 - m11 * a02
    l0 = c0x * c0x + c0y * c0y + c0z * c0z
    l1 = c1x * c1x + c1y * c1y + c1z * c1z
    l2 = c2x * c2x + c2y * c2y + c2z * c2z
    if l0 >= l1 and l0 >= l2:
        x, y, z, ll = c0x, c0y, c0z, l0
    elif l1 >= l2:
        x, y, z, ll = c1x, c1y, c1z, l1
    else:
        x, y, z, ll = c2x, c2y, c2z, l2
    if ll > 1e-24:
        inv = 1.0 / np.sqrt(ll)
        return x * inv, y * inv, z * inv
    # the smallest eigenvalue is double (rank-1 A − λI): any axis normal to its row
    rx, ry, rz = m00, a01, a02
    if a01 * a01 + m11 * m11 + a12 * a12 > rx * rx + ry * ry + rz * rz:
        rx, ry, rz = a01, m11, a12
    if a02 * a02 + a12 * a12 + m22 * m22 > rx * rx + ry * ry + rz * rz:
        rx, ry, rz = a02, a12, m22
    if abs(rx) <= abs(ry) and abs(rx) <= abs(rz):       # cross with the least aligned axis
        x, y, z = 0.0, rz, -ry
    elif abs(ry) <= abs(rz):
        x, y, z = -rz, 0.0, rx
    else:
        x, y, z = ry, -rx, 0.0
    ll = x * x + y * y + z * z
    if not ll > 0.0:
        return 0.0, 0.0, 1.0
    inv = 1.0 / np.sqrt(ll)
    return x * inv, y * inv, z * inv


@njit(cache=True, parallel=True)
def _pca_kernel(p, idx, rows, centre, out):  # pragma: no cover - numba
    k = idx.shape[1]
    for r in prange(idx.shape[0]):
        mx = 0.0; my = 0.0; mz = 0.0
        for a in range(k):
            q = idx[r, a]
            mx += p[q, 0]; my += p[q, 1]; mz += p[q, 2]
        mx /= k; my /= k; mz /= k
        c00 = 0.0; c01 = 0.0; c02 = 0.0; c11 = 0.0; c12 = 0.0; c22 = 0.0
        for a in range(k):
            q = idx[r, a]
            dx = p[q, 0] - mx; dy = p[q, 1] - my; dz = p[q, 2] - mz
            c00 += dx * dx; c01 += dx * dy; c02 += dx * dz
            c11 += dy * dy; c12 += dy * dz; c22 += dz * dz
        nx, ny, nz = _smallest_axis(c00, c01, c02, c11, c12, c22)
        i = rows[r]
        if nx * (p[i, 0] - centre[0]) + ny * (p[i, 1] - centre[1]) + nz * (p[i, 2] - centre[2]) < 0.0:
            nx, ny, nz = -nx, -ny, -nz
        out[i, 0] = nx
        out[i, 1] = ny
        out[i, 2] = nz


def pca_normals(points: np.ndarray, neighbours: np.ndarray, rows: np.ndarray | None = None
                ) -> np.ndarray:
    """Unit normals: the smallest principal axis of each point's neighbourhood, turned
    away from the cloud's centroid.

    Parameters
    ----------
    points : (N, 3) float64
    neighbours : (M, k) int
        Row r lists the neighbours (the point itself included) of point ``rows[r]``.
    rows : (M,) int, optional
        Which point each row of ``neighbours`` belongs to (default ``arange(N)``).

    Returns
    -------
    (N, 3) float32 (rows no neighbour list names stay 0).

    Examples
    --------
    >>> g = np.stack(np.meshgrid(np.arange(3.0), np.arange(3.0)), -1).reshape(-1, 2)
    >>> pts = np.concatenate([g, np.zeros((9, 1))], 1)
    >>> np.abs(pca_normals(pts, np.tile(np.arange(9), (9, 1))))[4].tolist()
    [0.0, 0.0, 1.0]
    """
    p = np.ascontiguousarray(points, np.float64).reshape(-1, 3)
    nb = np.ascontiguousarray(neighbours, np.int64)
    rows = np.arange(len(p)) if rows is None else np.ascontiguousarray(rows, np.int64)
    out = np.zeros((len(p), 3), np.float32)
    if len(nb):
        _pca_kernel(p, nb, rows, p.mean(axis=0), out)
    return out


@njit(cache=True)
def _propagate_signs(order, pred, normals, sign):  # pragma: no cover - numba
    # along the search tree: a point's normal agrees with its parent's
    for a in range(order.shape[0]):
        i = order[a]
        j = pred[i]
        if j < 0:
            continue
        d = normals[i, 0] * normals[j, 0] + normals[i, 1] * normals[j, 1] + normals[i, 2] * normals[j, 2]
        sign[i] = sign[j] if d >= 0.0 else -sign[j]


def orient_normals(points: np.ndarray, normals: np.ndarray, neighbours: np.ndarray) -> np.ndarray:
    """Flip ``normals`` so that neighbours agree and each surface's normals face outwards.

    PCA gives each normal up to its sign; turning them all away from the cloud's
    centroid fails wherever a surface faces its own centre (a torus's inner ring, a
    cup's inside). Here the signs propagate over a breadth-first search of the
    ``neighbours`` graph (Hoppe et al. 1992 propagate over its minimum spanning tree;
    the search tree is much cheaper and holds on smooth surfaces), from one seed per
    connected part: its point farthest from the part's centroid, whose outward normal
    points away from that centroid.

    Parameters
    ----------
    points : (N, 3) float
    normals : (N, 3) float
        Unit normals, any signs.
    neighbours : (N, k) int
        Each point's nearest neighbours (itself may be among them).

    Returns
    -------
    (N, 3) float32

    Examples
    --------
    >>> t = np.linspace(0, 2 * np.pi, 400, endpoint=False)
    >>> ring = np.stack([np.cos(t), np.sin(t), 0 * t], 1)          # a circle's outward normals,
    >>> flipped = ring * np.where(np.arange(400) % 3 == 0, -1, 1)[:, None]   # a third flipped
    >>> nb = (np.arange(400)[:, None] + np.arange(-2, 3)) % 400
    >>> bool(np.all(np.sum(orient_normals(ring, flipped, nb) * ring, axis=1) > 0.99))
    True
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import breadth_first_order, connected_components

    p = np.asarray(points, np.float64).reshape(-1, 3)
    n = np.ascontiguousarray(normals, np.float64).reshape(-1, 3)
    nb = np.asarray(neighbours, np.int64).reshape(len(p), -1)
    N = len(p)
    rows = np.repeat(np.arange(N), nb.shape[1])
    graph = coo_matrix((np.ones(len(rows), np.int8), (rows, nb.ravel())), shape=(N, N)).tocsr()
    n_parts, label = connected_components(graph, directed=False)
    sign = np.ones(N)
    # the seed of each part: its point farthest from the part's centroid
    counts = np.bincount(label, minlength=n_parts)
    centre = np.stack([np.bincount(label, p[:, a], n_parts) for a in range(3)], 1) / counts[:, None]
    far = np.einsum("ij,ij->i", p - centre[label], p - centre[label])
    order_far = np.lexsort((-far, label))
    seeds = order_far[np.searchsorted(label[order_far], np.arange(n_parts))]
    sym = graph.maximum(graph.T)
    for seed in seeds:
        order, pred = breadth_first_order(sym, int(seed), directed=False, return_predecessors=True)
        out = np.dot(n[seed], p[seed] - centre[label[seed]])
        sign[seed] = -1.0 if out < 0 else 1.0
        _propagate_signs(order.astype(np.int64), pred.astype(np.int64), n, sign)
    return (n * sign[:, None]).astype(np.float32)


def knn_normals(points: np.ndarray, k: int, tree=None, *, distances: bool = False):
    """Normals of a point cloud from its ``k`` nearest neighbours (:func:`pca_normals`),
    oriented consistently (:func:`orient_normals`).

    ``tree``: a ``scipy.spatial.cKDTree`` of ``points`` when the caller has one.
    ``distances``: also return the ``(N, k)`` distances to each point's neighbours
    (itself first), for callers that need the local spacing too.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> p = rng.normal(size=(2000, 3)); p /= np.linalg.norm(p, axis=1, keepdims=True)
    >>> n = knn_normals(p, 10)
    >>> bool(np.all(np.sum(n * p, axis=1) > 0.99))          # the sphere's outward normals
    True
    """
    from scipy.spatial import cKDTree

    p = np.ascontiguousarray(points, np.float64).reshape(-1, 3)
    k = int(min(k, len(p)))
    if k < 1:
        return np.zeros((len(p), 3), np.float32)
    tree = cKDTree(p) if tree is None else tree
    # the tree's own order: neighbouring queries share leaves (cache, pruning)
    rows = np.ascontiguousarray(tree.indices, np.int64)
    dist, idx = tree.query(p[rows], k=k, workers=-1)
    idx = idx.reshape(len(p), k)
    normals = pca_normals(p, idx, rows)
    neighbours = np.empty_like(idx)
    neighbours[rows] = idx
    oriented = orient_normals(p, normals, neighbours)
    if not distances:
        return oriented
    d = np.empty((len(p), k))
    d[rows] = np.asarray(dist).reshape(len(p), k)
    return oriented, d


__all__ = ["pca_normals", "knn_normals", "orient_normals"]
