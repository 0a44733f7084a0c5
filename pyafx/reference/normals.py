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


def propagate_signs(order, pred, normals, sign) -> np.ndarray:
    """Twin of :func:`pyafx.dibr.normals._propagate_signs`: walk the search ``order``;
    each point takes its parent's sign, flipped where their normals disagree."""
    sign = np.array(sign, np.float64)
    for i in order:
        j = pred[i]
        if j >= 0:
            sign[i] = sign[j] if float(np.dot(normals[i], normals[j])) >= 0 else -sign[j]
    return sign
