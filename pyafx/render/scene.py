"""Deprecated home of the scene-level rendering names (they read nodes, and the
renderer must not): ``render``, ``save_png`` and ``RenderedImage`` live in
:mod:`pyafx.pipeline.render_scene`; ``choose_camera``, ``collect``, ``lights_for``,
``parse_camera``, ``framing_camera``, ``viewpoint_camera``, ``scene_bounds`` and
``Collected`` in :mod:`pyafx.pipeline.prepare`.

Each old name still works for a release, with a ``DeprecationWarning``; it is
resolved on first use, so importing this module imports nothing above the renderer.
"""

from __future__ import annotations

from pyafx.deprecation import warn

_MOVED = {**{n: "pyafx.pipeline.render_scene" for n in ("render", "save_png", "RenderedImage")},
          **{n: "pyafx.pipeline.prepare" for n in ("choose_camera", "collect", "Collected", "lights_for", "parse_camera",
                                          "framing_camera", "viewpoint_camera", "scene_bounds")}}


def __getattr__(name: str):
    home = _MOVED.get(name)
    if home is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    warn(f"pyafx.render.scene.{name} is deprecated; use {home}.{name}")
    if home == "pyafx.pipeline.render_scene":
        from pyafx.pipeline import render_scene as module
    else:
        from pyafx.pipeline import prepare as module
    return getattr(module, name)
