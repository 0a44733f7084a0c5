"""``pyafx render``: one image of a scene (options shared with ``pyafx animate``)."""

from __future__ import annotations

from pathlib import Path

import click
import numpy as np

from pyafx.base.errors import RenderError
from pyafx.cli.commands.options import (allow_outside_option, check_output, load_scene, max_memory_option, parents_option,
                      reported_warnings, time_option)


#: ``--camera`` help (the same meaning as ``pyafx.render(camera=...)``'s docstring gives).
CAMERA_HELP = ('Camera "x y z | ax ay az angle | fov": position in scene units; orientation as '
               'an axis and an angle in radians, turning the default view (down -Z, +Y up); '
               'field of view in radians across the shorter image side (default 0.785). '
               'Example: "0 1 5 | 1 0 0 -0.2 | 0.8" (5 units back, 1 up, tilted 0.2 rad down).')


def _size(text: str | None) -> tuple[int, int] | None:
    if text is None:
        return None             # render() picks: a 2D scene's own size, else 512x512
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise click.BadParameter(f"expected WIDTHxHEIGHT, got {text!r}", param_hint="'--size'") from None
    return w, h


def _color(text: str | None):
    if text is None:
        return "scene"          # output files show the scene's Background, else opaque black
    from pyafx.draw.colors import parse_color

    try:
        return parse_color(text)
    except RenderError as e:
        raise click.BadParameter(e.message, param_hint="'--background'") from None


def render_options(f):
    """The options ``render`` and ``animate`` share (size, camera, quality ...)."""
    opts = [
        click.option("--size", default=None,
                     help="Image size WIDTHxHEIGHT (default: an MPEG-4 2D scene's own pixel size, "
                          "else 512x512)."),
        click.option("--viewpoint", default=None, help="DEF name of the Viewpoint to use."),
        click.option("--camera", default=None, help=CAMERA_HELP),
        click.option("--quality", type=click.Choice(["ewa", "basic"]), default="ewa", show_default=True,
                     help="DIBR rendering: EWA surface splatting or the standard's basic rendering."),
        click.option("--background", default=None,
                     help="Background: a CSS colour name (white, grey, ...), '#RRGGBB[AA]', 'r g b [a]' "
                          "in 0..1, or 'transparent' (default: the scene's Background, else opaque black)."),
        click.option("--supersample", default=1, show_default=True, type=click.IntRange(1, 8),
                     help="Render N times larger and filter down."),
        click.option("--dibr-lighting/--no-dibr-lighting", default=None,
                     help="Light DIBR samples with the scene's lights (default: as the scene's "
                          "WorldInfo 'pyafx:dibr-lighting=' mark says, else unlit)."),
        click.option("--lowpass", default=None,
                     help="EWA anti-aliasing low-pass MODE[:VARIANCE_PX2], MODE max or convolve "
                          "[max:0.15, measured; convolve:1 is the earlier default]."),
        click.option("--max-pixels", default=None, type=click.IntRange(1),
                     help="Largest framebuffer (width*height*supersample^2) accepted "
                          "(default 8192*8192)."),
        max_memory_option,
        allow_outside_option,
    ]
    for o in reversed(opts):
        f = o(f)
    return f


def _lowpass(text: str | None) -> dict:
    """``--lowpass MODE[:VARIANCE]`` → render() keywords (empty: the default)."""
    from pyafx.base.errors import RenderError

    if text is None:
        return {}
    mode, _, var = text.partition(":")
    if mode not in ("max", "convolve"):
        raise RenderError(f"--lowpass {text!r}: the mode must be max or convolve")
    out = {"lowpass_mode": mode}
    if var:
        try:
            out["lowpass_var_px2"] = float(var)
        except ValueError:
            raise RenderError(f"--lowpass {text!r}: the variance must be a number (px^2)") from None
    return out


def render_kwargs(size, viewpoint, camera, quality, background, supersample, dibr_lighting, allow_outside,
                  max_pixels=None, max_memory=None, lowpass=None):
    from pyafx.draw.framebuffer import DEFAULT_MAX_PIXELS

    return dict(size=_size(size), viewpoint=viewpoint, camera=camera, quality=quality,
                background=_color(background), supersample=supersample, dibr_lighting=dibr_lighting,
                allow_outside=allow_outside, max_pixels=max_pixels or DEFAULT_MAX_PIXELS,
                max_memory=max_memory, **_lowpass(lowpass))


def register(main: click.Group) -> None:
    @main.command()
    @click.argument("scene_file", type=click.Path(dir_okay=False))
    @click.option("-o", "--output", required=True, type=click.Path(dir_okay=False), help="Output PNG.")
    @time_option()
    @render_options
    @parents_option
    def render(scene_file, output, time_s, parents, **kw):
        """Render SCENE_FILE to a PNG image."""
        from pyafx.pipeline.render_scene import render as do_render, save_png

        if Path(output).suffix.lower() != ".png":
            raise RenderError(f"{output}: pyafx render writes PNG files (use .png)")
        from pyafx.cli.commands.compile_notice import compile_notice, kernel_modules

        check_output(output, parents)
        scene = load_scene(scene_file, kw["allow_outside"])
        opts = render_kwargs(**kw)
        with reported_warnings(also=lambda: scene.warnings):
            with compile_notice(kernel_modules(scene)):
                img = do_render(scene, time_s=time_s, **opts)
            save_png(output, img)
        click.echo(f"wrote {output} ({img.shape[1]}x{img.shape[0]})")
