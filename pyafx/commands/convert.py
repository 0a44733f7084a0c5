"""``pyafx convert``: rewrite a scene in another format."""

from __future__ import annotations

import click

from pyafx.cli.commands.options import (allow_outside_option, check_output, load_scene, max_memory_option, parents_option,
                      reported_warnings)


def register(main: click.Group) -> None:
    @main.command()
    @click.argument("input", type=click.Path(dir_okay=False))
    @click.argument("output", type=click.Path(dir_okay=False))
    @max_memory_option
    @allow_outside_option
    @parents_option
    @click.option("--copy-media", is_flag=True,
                  help="Copy the files the scene's relative URLs name (textures, DIBR images, "
                       "movies, Inline scenes) to the same places beside OUTPUT.")
    @click.option("--lossy", is_flag=True,
                  help="MPEG-4 outputs (.bt .xmt): drop, with a warning each, what has no MPEG-4 "
                       "form instead of refusing the scene.")
    def convert(input: str, output: str, allow_outside, parents: bool, copy_media: bool, lossy: bool,
                max_memory) -> None:
        """Convert INPUT to OUTPUT; formats from the extensions: .bt .xmt (MPEG-4 BT, XMT-A),
        .wrl (VRML97), .x3dv .x3d (X3D classic, XML), .gltf .glb, and .ply (output only)."""
        from pyafx import dump
        from pyafx.formats import format_from_path

        format_from_path(output)  # refuse unknown extensions before any work
        check_output(output, parents)
        scene = load_scene(input, allow_outside)
        from pathlib import Path

        from pyafx.pipeline import copy_media as media

        with reported_warnings(also=lambda: scene.warnings):
            dump(scene, output, allow_outside=allow_outside, lossy=lossy)
        click.echo(f"wrote {output}")
        if format_from_path(output) == "ply":
            return                      # points: no URLs left to resolve
        out_dir = Path(output).parent
        lost = media.missing_beside(media.relative_media(scene, allow_outside=allow_outside), out_dir)
        if lost and copy_media:
            n = len(media.copy_media(lost, out_dir))
            click.echo(f"copied {n} media file(s) beside {output}")
        elif lost:
            first = ", ".join(repr(u) for u, _ in lost[:3]) + (" ..." if len(lost) > 3 else "")
            click.echo(f"warning: {output}: {len(lost)} relative URL(s) ({first}) name files beside "
                       f"{input} that are not beside the output; --copy-media copies them", err=True)
