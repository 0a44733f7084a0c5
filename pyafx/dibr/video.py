"""Deprecated: moved to :mod:`pyafx.media.video` (kept for one release)."""

import warnings

from pyafx.media.video import *  # noqa: F401,F403
from pyafx.media.video import movie_frame, movie_position_s, is_sequence_url  # noqa: F401

warnings.warn("pyafx.media.video moved to pyafx.media.video", DeprecationWarning, stacklevel=2)
