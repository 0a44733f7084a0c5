"""Deprecated: moved to :mod:`pyafx.shapes.appearance` (kept for one release)."""

import warnings

from pyafx.shapes.appearance import *  # noqa: F401,F403
from pyafx.shapes.appearance import __all__  # noqa: F401

warnings.warn("pyafx.shapes.appearance moved to pyafx.shapes.appearance", DeprecationWarning, stacklevel=2)
