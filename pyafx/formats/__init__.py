"""File formats: text scene encodings (BT, VRML97, X3D classic), images, and more.

:func:`load`/:func:`loads`/:func:`dump`/:func:`dumps` pick the codec from the
file extension or the ``format`` argument.
"""

from __future__ import annotations

from pathlib import Path

from ..errors import FormatError, PyafxError
from ..io import atomic_write, read_bytes
from ..scene.scene import Scene

#: Extension → text dialect.
TEXT_FORMATS = {".bt": "bt", ".wrl": "vrml", ".vrml": "vrml", ".x3dv": "x3d"}


def format_from_path(path: Path | str) -> str:
    """The format name for a file name (``'bt' 'vrml' 'x3d'`` …)."""
    ext = Path(path).suffix.lower()
    if ext in TEXT_FORMATS:
        return TEXT_FORMATS[ext]
    from . import registry

    _register_codecs()
    if ext in registry.EXTRA_FORMATS:
        return registry.EXTRA_FORMATS[ext][0]
    known = sorted(set(TEXT_FORMATS) | set(registry.EXTRA_FORMATS))
    raise FormatError(f"{path}: unknown file type {ext or '(no extension)'!r} (known: {', '.join(known)})")


def _register_codecs() -> None:
    """Import the codecs that register extra extensions (.gltf/.glb, .ply)."""
    from . import bifs, gltf, ply  # noqa: F401  (registration on import)


def loads(text: str, format: str | None = None, *, filename: str | None = None,
          allow_outside: bool = False, **options) -> Scene:
    """Parse scene text.

    Parameters
    ----------
    text : str
    format : {'bt', 'vrml', 'x3d'}, optional
        Detected from the header (``#VRML V2.0 utf8``, ``#X3D V3.x utf8``; else BT).
    filename : str, optional
        For error messages and for resolving relative URLs.

    Examples
    --------
    >>> s = loads('#VRML V2.0 utf8\\nShape { geometry Box { size 1 2 3 } }')
    >>> s.roots[0].geometry.size.tolist()
    [1.0, 2.0, 3.0]
    """
    from .vrml import parse

    base = Path(filename).parent if filename else None
    return parse(text, filename, format, base_dir=base, allow_outside=allow_outside, **options)


def load(path: Path | str, format: str | None = None, *, allow_outside: bool = False, **options) -> Scene:
    """Read a scene file (``.bt .wrl .x3dv``, and what other codecs register)."""
    path = Path(path)
    fmt = format or format_from_path(path)
    if fmt not in ("bt", "vrml", "x3d"):
        from . import registry

        _register_codecs()
        return registry.load_extra(path, fmt, allow_outside=allow_outside, **options)
    data = read_bytes(path)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        text = data.decode("latin-1")  # VRML97 files from old tools are often Latin-1
    scene = loads(text, fmt, filename=str(path), allow_outside=allow_outside, **options)
    scene.path = path
    return scene


def dumps(scene: Scene, format: str | None = None) -> str:
    """Scene → text in ``format`` (default: the format it was read from)."""
    from .vrml_write import dumps as _dumps

    return _dumps(scene, format)


def dump(scene: Scene, path: Path | str, format: str | None = None, *,
         allow_outside: bool = False) -> None:
    """Write a scene to ``path`` atomically (temporary file, then rename).

    ``allow_outside`` matters only to writers that read the scene's files (``.ply``
    decodes the DIBR images).
    """
    path = Path(path)
    fmt = format or format_from_path(path)
    if fmt not in ("bt", "vrml", "x3d"):
        from . import registry

        _register_codecs()
        registry.dump_extra(scene, path, fmt, allow_outside=allow_outside)
        return
    text = dumps(scene, fmt)
    with atomic_write(path) as f:
        f.write(text)
