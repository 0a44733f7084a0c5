"""``pyafx dibr points``: decode a scene's DIBR objects to a PLY point file."""

from __future__ import annotations

import click

from .options import (allow_outside_option, check_output, load_scene, parents_option, reported_warnings,
                      time_option)


def register(main: click.Group) -> None:
    """Add the ``dibr`` command group to ``main``."""
    @main.group()
    def dibr() -> None:
        """Depth image-based representation (DepthImageV2) tools."""

    @dibr.command()
    @click.argument("scene", type=click.Path(dir_okay=False))
    @click.option("-o", "--output", required=True, type=click.Path(dir_okay=False),
                  help="The PLY file to write.")
    @time_option(0.0, "Scene time in seconds (MovieTexture frames, timed commands).")
    @click.option("--format", "layout", type=click.Choice(["plain", "3dgs"]), default="plain",
                  show_default=True,
                  help="plain: x y z, normal, RGBA, splat axes, radius; 3dgs: the 3D Gaussian "
                       "Splatting layout that splat viewers open.")
    @click.option("--max-pixels", default=None, type=click.IntRange(1),
                  help="Largest image / PointTexture width*height accepted.")
    @allow_outside_option
    @parents_option
    def points(scene: str, output: str, time_s: float, layout: str, max_pixels: int | None,
               allow_outside: bool, parents: bool) -> None:
        """Decode every DepthImageV2 of SCENE to world-space surfels and write them as PLY."""
        from pathlib import Path

        from ..dibr import decode
        from ..errors import FormatError
        from ..formats import ply
        from ..formats.images import DEFAULT_MAX_PIXELS

        if Path(output).suffix.lower() != ".ply":
            raise FormatError(f"{output}: pyafx dibr points writes PLY files (use .ply)")
        check_output(output, parents)
        sc = load_scene(scene, allow_outside)
        with reported_warnings(also=lambda: sc.warnings):
            s = decode(sc, time_s, allow_outside=allow_outside,
                       max_pixels=max_pixels or DEFAULT_MAX_PIXELS)
        if not len(s):
            raise FormatError(f"{scene}: the scene has no DIBR samples to write as points")
        ply.dump_surfels(s, output, layout)
        click.echo(f"wrote {output}: {len(s)} surfels ({layout})")
