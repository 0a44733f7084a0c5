"""Deprecated: moved to :mod:`pyafx.cli.commands.summary` (kept for one release)."""

import warnings

from pyafx.cli.commands.summary import *  # noqa: F401,F403
from pyafx.cli.commands.summary import summarize  # noqa: F401

warnings.warn("pyafx.cli.commands.summary moved to pyafx.cli.commands.summary", DeprecationWarning, stacklevel=2)
