"""``pyafx.render(scene, ...)``: prepare the scene at a time, draw it, return the picture.

The scene-level entry point sits above the renderer: :func:`pyafx.pipeline.prepare.prepare`
turns the scene into drawables and a camera, :func:`pyafx.draw.frame.draw_frame`
draws them (knowing nothing of nodes). ``pyafx.render`` (the callable package) and
the old ``pyafx.render.scene.render`` both lead here.
"""

from __future__ import annotations

import numpy as np

from pyafx.deprecation import renamed_keyword
from pyafx.base.errors import RenderError
from pyafx.pipeline.prepare import prepare
from pyafx.draw.camera import Camera
from pyafx.draw.frame import draw_frame
from pyafx.draw.framebuffer import DEFAULT_MAX_PIXELS
from pyafx.scene.scene import Scene

__all__ = ["render", "save_png", "RenderedImage"]


class RenderedImage(np.ndarray):
    """An ``(H, W, 4) float32`` RGBA array that shows itself as a picture in notebooks.

    Arithmetic and reductions on it give plain arrays (only the image itself displays).
    """

    def __array_wrap__(self, arr, context=None, return_scalar=False):
        arr = np.asarray(arr)
        return arr[()] if return_scalar else arr

    def save(self, path) -> None:
        """Write the image as a PNG (atomically: a temporary file, then renamed).

        Examples
        --------
        >>> import pyafx, tempfile, os
        >>> img = pyafx.render(pyafx.loads("#VRML V2.0 utf8\\nShape { geometry Box {} }"), size=(8, 8))
        >>> img.save(os.path.join(tempfile.mkdtemp(), "box.png"))
        """
        save_png(path, self)

    def _repr_png_(self) -> bytes:
        import io

        from PIL import Image

        a = np.asarray(self)
        buf = io.BytesIO()
        Image.fromarray((np.clip(a, 0, 1) * 255 + 0.5).astype(np.uint8)).save(buf, format="PNG")
        return buf.getvalue()


def default_size(scene: Scene, *, camera: Camera | str | None = None,
                 viewpoint: str | None = None) -> tuple[int, int]:
    """The image size ``render`` uses when none is given: ``(width_px, height_px)``.

    A :class:`Camera`'s own size; else, for an MPEG-4 2D scene seen without a chosen
    camera or viewpoint, its BIFSConfig pixel size; else 512×512.

    Examples
    --------
    >>> import pyafx
    >>> default_size(pyafx.loads('#VRML V2.0 utf8\\nShape { geometry Box { } }'))
    (512, 512)
    """
    from pyafx.shapes.scene2d import default_size_2d, is_2d_scene

    if isinstance(camera, Camera):
        return camera.width_px, camera.height_px
    if camera is None and viewpoint is None and is_2d_scene(scene):
        return tuple(int(v) for v in default_size_2d(scene))
    return 512, 512


