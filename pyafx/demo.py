"""Deprecated: moved to :mod:`pyafx.commands.demo` (kept for one release)."""

import warnings

from .commands.demo import *  # noqa: F401,F403
from .commands.demo import run_demo  # noqa: F401
from .examples import EXAMPLES_DIR  # noqa: F401
warnings.warn("pyafx.demo moved to pyafx.commands.demo", DeprecationWarning, stacklevel=2)
