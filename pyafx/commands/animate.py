"""``pyafx animate``: render a scene over time to an animated GIF or MP4."""

from __future__ import annotations

import click

from .options import check_output, load_scene, parents_option, reported_warnings
from .render import render_kwargs, render_options


def register(main: click.Group) -> None:
    @main.command()
    @click.argument("scene_file", type=click.Path(dir_okay=False))
    @click.option("-o", "--output", required=True, type=click.Path(dir_okay=False), help="Output .gif or .mp4.")
    @click.option("--duration", default=None, type=float, help="Seconds (default: the scene's animation length).")
    @click.option("--fps", default=12, show_default=True, type=click.IntRange(1, 120))
    @click.option("--orbit", is_flag=True, help="Circle the camera once around the scene.")
    @render_options
    @parents_option
    def animate(scene_file, output, duration, fps, orbit, parents, **kw):
        """Render SCENE_FILE over time to an animated GIF or MP4."""
        from ..render.animate import animate as do_animate

        check_output(output, parents)
        scene = load_scene(scene_file, kw["allow_outside"])
        with reported_warnings(also=lambda: scene.warnings):
            n = do_animate(scene, output, duration_s=duration, fps=fps, orbit=orbit,
                           progress=True, **render_kwargs(**kw))
        held = n
        if output.lower().endswith(".gif"):
            from ..formats.gif import gif_frame_count

            held = gif_frame_count(output)      # GIF writers store identical neighbours once
        if held == n:
            click.echo(f"wrote {output} ({n} frames)")
        else:
            click.echo(f"wrote {output} ({held} distinct frame{'s' if held != 1 else ''}; {n} rendered, "
                       f"identical neighbours are stored once)")
