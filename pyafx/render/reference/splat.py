"""Deprecated home of :mod:`pyafx.reference.splat` (every twin now lives in
``pyafx/reference/``); old names resolve on first use, with a ``DeprecationWarning``."""

from __future__ import annotations


def __getattr__(name: str):
    from pyafx.deprecation import warn
    from pyafx.reference import splat as twin

    if name.startswith("__") or not hasattr(twin, name):
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    warn(f"pyafx.reference.splat is deprecated; use pyafx.reference.splat")
    return getattr(twin, name)
