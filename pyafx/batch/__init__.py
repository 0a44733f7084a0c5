"""Batch jobs on Dask: render, convert, validate or ``dibr make`` many files, or render
an animation's frames, as independent tasks on a ``LocalCluster`` (default: one
process per core) or an existing ``dask.distributed`` scheduler.

* :func:`run` — one task per input file (:mod:`.tasks`), resumable through the job's
  journal ``out/pyafx-batch.jsonl`` (:mod:`.journal`);
* :func:`animate` — an animation's frames as tasks, written in order by the client
  (:mod:`.frames`).

Dask is imported only when a job starts (``pip install 'pyafx[batch]'``).
"""

from __future__ import annotations

from pyafx.batch.frames import animate
from pyafx.batch.job import BatchResult, run

__all__ = ["run", "animate", "BatchResult"]
