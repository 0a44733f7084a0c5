"""Deprecated: moved to :mod:`pyafx.cli.commands.demo` (kept for one release)."""

import warnings

from pyafx.cli.commands.demo import *  # noqa: F401,F403
from pyafx.cli.commands.demo import run_demo  # noqa: F401
from pyafx.examples import EXAMPLES_DIR  # noqa: F401
warnings.warn("pyafx.cli.commands.demo moved to pyafx.cli.commands.demo", DeprecationWarning, stacklevel=2)
