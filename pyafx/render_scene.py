"""``pyafx.render(scene, ...)``: prepare the scene at a time, draw it, return the picture.

The scene-level entry point sits above the renderer: :func:`pyafx.prepare.prepare`
turns the scene into drawables and a camera, :func:`pyafx.render.frame.draw_frame`
draws them (knowing nothing of nodes). ``pyafx.render`` (the callable package) and
the old ``pyafx.render.scene.render`` both lead here.
"""

from __future__ import annotations

import numpy as np

from .deprecation import renamed_keyword
from .errors import RenderError
from .prepare import prepare
from .render.camera import Camera
from .render.frame import draw_frame
from .render.framebuffer import DEFAULT_MAX_PIXELS
from .scene.scene import Scene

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


def render(scene: Scene, *, size: tuple[int, int] | None = None, camera: Camera | str | None = None,
           viewpoint: str | None = None, time_s: float = 0.0, quality: str = "ewa",
           background=None, supersample: int = 1, dibr_lighting: bool = False,
           two_sided: bool = False, lowpass_var_px2: float = 1.0, allow_outside: bool = False,
           max_pixels: int = DEFAULT_MAX_PIXELS, texture_cache: dict | None = None,
           **deprecated) -> RenderedImage:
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
    background : RGBA tuple, optional
        Default: the first Background's sky colour, else transparent black.
    supersample : int
        Render N× larger and box-filter down (anti-aliased edges).
    dibr_lighting : bool
        Light DIBR samples with the scene's lights (they are shown as captured by default).
    texture_cache : dict, optional
        The one cache of decoded images (mesh textures and DIBR images), to share
        between the frames of an animation.

    Examples
    --------
    >>> import pyafx
    >>> s = pyafx.loads('#VRML V2.0 utf8\\nShape { geometry Box { } }')
    >>> img = pyafx.render(s, size=(32, 24))
    >>> img.shape, float(img[12, 16, 3])
    ((24, 32, 4), 1.0)
    """
    from .render.raster import downsample_box

    if quality not in ("ewa", "basic"):
        raise RenderError(f"quality must be 'ewa' or 'basic', got {quality!r}")
    if size is None:
        from .shapes.scene2d import default_size_2d, is_2d_scene

        two_d = camera is None and viewpoint is None and is_2d_scene(scene)    # its BIFSConfig size
        size = (camera.width_px, camera.height_px) if isinstance(camera, Camera) else \
            (default_size_2d(scene) if two_d else (512, 512))
    w, h = (int(v) for v in size)
    ss = int(supersample)
    if ss < 1 or ss > 8:
        raise RenderError(f"supersample must be 1..8, got {ss}")
    if w < 1 or h < 1 or w * h * ss * ss > max_pixels:
        raise RenderError(f"image size {w}x{h} (x{ss} supersampling) is outside 1x1 .. {max_pixels} pixels "
                          f"(raise max_pixels to allow it)")
    time_s = float(renamed_keyword(deprecated, "time", "time_s", time_s, 0.0, "render"))
    p = prepare(scene, time_s, size=(w * ss, h * ss), camera=camera, viewpoint=viewpoint,
                allow_outside=allow_outside, texture_cache=texture_cache)
    if p.unreadable_dibr and not (p.meshes or p.lines or p.points or p.surfels):
        # every DIBR object was left out and nothing else is drawn: an empty picture
        # is not a result (docs/decisions.md, "glTF import and export ... CLI")
        raise RenderError(p.unreadable_dibr[0].replace("; this DepthImageV2 is not drawn", "")
                          + " (nothing else in the scene to draw)")
    bg = background if background is not None else (p.background or (0.0, 0.0, 0.0, 0.0))
    color = draw_frame(p.camera, meshes=p.meshes, lines=p.lines, points=p.points, surfels=p.surfels,
                       lights=p.lights, mesh_groups=p.mesh_groups, headlight=p.headlight, background=bg,
                       background_spec=p.background_spec if background is None else None, fog=p.fog,
                       quality=quality,
                       dibr_lighting=dibr_lighting, two_sided=two_sided, lowpass_var_px2=lowpass_var_px2,
                       time_s=time_s, max_pixels=max_pixels)
    img = color if ss == 1 else downsample_box(color, ss)
    for wmsg in p.warnings:
        if wmsg not in scene.warnings:
            scene.warnings.append(wmsg)
    return np.ascontiguousarray(img, dtype=np.float32).view(RenderedImage)


def save_png(path, img: np.ndarray) -> None:
    """Write an RGBA float image (row 0 = top) as PNG, atomically."""
    from .formats.images import save_image

    save_image(path, np.asarray(img), vrml_order=False)
