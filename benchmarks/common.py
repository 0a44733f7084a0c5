"""Helpers shared by the benchmark scripts."""

from __future__ import annotations

import time

import numpy as np


def best_of(fn, repeat: int = 7, *, warm_up: bool = True) -> float:
    """Best wall time of ``repeat`` calls of ``fn`` in seconds (after one warm-up call:
    numba compilation and first-touch page faults are not what we measure)."""
    if warm_up:
        fn()
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best
