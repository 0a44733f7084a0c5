"""Slow twins of :mod:`pyafx.morph`'s ``_dense_kernel`` and ``_sparse_kernel``
(AFX Amd 1 MorphShape: ``value = base + Σᵢ wᵢ · (targetᵢ − base)``), in float64.

(:func:`pyafx.morph.evaluate_reference`, the whole-model oracle on nodes, stays in
:mod:`pyafx.morph`: it is no kernel twin but walks nodes with the model's helpers.)
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

__all__ = ["dense_reference", "sparse_reference"]


def dense_reference(base: np.ndarray, deltas: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Slow, obvious twin of the dense kernel: ``base + Σᵢ wᵢ · deltas[i]`` in float64.

    Parameters
    ----------
    base : (m,) float32
    deltas : (T, m) float32
    weights : (T,) float

    Examples
    --------
    >>> dense_reference(np.zeros(2, np.float32), np.ones((2, 2), np.float32), np.array([1., 2.]))
    array([3., 3.])
    """
    out = base.astype(np.float64)
    for wt, d in zip(weights, deltas):
        out = out + float(wt) * d.astype(np.float64)
    return out


def sparse_reference(base: np.ndarray, targets: Sequence[tuple[np.ndarray, np.ndarray]],
                     weights: np.ndarray) -> np.ndarray:
    """Slow twin of the sparse kernel: ``base`` plus each target's ``w · vals`` at its rows.

    Parameters
    ----------
    base : (n, k) float32
    targets : list of (rows (r,) int, vals (r, k) float32), one per target
    weights : (T,) float

    Examples
    --------
    >>> b = np.zeros((3, 1), np.float32)
    >>> sparse_reference(b, [(np.array([1]), np.ones((1, 1), np.float32))], np.array([0.5]))[:, 0]
    array([0. , 0.5, 0. ])
    """
    out = base.astype(np.float64)
    for wt, (rows, vals) in zip(weights, targets):
        np.add.at(out, np.asarray(rows), float(wt) * vals.astype(np.float64))
    return out
