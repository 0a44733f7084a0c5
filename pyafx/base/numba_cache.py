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
from pathlib import Path
from typing import Callable, Mapping

__all__ = ["configure", "choose_cache_dir", "user_cache_dir"]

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
