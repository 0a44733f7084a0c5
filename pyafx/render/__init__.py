"""The renderer: cameras, framebuffer, triangle rasteriser, EWA splatting, shading.

Drawing only: drawables in, pixels out (:func:`pyafx.draw.frame.draw_frame`);
nothing here reads a node. ``pyafx.render`` is both this package and a function:
``pyafx.render(scene, ...)`` calls :func:`pyafx.pipeline.render_scene.render` (the scene-level
entry point, one layer up; the package module is callable), so the short spelling
works while ``pyafx.draw.camera`` and friends stay importable.
``help(pyafx.render)`` and ``inspect.signature(pyafx.render)`` show the function's.
"""

from __future__ import annotations

import sys
import types

_PACKAGE_DOC = __doc__


class _CallableModule(types.ModuleType):
    def __call__(self, *args, **kwargs):
        from pyafx.pipeline.render_scene import render   # imported on call: nothing above render at import time

        return render(*args, **kwargs)

    # Read lazily (importing .scene is not free): what help(), IPython's ``?`` and
    # inspect.signature() show for ``pyafx.render`` is the function's, then the package's.
    @property
    def __signature__(self):
        import inspect

        from pyafx.pipeline.render_scene import render

        return inspect.signature(render)

    @property
    def __doc__(self):
        import inspect

        from pyafx.pipeline.render_scene import render

        return (f"pyafx.render{inspect.signature(render)}\n\n{inspect.getdoc(render)}\n\n"
                f"Package\n-------\n{_PACKAGE_DOC}")


sys.modules[__name__].__class__ = _CallableModule
