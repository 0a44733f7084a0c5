"""Image files for textures and depth maps: URL resolution (with the security rules) and decoding.

Images are returned at their full bit depth — ``uint8`` or ``uint16`` — because
the DIBR depth quantisation (``d_max``) depends on it, and in **VRML order**:
array row 0 is the *bottom* row of the picture (texture coordinate t = 0), like
an SFImage. :func:`to_file_order` flips back.

Security: by default a scene may read only files inside its own directory tree.
Absolute paths, ``..`` that escapes the tree, symlinks leading out of it and
network URLs are refused with an :class:`~pyafx.base.errors.AccessError` that says
why; ``allow_outside=True`` lifts the directory rule (never the network rule).
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from urllib.parse import unquote, urlparse

import numpy as np

from pyafx.base.errors import AccessError, FormatError, ResourceError

#: Refuse images with more pixels than this unless the caller allows more.
DEFAULT_MAX_PIXELS = 16384 * 16384
_SCHEME = re.compile(r"^[A-Za-z][A-Za-z0-9+.\-]*:")


def _outside_hint(target: Path, base: Path) -> str:
    """How to let the scene read ``target``: the smallest ``--root`` that holds both."""
    try:
        common = Path(os.path.commonpath([str(base), str(target)]))
    except ValueError:            # different drives
        common = None
    root = (f"--root {common} (allow_outside={str(common)!r}) would allow it, "
            if common is not None and common != Path(common.anchor) else "")
    return f"{root}--allow-outside (allow_outside=True) allows any folder"


def _shown(url: str, limit: int = 120) -> str:
    """A URL as an error message quotes it: a data: URI or a fuzzed name can be megabytes."""
    return repr(url) if len(url) <= limit else repr(url[:limit]) + f"... ({len(url)} characters)"


def resolve_url(url: str, base_dir: Path | str, *, allow_outside: bool | Path | str = False) -> Path:
    """The local path a scene URL names, after the security checks.

    Parameters
    ----------
    url : str
        As written in the scene (``"tex.png"``, ``"data/a.jpg"``, ``"file:a.png"``).
    base_dir : Path
        The scene file's folder.
    allow_outside : bool or Path
        False: only files inside ``base_dir``'s tree; a folder (``--root DIR``): only
        files inside that folder's tree; True: any local file (absolute paths, ``..``).

    Examples
    --------
    >>> resolve_url("tex/a.png", "/scenes/x").as_posix()
    '/scenes/x/tex/a.png'
    >>> resolve_url("../secret.png", "/scenes/x")
    Traceback (most recent call last):
    ...
    pyafx.base.errors.AccessError: URL '../secret.png' points outside the scene's folder /scenes/x; --root /scenes (allow_outside='/scenes') would allow it, --allow-outside (allow_outside=True) allows any folder
    >>> resolve_url("../tex/a.png", "/scenes/x", allow_outside="/scenes").as_posix()
    '/scenes/tex/a.png'
    """
    base = Path(base_dir).resolve()
    if allow_outside is True:
        tree = None
    elif allow_outside is False or allow_outside is None:
        tree = base
    else:
        tree = Path(os.path.realpath(allow_outside))
    raw = url.strip()
    if "\0" in raw:
        raise AccessError(f"URL {_shown(url)} holds a NUL character, which no file name can")
    if _SCHEME.match(raw) and not re.match(r"^[A-Za-z]:[\\/]", raw):
        parsed = urlparse(raw)
        if parsed.scheme.lower() == "od":
            # an MPEG-4 object descriptor, no network: scene_at replaces it with the file
            # the scene's OD commands name (pyafx.scene.od); one left here names none
            raise AccessError(f"URL {_shown(url)} names an MPEG-4 object descriptor that the scene "
                              f"gives no file (no OD command with a muxInfo fileName for it)")
        if parsed.scheme.lower() != "file":
            raise AccessError(f"URL {_shown(url)} uses the {parsed.scheme!r} scheme; scenes may not "
                              f"access the network (only local files)")
        if parsed.netloc.lower() not in ("", "localhost"):
            raise AccessError(f"URL {_shown(url)} names the host {parsed.netloc!r}; scenes may not "
                              f"access the network (only local files)")
        raw = unquote(parsed.path)
    if not raw:
        raise AccessError(f"empty URL {_shown(url)}")
    p = Path(raw)
    target = (base / p) if not p.is_absolute() else p
    if any(len(os.fsencode(part)) > 255 for part in p.parts) or len(os.fsencode(str(target))) > 4095:
        raise AccessError(f"URL {_shown(url)} cannot name a file (a name over 255 bytes or a path over 4095)")
    real = Path(os.path.realpath(target))
    if tree is not None:
        try:
            real.relative_to(tree)
        except ValueError:
            where = f"the scene's folder {base}" if tree == base else f"the allowed tree {tree}"
            what = "is an absolute path outside" if p.is_absolute() else "points outside"
            raise AccessError(f"URL {_shown(url)} {what} {where}; {_outside_hint(real, tree)}") from None
    return real


def first_existing(urls: list[str], base_dir: Path | str, *, allow_outside: bool = False) -> Path:
    """The first URL of an MFString that names an existing file (VRML: use the first that works)."""
    problems = []
    for url in urls:
        try:
            p = resolve_url(url, base_dir, allow_outside=allow_outside)
        except AccessError as e:
            problems.append(e.message)
            continue
        try:
            if p.is_file():
                return p
        except OSError as e:                  # a folder without permission, and the like
            problems.append(f"{_shown(url)}: {e.strerror}")
            continue
        problems.append(f"{_shown(url)}: no such file in {base_dir}")
    if not urls:
        raise FormatError("the url field is empty")
    raise FormatError("cannot load any URL: " + "; ".join(problems))


def read_image_size(path: Path | str) -> tuple[int, int]:
    """``(width, height)`` from the file header, without decoding pixels."""
    try:
        with _open_image(path) as im:
            return im.size
    except Exception as e:  # Pillow raises many types
        raise FormatError(f"{path}: not a readable image ({e})") from None


def _open_image(path):
    """``PIL.Image.open`` without Pillow's own decompression-bomb limit: pyafx checks the
    header's size against its ``max_pixels`` and the memory budget before decoding, with
    a message naming its options (Pillow's warning and error would name neither)."""
    import warnings

    from PIL import Image

    saved = Image.MAX_IMAGE_PIXELS
    Image.MAX_IMAGE_PIXELS = None       # restored at once: the header is all open() reads
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            return Image.open(path)
    finally:
        Image.MAX_IMAGE_PIXELS = saved


def load_image(path: Path | str, *, max_pixels: int = DEFAULT_MAX_PIXELS) -> np.ndarray:
    """Decode a PNG/JPEG (or any Pillow format) at full bit depth, VRML order.

    Returns
    -------
    (H, W, C) uint8 or uint16
        C is 1 (grey), 2 (grey + alpha), 3 (RGB) or 4 (RGBA). Row 0 is the
        bottom of the picture.

    Raises
    ------
    ResourceError
        The header claims more than ``max_pixels`` (checked before decoding).
    FormatError
        The file is not a readable image.

    Examples
    --------
    >>> import numpy as np, tempfile, os
    >>> from PIL import Image
    >>> d = tempfile.mkdtemp(); f = os.path.join(d, "g.png")
    >>> Image.fromarray(np.array([[0, 65535]], np.uint16)).save(f)
    >>> a = load_image(f); a.dtype, a.shape, int(a[0, 1, 0])
    (dtype('uint16'), (1, 2, 1), 65535)
    """
    path = Path(path)
    return _read(path, path, str(path), max_pixels)


def _read(source, path: Path, where: str, max_pixels: int) -> np.ndarray:
    """Open ``source`` (a path or a file object), check its size before decoding, and
    decode it in VRML order; errors start with ``where``."""
    try:
        im = _open_image(source)
    except Exception as e:
        raise FormatError(f"{where}: not a readable image ({e})") from None
    with im:
        w, h = im.size
        if w * h > max_pixels:
            raise ResourceError(f"{where}: image claims {w}x{h} = {w * h} pixels, over the limit "
                                f"of {max_pixels}")
        try:
            arr = _decode(im, path)
        except (OSError, ValueError, SyntaxError) as e:
            raise FormatError(f"{where}: cannot decode image ({e})") from None
    return np.ascontiguousarray(arr[::-1])


def decode_image_bytes(data: bytes, *, max_pixels: int = DEFAULT_MAX_PIXELS,
                       name: str = "<embedded image>") -> np.ndarray:
    """Decode an image held in memory (a glTF buffer view, a ``data:`` URI), VRML order.

    The same limits and result as :func:`load_image` (8-bit: 16-bit PNGs in memory
    are reduced by Pillow).

    Examples
    --------
    >>> import io, numpy as np
    >>> from PIL import Image
    >>> buf = io.BytesIO(); Image.fromarray(np.array([[0, 255]], np.uint8)).save(buf, "PNG")
    >>> decode_image_bytes(buf.getvalue())[:, :, 0].tolist()
    [[0, 255]]
    """
    import io

    return _read(io.BytesIO(data), Path(name), name, max_pixels)


def _decode(im, path: Path) -> np.ndarray:
    mode = im.mode
    if mode in ("I;16", "I;16B", "I;16L", "I;16N"):
        return np.asarray(im, dtype=np.uint16)[:, :, None].copy()
    if mode == "I":
        a = np.asarray(im)
        if a.max(initial=0) > 65535 or a.min(initial=0) < 0:
            raise ValueError("32-bit integer images are not supported")
        return a.astype(np.uint16)[:, :, None]
    if mode == "F":
        raise ValueError("floating-point images are not supported")
    if mode == "L":
        return np.asarray(im)[:, :, None].copy()
    if mode == "LA":
        return np.asarray(im).copy()
    if mode == "RGB":
        if _png_bit_depth(path) == 16:
            return _png16(path)
        return np.asarray(im).copy()
    if mode == "RGBA":
        if _png_bit_depth(path) == 16:
            return _png16(path)
        return np.asarray(im).copy()
    if mode == "1":
        return (np.asarray(im, dtype=np.uint8) * 255)[:, :, None]
    if mode == "P":
        conv = im.convert("RGBA" if "transparency" in im.info else "RGB")
        return np.asarray(conv).copy()
    return np.asarray(im.convert("RGBA" if "A" in mode else "RGB")).copy()


def _png_bit_depth(path: Path) -> int | None:
    try:
        with open(path, "rb") as f:
            head = f.read(26)
    except OSError:
        return None
    if head[:8] != b"\x89PNG\r\n\x1a\n" or head[12:16] != b"IHDR":
        return None
    return head[24]


def _png16(path: Path) -> np.ndarray:
    """16-bit RGB/RGBA PNG (Pillow reduces these to 8 bits): decode with zlib + numpy."""
    from pyafx.media.png import read_png16

    return read_png16(path)


def to_file_order(img: np.ndarray) -> np.ndarray:
    """Flip a VRML-order image (row 0 = bottom) to file order (row 0 = top), or back."""
    return np.ascontiguousarray(img[::-1])


def save_image(path: Path | str, img: np.ndarray, *, vrml_order: bool = True,
               compress_level: int = 6) -> None:
    """Write an image atomically (temporary file, then rename).

    Parameters
    ----------
    img : (H, W) or (H, W, C) uint8 / uint16 / float in [0, 1]
    vrml_order : bool
        True when row 0 of ``img`` is the bottom of the picture.
    compress_level : int
        zlib level of 8-bit and 16-bit grey PNGs (Pillow's ``compress_level``, 0..9).
    """
    from PIL import Image

    from pyafx.base.io import atomic_write

    a = np.asarray(img)
    if a.dtype.kind == "f":
        a = (np.clip(a, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)
    if vrml_order:
        a = a[::-1]
    if a.ndim == 3 and a.shape[2] == 1:
        a = a[:, :, 0]
    path = Path(path)
    fmt = {".jpg": "JPEG", ".jpeg": "JPEG"}.get(path.suffix.lower(), "PNG")
    if a.dtype == np.uint16:
        if a.ndim == 2:
            im = Image.fromarray(np.ascontiguousarray(a))
        else:
            from pyafx.media.png import write_png16

            with atomic_write(path, "wb") as f:
                f.write(write_png16(np.ascontiguousarray(a)))
            return
    else:
        im = Image.fromarray(np.ascontiguousarray(a.astype(np.uint8)))
    with atomic_write(path, "wb") as f:
        im.save(f, format=fmt, **({"compress_level": int(compress_level)} if fmt == "PNG" else {}))
