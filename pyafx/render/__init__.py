"""The renderer: cameras, framebuffer, triangle rasteriser, EWA splatting, shading.

Drawing only: drawables in, pixels out (:func:`pyafx.render.frame.draw_frame`);
nothing here reads a node. ``pyafx.render`` is both this package and a function:
``pyafx.render(scene, ...)`` calls :func:`pyafx.render_scene.render` (the scene-level
entry point, one layer up; the package module is callable), so the short spelling
works while ``pyafx.render.camera`` and friends stay importable.
"""

from __future__ import annotations

import sys
import types


class _CallableModule(types.ModuleType):
    def __call__(self, *args, **kwargs):
        from ..render_scene import render   # imported on call: nothing above render at import time

        return render(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
