"""Draw one frame: drawables + lights + camera → an RGBA image (no nodes here).

Meshes, line sets, point sets and surfels share one
:class:`~.framebuffer.Framebuffer` and its depth buffer: opaque meshes first, then
lines and points, then splats, then transparent meshes back to front.
"""

from __future__ import annotations

import numpy as np

from . import shading
from .camera import Camera
from .framebuffer import DEFAULT_MAX_PIXELS, Framebuffer

__all__ = ["RenderedImage", "draw_frame"]


class RenderedImage(np.ndarray):
    """An ``(H, W, 4) float32`` RGBA array that shows itself as a picture in notebooks.

    Arithmetic and reductions on it give plain arrays (only the image itself displays).
    """

    def __array_wrap__(self, arr, context=None, return_scalar=False):
        arr = np.asarray(arr)
        return arr[()] if return_scalar else arr

    def _repr_png_(self) -> bytes:
        import io

        from PIL import Image

        a = np.asarray(self)
        buf = io.BytesIO()
        Image.fromarray((np.clip(a, 0, 1) * 255 + 0.5).astype(np.uint8)).save(buf, format="PNG")
        return buf.getvalue()


def draw_frame(camera: Camera, *, meshes=(), lines=(), points=(), surfels=(), lights=(),
               headlight: bool = True, background=(0.0, 0.0, 0.0, 0.0), quality: str = "ewa",
               dibr_lighting: bool = False, two_sided: bool = False, lowpass_var_px2: float = 1.0,
               time_s: float = 0.0, max_pixels: int = DEFAULT_MAX_PIXELS) -> np.ndarray:
    """Draw world-space drawables seen by ``camera`` into a new framebuffer.

    Parameters
    ----------
    camera : Camera
        Its ``width_px × height_px`` is the image size.
    meshes, lines, points, surfels : sequences of TriangleMesh, LineSet, PointCloud, Surfels
    lights : sequence of :mod:`~pyafx.render.shading` lights
    headlight : bool
        Add a headlight at the camera.
    quality : {'ewa', 'basic'}
        DIBR rendering: EWA surface splatting, or the standard's basic rendering.
    dibr_lighting : bool
        Light the surfels too (they are shown as captured by default).

    Returns
    -------
    (H, W, 4) float32
        Straight RGBA, row 0 = top.

    Examples
    --------
    >>> import numpy as np
    >>> from pyafx.drawables import TriangleMesh
    >>> tri = TriangleMesh(np.array([[-1, -1, 0], [1, -1, 0], [0, 1, 0]], np.float32),
    ...                    np.array([[0, 1, 2]], np.int32))
    >>> cam = Camera(position=(0, 0, 3), width_px=16, height_px=16)
    >>> img = draw_frame(cam, meshes=[tri], background=(0, 0, 0, 0))
    >>> img.shape, float(img[8, 8, 3]), float(img[0, 0, 3])
    ((16, 16, 4), 1.0, 0.0)
    """
    from .mesh_draw import draw_lines, draw_meshes, draw_points, mesh_is_transparent
    from .splat import splat

    fb = Framebuffer.create(camera.width_px, camera.height_px, background=background, max_pixels=max_pixels)
    lights = list(lights)
    if headlight:
        lights.append(shading.headlight(camera))
    opaque = [m for m in meshes if not mesh_is_transparent(m)]
    transparent = [m for m in meshes if mesh_is_transparent(m)]
    draw_meshes(opaque, camera, fb, lights, time_s=time_s)
    for ls in lines:
        draw_lines(ls.positions, camera, fb, ls.colors)
    for ps in points:
        draw_points(ps.positions, camera, fb, ps.colors)
    shade = shading.make_point_shader(lights, camera.position) if dibr_lighting else None
    for s in surfels:
        splat(s, camera, fb, quality=quality, lowpass_var_px2=lowpass_var_px2, two_sided=two_sided, shade=shade)
    if transparent:
        draw_meshes(transparent, camera, fb, lights, time_s=time_s)
    return fb.color
