"""``pyafx.base.numba_cache.run_ranges``: the parallel loop the kernels use instead of parfors."""

import numba
import numpy as np
import pytest

from pyafx.base.numba_cache import njit, run_ranges


@njit(cache=False, nogil=True)
def _count_visits(lo, hi, seen):
    for i in range(lo, hi):
        seen[i] += 1


@pytest.mark.parametrize("n", [0, 1, 7, 1001])
def test_every_item_once_whatever_the_thread_count(n):
    nt = numba.get_num_threads()
    try:
        for threads in sorted({1, nt}):
            numba.set_num_threads(threads)
            seen = np.zeros(n, np.int64)
            run_ranges(_count_visits, n, seen)
            assert np.array_equal(seen, np.ones(n, np.int64))
    finally:
        numba.set_num_threads(nt)


def test_a_chunk_error_reaches_the_caller():
    def kernel(lo, hi, n):
        if hi == n:                       # the last chunk, on whichever thread runs it
            raise ValueError(f"bad chunk {lo}..{hi}")
    with pytest.raises(ValueError, match="bad chunk"):
        run_ranges(kernel, 100, 100)


@pytest.mark.skipif(not hasattr(__import__("os"), "fork"), reason="needs os.fork")
def test_works_in_a_forked_child_after_the_parent_used_its_threads():
    import os

    seen = np.zeros(1000, np.int64)
    run_ranges(_count_visits, len(seen), seen)          # the parent's pool exists now
    pid = os.fork()
    if pid == 0:                                         # child: a hang here fails by timeout
        ok = False
        try:
            child = np.zeros(1000, np.int64)
            run_ranges(_count_visits, len(child), child)
            ok = bool((child == 1).all())
        finally:
            os._exit(0 if ok else 1)
    deadline = __import__("time").monotonic() + 60
    while True:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            break
        if __import__("time").monotonic() > deadline:
            os.kill(pid, 9)
            os.waitpid(pid, 0)
            pytest.fail("run_ranges hung in a forked child")
        __import__("time").sleep(0.05)
    assert os.waitstatus_to_exitcode(status) == 0
