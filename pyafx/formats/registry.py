"""Codecs beyond the text scene formats register here (glTF, PLY, ...).

``EXTRA_FORMATS[ext] = (name, loader, dumper)``; loader(path, **options) -> Scene,
dumper(scene, path, *, allow_outside) -> None. Either may be None when only one direction exists.
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable

from ..errors import FormatError

EXTRA_FORMATS: dict[str, tuple[str, Callable | None, Callable | None]] = {}


def register(ext: str, name: str, loader: Callable | None, dumper: Callable | None) -> None:
    EXTRA_FORMATS[ext.lower()] = (name, loader, dumper)


def _entry(fmt: str):
    for ext, row in EXTRA_FORMATS.items():
        if row[0] == fmt:
            return row
    raise FormatError(f"unknown format {fmt!r}")


def load_extra(path: Path, fmt: str, **options):
    name, loader, _ = _entry(fmt)
    if loader is None:
        raise FormatError(f"{path}: pyafx can write {name} files but not read them")
    return loader(path, **options)


def dump_extra(scene, path: Path, fmt: str, *, allow_outside: bool = False, lossy: bool = False) -> None:
    name, _, dumper = _entry(fmt)
    if dumper is None:
        raise FormatError(f"{path}: pyafx can read {name} files but not write them")
    if fmt in ("xmt", "x3d-xml"):  # the XML encodings take the MPEG-4 export option
        dumper(scene, path, allow_outside=allow_outside, lossy=lossy)
    else:
        dumper(scene, path, allow_outside=allow_outside)
