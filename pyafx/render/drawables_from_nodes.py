"""Deprecated: moved to :mod:`pyafx.shapes.drawables_from_nodes` (kept for one release)."""

import warnings

from pyafx.shapes.drawables_from_nodes import *  # noqa: F401,F403
from pyafx.shapes.drawables_from_nodes import __all__  # noqa: F401

warnings.warn("pyafx.shapes.drawables_from_nodes moved to pyafx.shapes.drawables_from_nodes", DeprecationWarning, stacklevel=2)
