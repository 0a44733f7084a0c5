"""Deprecated: renamed :mod:`pyafx.formats.vrml_lexer` (kept for one release)."""

import warnings

from pyafx.formats.vrml_lexer import *  # noqa: F401,F403
from pyafx.formats.vrml_lexer import EOF, IDENT, NUMBER, PUNCT, STRING, Lexer  # noqa: F401

warnings.warn("pyafx.formats.vrml_lexer was renamed pyafx.formats.vrml_lexer", DeprecationWarning, stacklevel=2)
