"""Scene file bytes → text: gzip (``.wrl.gz``, ``.wrz``, or gzip under any name), byte
order marks (UTF-8, UTF-16 LE/BE), then UTF-8 with a Latin-1 fallback.
"""

from __future__ import annotations

import codecs
import zlib
from pathlib import Path

from pyafx.base.errors import FormatError

#: Largest decompressed size accepted from a gzip scene file.
MAX_GUNZIP_BYTES = 1 << 30
#: Compressed-name endings → the extension of the text inside.
GZIP_SUFFIXES = {".wrl.gz": ".wrl", ".wrz": ".wrl", ".x3dv.gz": ".x3dv", ".x3dvz": ".x3dv",
                 ".bt.gz": ".bt", ".vrml.gz": ".vrml"}


def plain_suffix(path: Path | str) -> str:
    """The extension of the text format, looking through gzip names (``a.wrl.gz`` → ``.wrl``).

    Examples
    --------
    >>> plain_suffix("tree.wrl.gz"), plain_suffix("x.WRZ"), plain_suffix("a.bt")
    ('.wrl', '.wrl', '.bt')
    """
    name = Path(path).name.lower()
    for end, ext in GZIP_SUFFIXES.items():
        if name.endswith(end):
            return ext
    return Path(name).suffix


def gunzip(data: bytes, where: str = "") -> bytes:
    """Decompress gzip data, refusing more than :data:`MAX_GUNZIP_BYTES` of output."""
    d = zlib.decompressobj(16 + zlib.MAX_WBITS)
    try:
        out = d.decompress(data, MAX_GUNZIP_BYTES)
    except zlib.error as e:
        raise FormatError(f"{where}: broken gzip data ({e})") from None
    if d.unconsumed_tail:
        raise FormatError(f"{where}: gzip data expands to more than {MAX_GUNZIP_BYTES} bytes")
    if not d.eof:
        raise FormatError(f"{where}: gzip data ends early (truncated file)")
    return out


def decode_scene_bytes(data: bytes, where: str = "") -> str:
    """The text of a scene file's bytes.

    Examples
    --------
    >>> import gzip
    >>> decode_scene_bytes(gzip.compress("#VRML V2.0 utf8\\n".encode()))
    '#VRML V2.0 utf8\\n'
    >>> decode_scene_bytes(codecs.BOM_UTF16_LE + "Group {}".encode("utf-16-le"))
    'Group {}'
    """
    if data[:2] == b"\x1f\x8b":
        data = gunzip(data, where)
    for bom, enc in ((codecs.BOM_UTF8, "utf-8"), (codecs.BOM_UTF16_LE, "utf-16-le"),
                     (codecs.BOM_UTF16_BE, "utf-16-be")):
        if data.startswith(bom):
            try:
                return data[len(bom):].decode(enc)
            except UnicodeDecodeError as e:
                raise FormatError(f"{where}: not valid {enc.upper()} after its byte order mark ({e})") from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        return data.decode("latin-1")  # VRML97 files from old tools are often Latin-1
