"""Texture nodes → pixel arrays: still images (:mod:`.images`) and movies (:mod:`.video`).

The one place that joins the two, so neither imports the other.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pyafx.base.errors import FormatError
from pyafx.media.images import DEFAULT_MAX_PIXELS, first_existing, load_image
from pyafx.media.video import movie_frame

__all__ = ["texture_node_pixels", "texture_problem"]


def texture_node_pixels(node, base_dir: Path | str, *, time_s: float = 0.0, grey: bool = False,
                        allow_outside: bool = False, max_pixels: int = DEFAULT_MAX_PIXELS,
                        cache: dict | None = None) -> np.ndarray:
    """The pixels of an ImageTexture, PixelTexture or MovieTexture node (frame at ``time_s``).

    The one place that turns texture nodes into arrays, for the mesh renderer and the
    DIBR decoder alike (each adds its own error policy).

    Parameters
    ----------
    cache : dict, optional
        The one texture cache (``render(..., texture_cache=)``): decoded image files
        by ``("pixels", path, max_pixels)`` and movie frames by
        ``("movie", id(node), time_s, grey)``, shared by the mesh textures
        (:func:`pyafx.shapes.appearance.load_texture`) and the DIBR images
        (:class:`pyafx.dibr.simple.TextureLoader`), so no file is decoded twice.

    Returns
    -------
    (H, W, C) uint8 or uint16, VRML order (row 0 = bottom).

    Raises
    ------
    PyafxError
        FormatError / AccessError / ResourceError for files that cannot be read, or a
        node that is no image texture.

    Examples
    --------
    >>> import numpy as np, pyafx
    >>> px = pyafx.Node("PixelTexture", image=np.zeros((2, 3, 1), np.uint8))
    >>> texture_node_pixels(px, ".").shape
    (2, 3, 1)
    """
    kind = node.decl.name
    if kind == "PixelTexture":
        img = node.get("image")
        if img.size == 0:
            raise FormatError("the PixelTexture image is empty (0x0)")
        return img
    if kind == "ImageTexture":
        path = first_existing(list(node.get("url")), base_dir, allow_outside=allow_outside)
        if cache is None:
            return load_image(path, max_pixels=max_pixels)
        key = ("pixels", path, max_pixels)
        if key not in cache:
            cache[key] = load_image(path, max_pixels=max_pixels)
        return cache[key]
    if kind == "MovieTexture":
        if cache is None:
            return movie_frame(node, base_dir, time_s, grey=grey, allow_outside=allow_outside,
                               max_pixels=max_pixels)
        key = ("movie", id(node), float(time_s), bool(grey))
        hit = cache.get(key)
        if hit is None or hit[0] is not node:       # the entry keeps its node: a reused id never matches
            hit = cache[key] = (node, movie_frame(node, base_dir, time_s, grey=grey,
                                                  allow_outside=allow_outside, max_pixels=max_pixels))
        return hit[1]
    raise FormatError(f"a {kind} is not an image texture (ImageTexture, PixelTexture or MovieTexture)")


def texture_problem(node, base_dir: Path | str, *, allow_outside: bool = False,
                    max_pixels: int = DEFAULT_MAX_PIXELS) -> str | None:
    """Why a texture node's pixels cannot be read, or None when they can — without decoding.

    The one check ``validate`` reports and the renderer warns with: the URL must
    resolve inside the scene's folder tree (unless ``allow_outside``) to an existing
    file, and an ImageTexture's file must have a readable image header within
    ``max_pixels``. (A MovieTexture's frames are checked when decoded.)

    Examples
    --------
    >>> import pyafx, tempfile
    >>> print(texture_problem(pyafx.Node("ImageTexture", url=["../x.png"]), tempfile.mkdtemp()))
    ... # doctest: +ELLIPSIS
    cannot load any URL: URL '../x.png' points outside the scene's folder ...
    >>> texture_problem(pyafx.Node("PixelTexture"), ".") is None
    True
    """
    from pyafx.base.errors import PyafxError
    from pyafx.media.images import read_image_size

    kind = node.decl.name
    if kind not in ("ImageTexture", "MovieTexture"):
        return None
    try:
        path = first_existing(list(node.get("url")), base_dir, allow_outside=allow_outside)
        if kind == "ImageTexture":
            w, h = read_image_size(path)
            if w * h > max_pixels:
                return f"{path}: {w}x{h} pixels is more than the limit of {max_pixels}"
    except PyafxError as e:
        return e.message
    return None
