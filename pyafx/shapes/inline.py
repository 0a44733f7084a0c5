"""Deprecated home of :mod:`pyafx.inline` (it reads scene files with the codecs,
which sit above the node adapters); the old names resolve on first use, with a warning."""

from __future__ import annotations


def __getattr__(name: str):
    from .. import inline
    from ..deprecation import warn

    if name.startswith("__") or not hasattr(inline, name):
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    warn(f"pyafx.shapes.inline is deprecated; use pyafx.inline")
    return getattr(inline, name)
