"""The one table of scene codecs: extension → format name, reader and writer module.

Every codec module honours one contract, like :mod:`json` and :mod:`tomllib`:
a reader module has ``load(path, *, format=None, allow_outside=False, **options)``
and ``loads(data, *, format=None, filename=None, allow_outside=False, **options)``
returning a :class:`~pyafx.scene.scene.Scene`; a writer module has
``dump(scene, path, *, format=None, allow_outside=False)`` and
``dumps(scene, *, format=None)``. A direction a format lacks is ``None`` here.
Modules are imported only when used; importing one registers nothing.

Examples
--------
>>> codec_for_path("a.x3dv").name, codec_for_path("a.x3d").name, codec_for_path("b.glb").writer
('x3dv', 'x3d', 'gltf_write')
>>> [c.name for c in CODECS if c.reader is None]
['ply']
>>> codec_for_path("scene.mp4").reader
'bifs'
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

from pyafx.base.errors import FormatError

__all__ = ["Codec", "CODECS", "codec", "codec_for_path", "reader", "writer", "extensions"]


@dataclass(frozen=True)
class Codec:
    """One scene format: its name, file extensions and the modules (under
    ``pyafx.formats``) that read and write it (None: that direction does not exist)."""

    name: str
    extensions: tuple[str, ...]
    reader: str | None
    writer: str | None
    text: bool = False      #: a text format (``pyafx.loads`` / ``pyafx.dumps`` give str)


#: Every scene format pyafx reads or writes, named as its file extension (X3D's own
#: convention: ``x3d`` is the XML encoding, ``x3dv`` the classic one; ``wrl`` is VRML97).
#: The first extension is the canonical one.
CODECS: tuple[Codec, ...] = (
    Codec("bt", (".bt",), "vrml", "vrml_write", text=True),
    Codec("xmt", (".xmt",), "xmt", "xmt", text=True),
    Codec("wrl", (".wrl", ".vrml"), "vrml", "vrml_write", text=True),
    Codec("x3dv", (".x3dv",), "vrml", "vrml_write", text=True),
    Codec("x3d", (".x3d",), "x3d_xml", "x3d_xml", text=True),
    Codec("gltf", (".gltf",), "gltf_read", "gltf_write"),
    Codec("glb", (".glb",), "gltf_read", "gltf_write"),
    Codec("ply", (".ply",), None, "ply"),
    Codec("mp4", (".mp4",), "bifs", "bifs_write"),
)

_BY_NAME = {c.name: c for c in CODECS}
_BY_EXT = {e: c for c in CODECS for e in c.extensions}


def extensions() -> list[str]:
    """Every known extension, sorted."""
    return sorted(_BY_EXT)


#: Other extensions accepted as format names where no codec has that name (``vrml``).
_BY_ALIAS = {e.lstrip("."): c for e, c in _BY_EXT.items() if e.lstrip(".") not in _BY_NAME}


def codec(name: str) -> Codec:
    """The codec called ``name`` (``'bt'``, ``'x3dv'``, ``'gltf'`` …), or named by another
    of its extensions (``'vrml'``).

    Examples
    --------
    >>> codec("x3dv").name, codec("wrl").name, codec(".vrml").name, codec("x3d").reader
    ('x3dv', 'wrl', 'wrl', 'x3d_xml')
    """
    key = str(name).lower().lstrip(".")
    try:
        return _BY_NAME.get(key) or _BY_ALIAS[key]
    except KeyError:
        raise FormatError(f"unknown format {name!r} (known: {', '.join(_BY_NAME)}; or an extension: "
                          f"{', '.join(sorted(_BY_ALIAS))})") from None


def codec_for_path(path: Path | str) -> Codec:
    """The codec for a file name, from its extension (case-insensitive; ``.wrl.gz``,
    ``.wrz``, ``.x3dv.gz`` name gzip-compressed text scenes)."""
    from pyafx.formats.scene_text import plain_suffix

    ext = plain_suffix(path)
    try:
        return _BY_EXT[ext]
    except KeyError:
        raise FormatError(f"{path}: unknown file type {ext or '(no extension)'!r} "
                          f"(known: {', '.join(extensions())})") from None


def _module(name: str) -> ModuleType:
    return importlib.import_module(f"{__package__}.{name}")


def reader(name: str, path: Path | str | None = None) -> ModuleType:
    """The module that reads format ``name`` (FormatError if pyafx only writes it)."""
    c = codec(name)
    if c.reader is None:
        raise FormatError(f"{path or name}: pyafx can write {name} files but not read them")
    return _module(c.reader)


def writer(name: str, path: Path | str | None = None) -> ModuleType:
    """The module that writes format ``name`` (FormatError if pyafx only reads it)."""
    c = codec(name)
    if c.writer is None:
        raise FormatError(f"{path or name}: pyafx can read {name} files but not write them")
    return _module(c.writer)
