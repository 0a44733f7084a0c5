"""Deprecated home of :mod:`pyafx.pipeline.inline` (it reads scene files with the codecs,
which sit above the node adapters); the old names resolve on first use, with a warning."""

from __future__ import annotations


def __getattr__(name: str):
    from pyafx.pipeline import inline
    from pyafx.deprecation import warn

    if name.startswith("__") or not hasattr(inline, name):
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    warn(f"pyafx.pipeline.inline is deprecated; use pyafx.pipeline.inline")
    return getattr(inline, name)
