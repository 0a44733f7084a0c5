"""``pyafx animate``: render a scene over time to an animated GIF or MP4."""

from __future__ import annotations

import click

from pyafx.cli.commands.options import check_output, load_scene, parents_option, reported_warnings
from pyafx.cli.commands.render import render_kwargs, render_options


def register(main: click.Group) -> None:
    from pyafx.base.budget import DEFAULT_MAX_FRAMES

    @main.command()
    @click.argument("scene_file", type=click.Path(dir_okay=False))
    @click.option("-o", "--output", required=True, type=click.Path(dir_okay=False), help="Output .gif or .mp4.")
    @click.option("--duration", default=None, type=float, help="Seconds (default: the scene's animation length).")
    @click.option("--fps", default=12, show_default=True, type=click.IntRange(1, 120))
    @click.option("--orbit", is_flag=True, help="Circle the camera once around the scene.")
    @click.option("--max-frames", default=DEFAULT_MAX_FRAMES, show_default=True, type=click.IntRange(1),
                  help="Refuse animations with more frames than this.")
    @render_options
    @parents_option
    def animate(scene_file, output, duration, fps, orbit, parents, max_frames, **kw):
        """Render SCENE_FILE over time to an animated GIF or MP4 (frames are written as they
        are rendered, with a progress bar)."""
        from pyafx.pipeline.animation import animate as do_animate
        from pyafx.cli.commands.compile_notice import compile_notice, kernel_modules

        check_output(output, parents)
        scene = load_scene(scene_file, kw["allow_outside"])
        opts = render_kwargs(**kw)
        with reported_warnings(also=lambda: scene.warnings):
            with compile_notice(kernel_modules(scene)):
                n = do_animate(scene, output, duration_s=duration, fps=fps, orbit=orbit,
                               progress=True, max_frames=max_frames, **opts)
        held = n
        if output.lower().endswith(".gif"):
            from pyafx.media.gif import gif_frame_count

            held = gif_frame_count(output)      # GIF writers store identical neighbours once
        if held == n:
            click.echo(f"wrote {output} ({n} frames)")
        else:
            click.echo(f"wrote {output} ({held} distinct frame{'s' if held != 1 else ''}; {n} rendered, "
                       f"identical neighbours are stored once)")
