"""Deprecated: moved to :mod:`pyafx.shapes.tessellate` (kept for one release)."""

import warnings

from ..shapes.tessellate import *  # noqa: F401,F403
from ..shapes.tessellate import __all__  # noqa: F401
from ..drawables import LineSet, PointCloud  # noqa: F401

warnings.warn("pyafx.render.tessellate moved to pyafx.shapes.tessellate", DeprecationWarning, stacklevel=2)
