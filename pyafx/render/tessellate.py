"""Deprecated: moved to :mod:`pyafx.shapes.tessellate` (kept for one release)."""

import warnings

from pyafx.shapes.tessellate import *  # noqa: F401,F403
from pyafx.shapes.tessellate import __all__  # noqa: F401
from pyafx.drawables import LineSet, PointCloud  # noqa: F401

warnings.warn("pyafx.shapes.tessellate moved to pyafx.shapes.tessellate", DeprecationWarning, stacklevel=2)
