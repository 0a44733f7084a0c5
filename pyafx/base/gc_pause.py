"""The cyclic garbage collector held off while a reader builds a whole scene.

A reader that makes tens of thousands of long-lived objects (nodes, their value
dicts, arrays) triggers the collector's passes again and again, each walking the
growing heap: half the time of a 25k-node scene (BIFS decoder, BT reader). Nothing
built there is garbage, so the passes find nothing; the collector runs again
normally afterwards.
"""

from __future__ import annotations

import gc
from contextlib import contextmanager
from typing import Iterator


@contextmanager
def collector_paused() -> Iterator[None]:
    """Run the ``with`` body with :mod:`gc` disabled (restored after, also on error;
    left disabled if it already was).

    Examples
    --------
    >>> with collector_paused():
    ...     gc.isenabled()
    False
    >>> gc.isenabled()
    True
    """
    collecting = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if collecting:
            gc.enable()
