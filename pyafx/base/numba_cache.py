"""Where numba keeps pyafx's compiled kernels.

numba caches compiled kernels in ``__pycache__`` beside each module. When pyafx is
installed where the user cannot write (a system site-packages, a read-only image),
every process would compile again — up to a minute. :func:`configure` therefore
points ``NUMBA_CACHE_DIR`` at a per-user cache folder in that case. It runs when
``pyafx`` is imported, before any module imports numba (numba reads the variable
once, at its own import). A ``NUMBA_CACHE_DIR`` the user set is left alone.

Examples
--------
>>> from pathlib import Path
>>> choose_cache_dir(Path("/opt/pyafx"), environ={"HOME": "/home/u"}, writable=lambda p: False)
PosixPath('/home/u/.cache/pyafx/numba')
>>> choose_cache_dir(Path("/opt/pyafx"), environ={}, writable=lambda p: True) is None
True
"""

from __future__ import annotations

import os
import threading
from contextlib import contextmanager
from pathlib import Path
from typing import Callable, Mapping

__all__ = ["configure", "choose_cache_dir", "user_cache_dir", "njit", "prange", "LazyKernel",
           "parallel_chunks", "numba_loaded", "run_ranges"]

PACKAGE_DIR = Path(__file__).resolve().parent


def user_cache_dir(environ: Mapping[str, str] = os.environ) -> Path:
    """The per-user cache folder: ``$XDG_CACHE_HOME/pyafx`` or ``~/.cache/pyafx``
    (``%LOCALAPPDATA%\\pyafx`` on Windows)."""
    if os.name == "nt" and environ.get("LOCALAPPDATA"):
        return Path(environ["LOCALAPPDATA"]) / "pyafx"
    base = environ.get("XDG_CACHE_HOME") or str(Path(environ.get("HOME", "~")).expanduser() / ".cache")
    return Path(base) / "pyafx"


def _package_writable(package_dir: Path) -> bool:
    # numba writes <module folder>/__pycache__; the package folder stands for all of them
    cache = package_dir / "__pycache__"
    target = cache if cache.exists() else package_dir
    return os.access(target, os.W_OK)


def choose_cache_dir(package_dir: Path = PACKAGE_DIR, *, environ: Mapping[str, str] = os.environ,
                     writable: Callable[[Path], bool] = _package_writable) -> Path | None:
    """The folder numba should cache in, or None to keep numba's default (``__pycache__``
    beside the modules, when it is writable and the user set nothing)."""
    if environ.get("NUMBA_CACHE_DIR"):
        return None
    if writable(package_dir):
        return None
    return user_cache_dir(environ) / "numba"


def configure() -> Path | None:
    """Set ``NUMBA_CACHE_DIR`` when the package folder is not writable; returns the
    folder set (None when numba's default stays)."""
    folder = choose_cache_dir(PACKAGE_DIR, writable=_package_writable)
    if folder is not None:
        try:
            folder.mkdir(parents=True, exist_ok=True)
        except OSError:
            return None        # no writable cache anywhere: numba then compiles in memory
        os.environ["NUMBA_CACHE_DIR"] = str(folder)
    return folder


# --------------------------------------------------------------- lazy kernels
def numba_loaded() -> bool:
    """Whether this process has imported numba already (its import and CPU target cost
    about a second: a small job that can be done in numpy should not pay them)."""
    import sys

    return "numba" in sys.modules


def _python_prange(*args):
    """``range`` until a kernel of the module is first called (then numba's prange)."""
    return range(*args)


#: Stand-in for ``numba.prange`` in kernel modules: ``from ..numba_cache import njit, prange``.
prange = _python_prange


class LazyKernel:
    """A numba kernel that imports numba and builds its dispatcher on first use.

    Importing numba and initialising its CPU target costs about half a second, which
    a command that never runs a kernel (``pyafx info``, ``validate``, ``convert``)
    should not pay for merely importing the module defining one (issue 25). On the
    first call — or the first look at a dispatcher attribute — every lazy kernel and
    the :data:`prange` stand-in in the defining module's namespace (and in the
    namespaces of kernels it refers to) are replaced by numba's own objects, so that
    numba sees real dispatchers when it types kernels calling each other.

    ``py_func`` is the plain Python function, as on a numba dispatcher.
    """

    def __init__(self, py_func, options: dict):
        self.py_func = py_func
        self.options = options
        self._dispatcher = None
        self.__doc__ = py_func.__doc__
        self.__name__ = py_func.__name__
        self.__qualname__ = py_func.__qualname__
        self.__module__ = py_func.__module__
        self.__wrapped__ = py_func

    @property
    def dispatcher(self):
        """numba's dispatcher for this kernel (numba is imported here, once)."""
        if self._dispatcher is None:
            import numba

            self._dispatcher = numba.njit(**self.options)(self.py_func)
            _materialise(self.py_func.__globals__, numba)
        return self._dispatcher

    def __call__(self, *args, **kwargs):
        return self.dispatcher(*args, **kwargs)

    def __getattr__(self, name: str):
        # only reached for attributes LazyKernel lacks: numba's (targetoptions, _cache ...)
        if name.startswith("__"):
            raise AttributeError(name)
        return getattr(self.dispatcher, name)

    def __repr__(self) -> str:
        state = "compiled on demand" if self._dispatcher is None else "dispatcher ready"
        return f"<lazy numba kernel {self.__module__}.{self.__qualname__} ({state})>"


