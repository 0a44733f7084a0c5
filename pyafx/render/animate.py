"""Deprecated home of :mod:`pyafx.pipeline.animation` (``animate``, ``orbit_camera``,
``animation_length_s``): animating a scene reads nodes, which the renderer must not.

The old names work for a release, with a ``DeprecationWarning``, resolved on first use.
"""

from __future__ import annotations

from pyafx.deprecation import warn

_MOVED = ("animate", "orbit_camera", "animation_length_s")


def __getattr__(name: str):
    if name not in _MOVED:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    warn(f"pyafx.pipeline.animation.{name} is deprecated; use pyafx.pipeline.animation.{name}")
    from pyafx.pipeline import animation

    return getattr(animation, name)

