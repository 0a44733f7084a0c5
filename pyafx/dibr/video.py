"""Deprecated: moved to :mod:`pyafx.formats.video` (kept for one release)."""

import warnings

from ..formats.video import *  # noqa: F401,F403
from ..formats.video import movie_frame, movie_position_s, is_sequence_url  # noqa: F401

warnings.warn("pyafx.dibr.video moved to pyafx.formats.video", DeprecationWarning, stacklevel=2)