def _materialise(namespace: dict, numba) -> None:
    """Replace lazy kernels and the prange stand-in in ``namespace`` by numba's objects."""
    for name, value in list(namespace.items()):
        if isinstance(value, LazyKernel):
            namespace[name] = value.dispatcher
        elif value is _python_prange:
            namespace[name] = numba.prange


def njit(*args, **options):
    """``numba.njit`` without importing numba until the kernel is first called.

    Use as ``@njit`` or ``@njit(cache=True, parallel=True, ...)`` (keyword options
    only: eager signatures would compile at import, which this exists to avoid).

    Examples
    --------
    >>> @njit(cache=False)
    ... def add(a, b):
    ...     return a + b
    >>> add.py_func(2, 3), add(2, 3)
    (5, 5)
    """
    if args and callable(args[0]) and len(args) == 1 and not options:
        return LazyKernel(args[0], {})
    if args:
        raise TypeError("pyafx's lazy njit takes keyword options only")
    return lambda fn: LazyKernel(fn, options)


@contextmanager
def parallel_chunks(size: int):
    """Parallel loops started inside hand out ``size`` iterations at a time, to whichever
    thread is free (numba's default gives each thread one fixed share up front).

    On a shared machine a thread that loses its core holds up a fixed-share loop until
    it gets one back; with chunks the other threads take over its work (issue 25: the
    fused fragment shader at load 6: 322 → 235 ms a frame in one run, 268 → 258 in
    another, for the same CPU time; the rasteriser's loops gained nothing and keep the default).
    numba is imported here, so use it only around kernel calls.

    Examples
    --------
    >>> with parallel_chunks(4096):
    ...     pass
    """
    import numba

    old = numba.set_parallel_chunksize(int(size))
    try:
        yield
    finally:
        numba.set_parallel_chunksize(old)


# ------------------------------------------------- parallel ranges, no parfor
_POOL = None
_POOL_SIZE = 0
_POOL_PID = 0
_POOL_LOCK = threading.Lock()


def _pool(workers: int):
    """The worker threads (at least ``workers``), made anew in a forked child: its
    parent's threads do not exist there, and a pool that believes it has them would
    never run a task."""
    global _POOL, _POOL_SIZE, _POOL_PID
    with _POOL_LOCK:
        if _POOL is None or _POOL_SIZE < workers or _POOL_PID != os.getpid():
            from concurrent.futures import ThreadPoolExecutor

            if _POOL is not None and _POOL_PID == os.getpid():
                _POOL.shutdown(wait=False)
            _POOL = ThreadPoolExecutor(max_workers=workers, thread_name_prefix="pyafx-kernel")
            _POOL_SIZE = workers
            _POOL_PID = os.getpid()
        return _POOL


def run_ranges(kernel, n: int, *args, per_thread: int = 4) -> None:
    """Call ``kernel(lo, hi, *args)`` over contiguous chunks of ``range(n)``, on
    numba's number of threads (``numba.get_num_threads()``).

    The parallel loop without a parfor: ``kernel`` is a serial ``njit(nogil=True)``
    function that does items ``lo..hi-1`` and writes only their outputs, and Python
    threads run its chunks (``per_thread`` chunks a thread, handed to whichever
    thread is free; the calling thread is one of them). numba's ``prange`` types and lowers a loop body twice and runs
    its parfor passes over it: each parallel kernel cost 1–2 s of the first run's
    compile even with a body that only called a serial function (issue 25,
    docs/speed.md). The chunks are fixed by ``n`` and the thread count, and each
    writes its own outputs, so the result does not depend on the schedule.
    numba is imported here, so use it only around kernel calls.

    Examples
    --------
    >>> import numpy as np
    >>> @njit(cache=False, nogil=True)
    ... def square(lo, hi, a):
    ...     for i in range(lo, hi):
    ...         a[i] = i * i
    >>> a = np.zeros(10, np.int64)
    >>> run_ranges(square, len(a), a)
    >>> a.tolist()
    [0, 1, 4, 9, 16, 25, 36, 49, 64, 81]
    """
    import numba

    threads = max(1, numba.get_num_threads())
    n_ch = 1 if threads == 1 else max(1, min(int(n), threads * per_thread))
    bounds = [(c * n // n_ch, (c + 1) * n // n_ch) for c in range(n_ch)]
    if threads == 1 or n_ch == 1:
        for lo, hi in bounds:
            kernel(lo, hi, *args)
        return
    pool = _pool(threads - 1)
    chunks = iter(bounds)                # next() on it is atomic under the GIL

    def work():
        for lo, hi in chunks:
            kernel(lo, hi, *args)
    futures = [pool.submit(work) for _ in range(min(threads, n_ch) - 1)]
    work()                               # the calling thread is one of the threads
    for f in futures:
        f.result()                       # re-raises a kernel's exception here
