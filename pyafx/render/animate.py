"""Deprecated home of :mod:`pyafx.animation` (``animate``, ``orbit_camera``,
``animation_length_s``): animating a scene reads nodes, which the renderer must not.

The old names work for a release, with a ``DeprecationWarning``, resolved on first use.
"""

from __future__ import annotations

from ..deprecation import warn

_MOVED = ("animate", "orbit_camera", "animation_length_s")


def __getattr__(name: str):
    if name not in _MOVED:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    warn(f"pyafx.render.animate.{name} is deprecated; use pyafx.animation.{name}")
    from .. import animation

    return getattr(animation, name)

