"""Slow, obvious twin of :func:`pyafx.dibr.normals.pca_normals`: the covariance of
every neighbourhood as a stacked array and ``np.linalg.eigh`` (eigenvalues in
ascending order, so column 0 is the smallest principal axis)."""

from __future__ import annotations

import numpy as np


def pca_normals(points: np.ndarray, neighbours: np.ndarray) -> np.ndarray:
    """(N, 3) float32 unit normals of ``points`` (N, 3) from ``neighbours`` (N, k)."""
    p = np.asarray(points, np.float64)
    nb = p[np.asarray(neighbours)]                       # (N, k, 3)
    nb = nb - nb.mean(axis=1, keepdims=True)
    cov = np.einsum("nki,nkj->nij", nb, nb)
    n = np.linalg.eigh(cov)[1][:, :, 0]
    out = p - p.mean(axis=0)
    n = np.where((np.einsum("ij,ij->i", n, out) < 0)[:, None], -n, n)
    return n.astype(np.float32)
