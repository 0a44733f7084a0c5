"""File formats: text scene encodings (BT, VRML97, X3D classic), images, and more.

:func:`load`/:func:`loads`/:func:`dump`/:func:`dumps` pick the codec from the
file extension or the ``format`` argument.
"""

from __future__ import annotations

from pathlib import Path

from pyafx.scene.scene import Scene
from pyafx.formats import registry

#: Extension → text dialect (the text rows of :data:`.registry.CODECS`).
TEXT_FORMATS = {e: c.name for c in registry.CODECS if c.text for e in c.extensions}


def format_from_path(path: Path | str) -> str:
    """The format name for a file name (``'bt' 'xmt' 'wrl' 'x3dv' 'x3d' 'gltf' 'glb' 'ply' 'mp4'``)."""
    return registry.codec_for_path(path).name


def loads(text: str, format: str | None = None, *, filename: str | None = None,
          allow_outside: bool = False, **options) -> Scene:
    """Parse scene text.

    Parameters
    ----------
    text : str
    format : str, optional
        A codec name, as the file extension (``'bt' 'wrl' 'x3dv'`` = X3D classic, ``'x3d'`` = X3D XML, ``'xmt'`` ...) or an
        extension (``'x3dv' 'wrl'``). Default: detected from the header
        (``#VRML V2.0 utf8``, ``#X3D V3.x utf8``; else BT).
    filename : str, optional
        For error messages and for resolving relative URLs.

    Examples
    --------
    >>> s = loads('#VRML V2.0 utf8\\nShape { geometry Box { size 1 2 3 } }')
    >>> s.roots[0].geometry.size.tolist()
    [1.0, 2.0, 3.0]
    """
    format = registry.codec(format).name if format else None     # another extension: 'vrml'
    module = registry.reader(format or "bt")
    return module.loads(text, format=format, filename=filename, allow_outside=allow_outside, **options)


def load(path: Path | str, format: str | None = None, *, allow_outside: bool = False, **options) -> Scene:
    """Read a scene file; the codec comes from ``format`` or the extension
    (:data:`.registry.CODECS`)."""
    fmt = registry.codec(format).name if format else format_from_path(path)
    return registry.reader(fmt, path).load(path, format=fmt, allow_outside=allow_outside, **options)


#: Formats written in MPEG-4 form (:mod:`.mpeg4_export`), which take ``lossy``.
MPEG4_FORMATS = ("bt", "xmt", "mp4")


def dumps(scene: Scene, format: str | None = None, *, lossy: bool = False, **options):
    """Scene → text (bytes for binary formats) in ``format`` (default: the format it was
    read from, else BT). ``'bt'``/``'xmt'`` refuse parts with no MPEG-4 form unless
    ``lossy`` (then they are dropped with warnings)."""
    fmt = registry.codec(format or scene.format or "bt").name
    extra = {"lossy": lossy} if fmt in MPEG4_FORMATS else {}
    return registry.writer(fmt).dumps(scene, format=fmt, **extra, **options)


def dump(scene: Scene, path: Path | str, format: str | None = None, *,
         allow_outside: bool = False, lossy: bool = False, **options) -> None:
    """Write a scene to ``path`` atomically (temporary file, then rename).

    ``allow_outside`` matters only to writers that read the scene's files (``.ply``
    decodes the DIBR images).
    """
    fmt = registry.codec(format).name if format else format_from_path(path)
    extra = {"lossy": lossy} if fmt in MPEG4_FORMATS else {}
    registry.writer(fmt, path).dump(scene, path, format=fmt, allow_outside=allow_outside, **extra, **options)
