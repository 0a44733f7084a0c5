"""``pyafx render``: one image of a scene (options shared with ``pyafx animate``)."""

from __future__ import annotations

from pathlib import Path

import click
import numpy as np

from ..errors import RenderError
from .options import (allow_outside_option, check_output, load_scene, parents_option, reported_warnings,
                      time_option)


#: ``--camera`` help (the same meaning as ``pyafx.render(camera=...)``'s docstring gives).
CAMERA_HELP = ('Camera "x y z | ax ay az angle | fov": position in scene units; orientation as '
               'an axis and an angle in radians, turning the default view (down -Z, +Y up); '
               'field of view in radians across the shorter image side (default 0.785). '
               'Example: "0 1 5 | 1 0 0 -0.2 | 0.8" (5 units back, 1 up, tilted 0.2 rad down).')


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise click.BadParameter(f"expected WIDTHxHEIGHT, got {text!r}") from None
    return w, h


def _color(text: str | None):
    if text is None:
        return None
    t = text.strip()
    if t.startswith("#") and len(t) in (7, 9):
        vals = [int(t[i:i + 2], 16) / 255 for i in range(1, len(t), 2)]
    else:
        try:
            vals = [float(v) for v in t.replace(",", " ").split()]
        except ValueError:
            raise click.BadParameter(f"expected '#RRGGBB[AA]' or 'r g b [a]' in 0..1, got {text!r}") from None
    if len(vals) == 3:
        vals.append(1.0)
    if len(vals) != 4:
        raise click.BadParameter(f"expected 3 or 4 colour components, got {text!r}")
    return tuple(vals)


def render_options(f):
    """The options ``render`` and ``animate`` share (size, camera, quality ...)."""
    opts = [
        click.option("--size", default="512x512", show_default=True, help="Image size WIDTHxHEIGHT."),
        click.option("--viewpoint", default=None, help="DEF name of the Viewpoint to use."),
        click.option("--camera", default=None, help=CAMERA_HELP),
        click.option("--quality", type=click.Choice(["ewa", "basic"]), default="ewa", show_default=True,
                     help="DIBR rendering: EWA surface splatting or the standard's basic rendering."),
        click.option("--background", default=None, help="Background '#RRGGBB[AA]' or 'r g b [a]'."),
        click.option("--supersample", default=1, show_default=True, type=click.IntRange(1, 8),
                     help="Render N times larger and filter down."),
        click.option("--dibr-lighting", is_flag=True, help="Light DIBR samples with the scene's lights."),
        allow_outside_option,
    ]
    for o in reversed(opts):
        f = o(f)
    return f


def render_kwargs(size, viewpoint, camera, quality, background, supersample, dibr_lighting, allow_outside):
    return dict(size=_size(size), viewpoint=viewpoint, camera=camera, quality=quality,
                background=_color(background), supersample=supersample, dibr_lighting=dibr_lighting,
                allow_outside=allow_outside)


def register(main: click.Group) -> None:
    @main.command()
    @click.argument("scene_file", type=click.Path(dir_okay=False))
    @click.option("-o", "--output", required=True, type=click.Path(dir_okay=False), help="Output PNG.")
    @time_option()
    @render_options
    @parents_option
    def render(scene_file, output, time_s, parents, **kw):
        """Render SCENE_FILE to a PNG image."""
        from ..render.scene import render as do_render, save_png

        if Path(output).suffix.lower() != ".png":
            raise RenderError(f"{output}: pyafx render writes PNG files (use .png)")
        check_output(output, parents)
        scene = load_scene(scene_file, kw["allow_outside"])
        with reported_warnings(also=lambda: scene.warnings):
            img = do_render(scene, time_s=time_s, **render_kwargs(**kw))
            save_png(output, img)
        click.echo(f"wrote {output} ({img.shape[1]}x{img.shape[0]})")
