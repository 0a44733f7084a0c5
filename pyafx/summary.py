"""Deprecated: moved to :mod:`pyafx.commands.summary` (kept for one release)."""

import warnings

from .commands.summary import *  # noqa: F401,F403
from .commands.summary import summarize  # noqa: F401

warnings.warn("pyafx.summary moved to pyafx.commands.summary", DeprecationWarning, stacklevel=2)