def render(scene: Scene, *, size: tuple[int, int] | None = None, camera: Camera | str | None = None,
           viewpoint: str | None = None, time_s: float = 0.0, quality: str = "ewa",
           background=None, supersample: int = 1, dibr_lighting: bool | None = None,
           two_sided: bool = False, lowpass_var_px2: float | None = None,
           lowpass_mode: str | None = None, splat_options: dict | None = None,
           allow_outside: bool = False,
           max_pixels: int = DEFAULT_MAX_PIXELS, texture_cache: dict | None = None,
           max_memory=None, **deprecated) -> RenderedImage:
    """Render ``scene`` at ``time_s`` seconds to an ``(H, W, 4) float32`` RGBA image.

    Parameters
    ----------
    size : (width, height), optional
        Default: the given Camera's size, else 512×512.
    camera : Camera or str, optional
        A camera, or ``"x y z | ax ay az angle | fov"``: the
        position in scene units, the orientation as a VRML rotation (axis, angle in
        radians) of the default view down −Z with +Y up, and the field of view in
        radians across the image's shorter side, e.g. ``"0 1 5 | 1 0 0 -0.2 | 0.8"``.
        Default: the Viewpoint named by ``viewpoint``, else the scene's first
        Viewpoint, else a view framing the scene's bounding box from +Z.
    time_s : float
        Scene time (s; the old keyword ``time=`` is deprecated): timed commands, weight tracks, interpolators, movies.
    quality : {'ewa', 'basic'}
        DIBR rendering: EWA surface splatting, or the standard's basic rendering.
    background : str or RGBA tuple, optional
        Default: the scene's first Background (sky colour, gradients, panorama), else
        transparent (the alpha channel is then the coverage). ``"scene"``: the
        Background, else VRML's opaque black — what the command line and animations
        write. Also a CSS colour name (``"white"``), ``"#RRGGBB[AA]"``, ``"r g b [a]"``
        or ``"transparent"`` (:mod:`pyafx.draw.colors`).
    supersample : int
        Render N× larger and box-filter down (anti-aliased edges).
    dibr_lighting : bool, optional
        Light DIBR samples with the scene's lights. Default: as the scene's
        ``WorldInfo`` mark says (``pyafx:dibr-lighting=lit``, written by
        ``pyafx dibr make`` for lit sources), else unlit (shown as captured).
    lowpass_var_px2, lowpass_mode : optional
        EWA anti-aliasing low-pass (see :func:`pyafx.draw.splat.splat`); default the
        measured one, ``max`` with 0.15 px² (``convolve`` with 1.0 is the earlier one).
    splat_options : dict, optional
        More keywords of :func:`pyafx.draw.splat.splat` (``view_weight``,
        ``edge_alpha``, ...).
    texture_cache : dict, optional
        The one cache of decoded images (mesh textures and DIBR images), to share
        between the frames of an animation.
    max_pixels : int
        Largest framebuffer (width × height × supersample²) accepted.
    max_memory : int, str or Budget, optional
        Memory budget (``"4G"``; default: a share of the available memory). The
        framebuffer, every DIBR decode and the splatting buffers are estimated from
        their sizes before they are made; work over the budget raises
        :class:`~pyafx.base.errors.BudgetError` (:mod:`pyafx.base.budget`).

    Examples
    --------
    >>> import pyafx
    >>> s = pyafx.loads('#VRML V2.0 utf8\\nShape { geometry Box { } }')
    >>> img = pyafx.render(s, size=(32, 24))
    >>> img.shape, float(img[12, 16, 3])
    ((24, 32, 4), 1.0)
    """
    from pyafx.draw.raster import downsample_box

    if quality not in ("ewa", "basic"):
        raise RenderError(f"quality must be 'ewa' or 'basic', got {quality!r}")
    if size is None:
        size = default_size(scene, camera=camera, viewpoint=viewpoint)
    w, h = (int(v) for v in size)
    ss = int(supersample)
    if ss < 1 or ss > 8:
        raise RenderError(f"supersample must be 1..8, got {ss}")
    from pyafx.base.budget import Budget, render_bytes

    budget = Budget.of(max_memory)
    if w < 1 or h < 1:
        raise RenderError(f"image size {w}x{h}: the width and the height must be at least 1 pixel")
    if w * h * ss * ss > max_pixels:
        sup = f" with {ss}x{ss} supersampling" if ss > 1 else ""
        raise RenderError(f"image size {w}x{h}{sup} is {w * h * ss * ss} pixels, over the limit of "
                          f"{max_pixels} (raise it with {budget.name('--max-pixels', 'max_pixels=')})")
    sized = budget.name("--size / --supersample", "size= / supersample=")
    frame_bytes = render_bytes(w, h, ss)
    budget.require(f"rendering {w}x{h}" + (f" with {ss}x{ss} supersampling" if ss > 1 else ""),
                   frame_bytes, hint=f"or lower {sized}")
    time_s = float(renamed_keyword(deprecated, "time", "time_s", time_s, 0.0, "render"))
    p = prepare(scene, time_s, size=(w * ss, h * ss), camera=camera, viewpoint=viewpoint,
                allow_outside=allow_outside, texture_cache=texture_cache, max_memory=budget,
                held_bytes=frame_bytes)
    if p.unreadable_dibr and not (p.meshes or p.lines or p.points or p.surfels):
        # every DIBR object was left out and nothing else is drawn: an empty picture
        # is not a result (docs/decisions.md, "glTF import and export ... CLI")
        raise RenderError(p.unreadable_dibr[0].replace("; this DepthImageV2 is not drawn", "")
                          + " (nothing else in the scene to draw)")
    if dibr_lighting is None:
        from pyafx.dibr.encode import LIT, lighting_of

        dibr_lighting = lighting_of(scene.roots) == LIT
    lowpass = {k: v for k, v in (("lowpass_var_px2", lowpass_var_px2), ("lowpass_mode", lowpass_mode))
               if v is not None}
    lowpass["splat_options"] = dict(splat_options or {})
    from pyafx.draw.colors import resolve_background

    bg = resolve_background(background, p.background)
    scene_bg = background is None or (isinstance(background, str) and background.strip().lower() == "scene")
    color = draw_frame(p.camera, meshes=p.meshes, lines=p.lines, points=p.points, surfels=p.surfels,
                       lights=p.lights, mesh_groups=p.mesh_groups, headlight=p.headlight, background=bg,
                       background_spec=p.background_spec if scene_bg else None, fog=p.fog,
                       quality=quality,
                       dibr_lighting=dibr_lighting, two_sided=two_sided, time_s=time_s,
                       max_pixels=max_pixels, budget=budget, held_bytes=frame_bytes, **lowpass)
    img = color if ss == 1 else downsample_box(color, ss)
    for wmsg in p.warnings:
        if wmsg not in scene.warnings:
            scene.warnings.append(wmsg)
    return np.ascontiguousarray(img, dtype=np.float32).view(RenderedImage)


def save_png(path, img: np.ndarray) -> None:
    """Write an RGBA float image (row 0 = top) as PNG, atomically."""
    from pyafx.media.images import save_image

    save_image(path, np.asarray(img), vrml_order=False)
