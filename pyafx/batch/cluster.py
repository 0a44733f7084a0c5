"""Where a batch job runs: an existing Dask scheduler (``--scheduler``, else the
``DASK_SCHEDULER_ADDRESS`` environment variable), or a ``LocalCluster`` of one
single-threaded worker process per core. Before any task, every worker checks that
it can read the inputs and write the output folder (a cluster's workers must see the
same paths).
"""

from __future__ import annotations

import logging
import os
from contextlib import contextmanager

from pyafx.base.errors import PyafxError

__all__ = ["connect", "check_workers", "BatchError"]


class BatchError(PyafxError):
    """A job that cannot start: no Dask, no scheduler, a worker that cannot see the inputs."""


def _need_dask():
    try:
        import distributed  # noqa: F401
    except ImportError:
        raise BatchError("pyafx batch needs Dask: pip install 'pyafx[batch]' "
                         "(or pip install 'dask[distributed]')") from None


@contextmanager
def connect(scheduler: str | None = None, workers: int | None = None, retries: int = 2):
    """A ``distributed.Client``: to ``scheduler`` (or ``DASK_SCHEDULER_ADDRESS``), else
    to a new LocalCluster of ``workers`` processes (default one per core), closed on exit.

    A worker that dies mid-task has its task re-run elsewhere; on a LocalCluster the
    scheduler gives up on a task after ``retries`` + 1 such deaths (its
    ``allowed-failures``). A scheduler started separately keeps its own setting.
    """
    _need_dask()
    import dask
    from distributed import Client, LocalCluster

    address = scheduler or os.environ.get("DASK_SCHEDULER_ADDRESS")
    if address:
        try:
            client = Client(address, timeout="20s")
        except (OSError, TimeoutError) as e:
            raise BatchError(f"cannot reach the Dask scheduler at {address}: {e}") from None
        try:
            yield client
        finally:
            client.close()
        return
    cores = os.cpu_count() or 1
    n = workers or cores
    # the splatter's parallel kernels share the cores among the workers: n workers with
    # all cores each would oversubscribe them, one worker alone still gets them all
    env = {"NUMBA_NUM_THREADS": str(max(1, cores // n))}
    with dask.config.set({"distributed.scheduler.allowed-failures": retries + 1}):
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, env=env,
                               dashboard_address=":0", silence_logs=logging.CRITICAL)
    try:
        client = Client(cluster)
        try:
            yield client
        finally:
            client.close()
    finally:
        cluster.close()


def _has_bokeh() -> bool:
    try:
        import bokeh  # noqa: F401
    except ImportError:
        return False
    return True


def dashboard(client) -> str | None:
    """The dashboard's address, when the cluster serves one (its pages need bokeh; the
    scheduler's HTTP server runs without it, serving only health and metrics)."""
    if not _has_bokeh():
        return None
    try:
        services = client.scheduler_info().get("services", {})
    except Exception:   # an old or unusual scheduler: say nothing rather than guess
        return None
    return client.dashboard_link if "dashboard" in services else None


def check_workers(client, paths: list[str], out_dir: str | None) -> dict:
    """Raise a BatchError naming the worker and path if a worker cannot read an input or
    write ``out_dir``; returns each worker's numba cache facts (:func:`.tasks.worker_info`)."""
    from pyafx.batch.tasks import check_paths, worker_info

    client.wait_for_workers(1, timeout=60)
    problems = client.run(check_paths, paths, out_dir)
    for worker, bad in sorted(problems.items()):
        if bad:
            raise BatchError(f"worker {worker}: {bad[0]} (the workers must see the inputs and the "
                             f"output folder at the same paths as this machine)")
    return client.run(worker_info)
