"""Room on the interpreter's stack for readers and writers that recurse with the nesting
of a file (each level a few Python frames), within the limits they check themselves.

Examples
--------
>>> import sys
>>> before = sys.getrecursionlimit()
>>> with recursion_room(before + 1000):
...     sys.getrecursionlimit() == before + 1000
True
>>> sys.getrecursionlimit() == before
True
"""

from __future__ import annotations

import sys
from contextlib import contextmanager


@contextmanager
def recursion_room(limit: int):
    """Raise the recursion limit to ``limit`` (never lower it) for the ``with`` block."""
    old = sys.getrecursionlimit()
    if old < limit:
        sys.setrecursionlimit(limit)
    try:
        yield
    finally:
        sys.setrecursionlimit(old)
