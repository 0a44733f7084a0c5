"""Draw one frame: drawables + lights + camera → an RGBA image (no nodes here).

Meshes, line sets, point sets and surfels share one
:class:`~.framebuffer.Framebuffer` and its depth buffer: opaque meshes first, then
lines and points, then splats, then transparent meshes back to front.
"""

from __future__ import annotations

import numpy as np

from pyafx.draw import shading
from pyafx.draw.camera import Camera
from pyafx.draw.framebuffer import DEFAULT_MAX_PIXELS, Framebuffer

__all__ = ["draw_frame"]


def draw_frame(camera: Camera, *, meshes=(), lines=(), points=(), surfels=(), lights=(),
               mesh_groups=None, headlight: bool = True, background=(0.0, 0.0, 0.0, 0.0),
               background_spec=None, fog=None, quality: str = "ewa", dibr_lighting: bool = False,
               two_sided: bool = False, lowpass_var_px2: float | None = None,
               lowpass_mode: str | None = None, splat_options: dict | None = None,
               time_s: float = 0.0,
               max_pixels: int = DEFAULT_MAX_PIXELS, budget=None, held_bytes: int = 0) -> np.ndarray:
    """Draw world-space drawables seen by ``camera`` into a new framebuffer.

    Parameters
    ----------
    camera : Camera
        Its ``width_px × height_px`` is the image size.
    meshes, lines, points, surfels : sequences of TriangleMesh, LineSet, PointCloud, Surfels
    lights : sequence of :mod:`~pyafx.draw.shading` lights
    mesh_groups : sequence of (lights, meshes), optional
        Meshes grouped by the lights that reach them (scoped lights); default: all
        ``meshes`` lit by all ``lights``.
    headlight : bool
        Add a headlight at the camera (it lights every group).
    background : RGBA tuple
        The fill colour.
    background_spec : :class:`~pyafx.draw.background.BackgroundSpec`, optional
        Sky / ground gradients and panorama, painted instead of the fill.
    fog : (rgb, visibility_range, fog_type), optional
        VRML Fog applied to the finished frame by depth.
    quality : {'ewa', 'basic'}
        DIBR rendering: EWA surface splatting, or the standard's basic rendering.
    dibr_lighting : bool
        Light the surfels too (they are shown as captured by default).
    budget : pyafx.base.budget.Budget, optional
        The splatting buffers are checked against it (on top of ``held_bytes``).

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
    from pyafx.draw.mesh_draw import draw_lines, draw_meshes, draw_points, mesh_is_transparent
    from pyafx.draw.splat import splat

    fb = Framebuffer.create(camera.width_px, camera.height_px, background=background, max_pixels=max_pixels)
    if background_spec is not None:
        from pyafx.draw.background import paint_background

        fb.color[...] = paint_background(background_spec, camera)
    head = [shading.headlight(camera)] if headlight else []
    groups = [(list(g_lights) + head, list(g_meshes)) for g_lights, g_meshes in
              (mesh_groups if mesh_groups is not None else [(lights, meshes)])]
    for group_lights, group in groups:
        draw_meshes([m for m in group if not mesh_is_transparent(m)], camera, fb, group_lights, time_s=time_s)
    for ls in lines:
        draw_lines(ls.positions, camera, fb, ls.colors)
    for ps in points:
        draw_points(ps.positions, camera, fb, ps.colors)
    shade = shading.make_point_shader(list(lights) + head, camera.position) if dibr_lighting else None
    if surfels and budget is not None:
        from pyafx.base.budget import samples_bytes, splat_bytes

        held = held_bytes + sum(samples_bytes(len(s)) for s in surfels)
        budget.require(f"splatting {sum(len(s) for s in surfels)} DIBR samples at "
                       f"{camera.width_px}x{camera.height_px}",
                       held + max(splat_bytes(len(s)) for s in surfels), hint="or use smaller images")
    for s in surfels:
        splat(s, camera, fb, quality=quality, two_sided=two_sided, shade=shade,
              budget=budget, held_bytes=held_bytes + (splat_bytes(len(s)) if budget is not None else 0),
              **{k: v for k, v in (("lowpass_var_px2", lowpass_var_px2), ("lowpass_mode", lowpass_mode))
                 if v is not None}, **(splat_options or {}))
    for group_lights, group in groups:
        transparent = [m for m in group if mesh_is_transparent(m)]
        if transparent:
            draw_meshes(transparent, camera, fb, group_lights, time_s=time_s)
    if fog is not None:
        from pyafx.draw.fog import apply_fog

        rgb, visibility_range, fog_type = fog
        apply_fog(fb.color, fb.depth, camera, rgb, float(visibility_range), str(fog_type))
    return fb.color
