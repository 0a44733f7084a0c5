"""Drawing a 2D scene (:mod:`pyafx.shapes.scene2d`) with an orthographic camera.

The image size comes from the caller, else the BIFSConfig ``pixelWidth`` ×
``pixelHeight``, else 512 × 512. The scene's own extent (its declared size in
pixels with ``pixelMetric``, else 2 units across the width) is fitted into the
image keeping its aspect, centred, y up. Nothing is lit: 2D colours are emissive.
"""

from __future__ import annotations

import numpy as np

from ..errors import RenderError
from ..scene.scene import Scene
from .camera import Camera
from .framebuffer import Framebuffer


def camera_2d(scene: Scene, width_px: int, height_px: int) -> Camera:
    """The orthographic camera that shows a 2D scene in a ``width_px × height_px`` image.

    Examples
    --------
    >>> import pyafx
    >>> s = pyafx.loads("OrderedGroup { children [ Transform2D { } ] }", format="bt")
    >>> c = camera_2d(s, 200, 100)
    >>> c.project([[0.0, 0.0, 0.0], [50.0, 25.0, 0.0]])[:, :2].tolist()
    [[100.0, 50.0], [150.0, 25.0]]
    """
    from ..shapes.scene2d import scene_size_2d

    metric, declared = scene_size_2d(scene)
    dw, dh = declared if declared is not None else (width_px, height_px)
    world_w, world_h = (float(dw), float(dh)) if metric else (2.0, 2.0 * dh / dw)
    px_per_unit = min(width_px / world_w, height_px / world_h)
    return Camera(position=(0.0, 0.0, 10.0), width_px=width_px, height_px=height_px, near=0.5, far=20.0,
                  orthographic=True, ortho_size=min(width_px, height_px) / px_per_unit)


def default_size_2d(scene: Scene) -> tuple[int, int]:
    """The BIFSConfig's pixelWidth × pixelHeight, else 512 × 512."""
    from ..shapes.scene2d import scene_size_2d

    return scene_size_2d(scene)[1] or (512, 512)


def render_2d(scene: Scene, state: Scene, w: int, h: int, ss: int, *, time_s: float, background,
              allow_outside: bool, max_pixels: int, texture_cache: dict | None) -> tuple[np.ndarray, list]:
    """``(image (h, w, 4) float32, warnings)`` of a 2D scene (``state``: the scene at ``time_s``)."""
    from ..shapes.appearance import ShapeContext
    from ..shapes.scene2d import layout_2d, scene_size_2d
    from .mesh_draw import draw_meshes, draw_points
    from .raster import downsample_box

    W, H = w * ss, h * ss
    cam = camera_2d(scene, W, H)
    ctx = ShapeContext(base_dir=scene.base_dir, time_s=float(time_s), allow_outside=allow_outside,
                       texture_cache=texture_cache if texture_cache is not None else {})
    metric, declared = scene_size_2d(scene)
    # line widths are in the scene's pixels (its declared size), whatever the image size
    units_per_px = 1.0 if metric else 2.0 / (declared[0] if declared is not None else w)
    plane = layout_2d(state, ctx, units_per_px=units_per_px)
    if plane.n_layers * 1e-3 > 9:
        raise RenderError(f"a 2D scene with {plane.n_layers} shapes is more than this renderer layers")
    bg = background if background is not None else (plane.background or (0.0, 0.0, 0.0, 0.0))
    fb = Framebuffer.create(W, H, background=bg, max_pixels=max_pixels)
    # each later shape lies nearer: the depth test keeps draw order for opaque shapes,
    # and draw_meshes' back-to-front pass blends transparent ones in draw order
    draw_meshes(plane.meshes, cam, fb, [], time_s=float(time_s))
    for ps in plane.points:
        draw_points(ps.positions, cam, fb, ps.colors, color=ps.color)
    img = fb.color if ss == 1 else downsample_box(fb.color, ss)
    return np.ascontiguousarray(img, dtype=np.float32), plane.warnings
