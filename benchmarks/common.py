"""Helpers shared by the benchmark scripts: alternating medians, load and recorded figures.

The machine is shared, so one timing means little: :func:`alternate` runs ours and its
anchor in turns (the load drifts; alternation shares it out evenly) and keeps the
**median** of each. Every benchmark records its figures with :func:`record`;
``python -m benchmarks --json out.json`` writes them with the load average and the
core count.
"""

from __future__ import annotations

import os
import time
from typing import Callable

import numpy as np

#: Rounds of :func:`alternate` unless a script asks for more (issue 25: at least 7).
ROUNDS = 7

#: benchmark name → figures recorded by :func:`record` during this process.
RESULTS: dict[str, dict] = {}


def load_average() -> float:
    """The one-minute load average (0.0 where the platform has none)."""
    try:
        return float(os.getloadavg()[0])
    except OSError:
        return 0.0


def machine() -> dict:
    """Core count, numba's thread count and the load now: what a figure depends on."""
    info = {"cores": os.cpu_count(), "load_average": load_average()}
    try:
        import numba

        info["numba_threads"] = numba.get_num_threads()
    except ImportError:      # a benchmark without kernels
        pass
    return info


def record(bench: str, **figures) -> dict:
    """Store ``figures`` (numbers or short strings) under ``bench`` for the JSON report."""
    RESULTS.setdefault(bench, {}).update(figures)
    return RESULTS[bench]


class Medians(dict):
    """name → median wall seconds; ``.cpu``: name → median process CPU seconds (all
    threads). On a loaded machine the wall time of a short call is mostly waiting for
    a core, the CPU time much less so: report both."""

    cpu: dict[str, float]


def alternate(fns: dict[str, Callable[[], object]], rounds: int = ROUNDS, *,
              warm_up: bool = True) -> Medians:
    """Median wall (and CPU) time in seconds of each of ``fns`` over ``rounds`` alternating rounds.

    Round ``r`` runs the functions in order, round ``r + 1`` in reverse, so none of
    them always follows the same neighbour. One warm-up call each first (numba
    compilation and first-touch page faults are not what we measure).
    """
    names = list(fns)
    if warm_up:
        for n in names:
            fns[n]()
    times: dict[str, list[float]] = {n: [] for n in names}
    cpu: dict[str, list[float]] = {n: [] for n in names}
    for r in range(max(1, rounds)):
        for n in (names if r % 2 == 0 else names[::-1]):
            t0, c0 = time.perf_counter(), time.process_time()
            fns[n]()
            times[n].append(time.perf_counter() - t0)
            cpu[n].append(time.process_time() - c0)
    out = Medians({n: float(np.median(v)) for n, v in times.items()})
    out.cpu = {n: float(np.median(v)) for n, v in cpu.items()}
    return out


def median_of(fn: Callable[[], object], rounds: int = ROUNDS, *, warm_up: bool = True) -> float:
    """Median wall time of ``fn`` alone (for figures that have no anchor of their own)."""
    return alternate({"fn": fn}, rounds, warm_up=warm_up)["fn"]


def best_of(fn: Callable[[], object], repeat: int = ROUNDS, *, warm_up: bool = True) -> float:
    """Old name kept for the scripts that call it: now the median of at least
    :data:`ROUNDS` rounds, not the best (a best time on a shared machine is luck)."""
    return median_of(fn, max(repeat, ROUNDS), warm_up=warm_up)


def print_load(when: str) -> float:
    """Print and return the load average, ``when`` being "start" or "end"."""
    la = load_average()
    print(f"load average at {when}: {la:.2f} on {os.cpu_count()} cores", flush=True)
    return la
