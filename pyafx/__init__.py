"""pyafx — MPEG-4 AFX Amendment 1 (ISO/IEC 14496-16:2004/Amd 1): MorphShape, DIBR v2
(DepthImageV2, SimpleTextureV2, PointTextureV2) and MultiTexture.

Read, validate, evaluate, render and convert scenes that use these nodes::

    import pyafx
    scene = pyafx.load("scene.bt")
    pyafx.validate(scene)
    text = pyafx.dumps(scene, format="x3d")
"""

from __future__ import annotations

from pyafx.base import numba_cache as _numba_cache

_numba_cache.configure()    # before any module imports numba: it reads NUMBA_CACHE_DIR once

from pyafx.base.errors import PyafxError, ParseError, ValidationError, ValidationErrors
from pyafx.formats import dump, dumps, load, loads
from pyafx.scene import nodes as _nodes  # noqa: F401  (registers node tables)
from pyafx.scene.node import Node
from pyafx.scene.scene import Scene
from pyafx.scene.validate import validate, check
from pyafx import render  # a callable package: pyafx.render(scene, ...) -> (H, W, 4) image
from pyafx import view  # a callable package: pyafx.view(scene) opens the browser viewer

# a notebook shows a Scene as the live viewer, with a rendered PNG as fallback
Scene._repr_html_ = lambda self: view.repr_html(self)

#: Subpackages reachable as ``pyafx.NAME`` after a plain ``import pyafx``, imported on
#: first use so that ``import pyafx`` stays quick (``pyafx.make_dibr(...)`` just works).
_LAZY = ("dibr", "morph", "animation", "prepare", "geometry", "formats", "scene", "shapes")


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        return importlib.import_module(f".{name}", __name__)
    raise AttributeError(f"module 'pyafx' has no attribute {name!r}")


__version__ = "0.1.0"

__all__ = ["load", "loads", "dump", "dumps", "validate", "check", "render", "view", "Node", "Scene",
           "PyafxError", "ParseError", "ValidationError", "ValidationErrors", "__version__"]
