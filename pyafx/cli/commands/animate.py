"""``pyafx animate``: render a scene over time to an animated GIF or MP4."""

from __future__ import annotations

import click

from pyafx.cli.commands.options import check_output, load_scene, parents_option, reported_warnings
from pyafx.cli.commands.batch import cluster_options
from pyafx.cli.commands.render import render_kwargs, render_options


def register(main: click.Group) -> None:
    from pyafx.base.budget import DEFAULT_MAX_FRAMES

    @main.command()
    @click.argument("scene_file", type=click.Path())
    @click.option("-o", "--output", required=True, type=click.Path(dir_okay=False), help="Output .gif or .mp4.")
    @click.option("--duration", default=None, type=float, help="Seconds (default: the scene's animation length).")
    @click.option("--fps", default=12, show_default=True, type=click.IntRange(1, 120))
    @click.option("--orbit", is_flag=True, help="Circle the camera once around the scene.")
    @click.option("--max-frames", default=DEFAULT_MAX_FRAMES, show_default=True, type=click.IntRange(1),
                  help="Refuse animations with more frames than this.")
    @click.option("--frames-on-cluster", is_flag=True,
                  help="Render the frames as Dask tasks (pyafx batch's cluster options) and write "
                       "them in order as they arrive.")
    @cluster_options
    @render_options
    @parents_option
    def animate(scene_file, output, duration, fps, orbit, parents, max_frames, frames_on_cluster,
                scheduler, workers, retries, **kw):
        """Render SCENE_FILE over time to an animated GIF or MP4 (frames are written as they
        are rendered, with a progress bar)."""
        from pyafx.pipeline.animation import animate as do_animate
        from pyafx.cli.commands.compile_notice import compile_notice, kernel_modules

        check_output(output, parents)
        opts = render_kwargs(**kw)
        if frames_on_cluster:
            from pyafx.batch import animate as cluster_animate

            allow = opts.pop("allow_outside")
            with reported_warnings():
                n = cluster_animate(scene_file, output, duration_s=duration, fps=fps, orbit=orbit,
                                    max_frames=max_frames, scheduler=scheduler, workers=workers,
                                    retries=retries, progress=True, allow_outside=allow, **opts)
            return _report(output, n)
        scene = load_scene(scene_file, kw["allow_outside"])
        with reported_warnings(also=lambda: scene.warnings):
            with compile_notice(kernel_modules(scene)):
                n = do_animate(scene, output, duration_s=duration, fps=fps, orbit=orbit,
                               progress=True, max_frames=max_frames, **opts)
        _report(output, n)


def _report(output: str, n: int) -> None:
    """The command's last line: frames written (a GIF stores identical neighbours once)."""
    held = n
    if output.lower().endswith(".gif"):
        from pyafx.media.gif import gif_frame_count

        held = gif_frame_count(output)      # GIF writers store identical neighbours once
    if held == n:
        click.echo(f"wrote {output} ({n} frames)")
    else:
        click.echo(f"wrote {output} ({held} distinct frame{'s' if held != 1 else ''}; {n} rendered, "
                   f"identical neighbours are stored once)")
