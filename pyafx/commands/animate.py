"""``pyafx animate``: render a scene over time to an animated GIF or MP4."""

from __future__ import annotations

import click

from .options import reported_warnings
from .render import render_kwargs, render_options


def register(main: click.Group) -> None:
    @main.command()
    @click.argument("scene_file", type=click.Path(dir_okay=False))
    @click.option("-o", "--output", required=True, type=click.Path(dir_okay=False), help="Output .gif or .mp4.")
    @click.option("--duration", default=None, type=float, help="Seconds (default: the scene's animation length).")
    @click.option("--fps", default=12, show_default=True, type=click.IntRange(1, 120))
    @click.option("--orbit", is_flag=True, help="Circle the camera once around the scene.")
    @render_options
    def animate(scene_file, output, duration, fps, orbit, **kw):
        """Render SCENE_FILE over time to an animated GIF or MP4."""
        from .. import load
        from ..render.animate import animate as do_animate

        scene = load(scene_file, allow_outside=kw["allow_outside"])
        with reported_warnings(also=lambda: scene.warnings):
            n = do_animate(scene, output, duration_s=duration, fps=fps, orbit=orbit,
                           progress=True, **render_kwargs(**kw))
        click.echo(f"wrote {output} ({n} frames)")
