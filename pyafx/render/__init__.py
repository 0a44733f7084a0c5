"""The renderer: cameras, framebuffer, triangle rasteriser, EWA splatting, shading.

``pyafx.render`` is both this package and a function: ``pyafx.render(scene, ...)``
calls :func:`pyafx.render.scene.render` (the package module is callable), so the
short spelling works while ``pyafx.render.camera`` and friends stay importable.
"""

from __future__ import annotations

import sys
import types


class _CallableModule(types.ModuleType):
    def __call__(self, *args, **kwargs):
        from .scene import render

        return render(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
