"""``pyafx convert``: rewrite a scene in another format."""

from __future__ import annotations

import click

from .options import allow_outside_option, check_output, load_scene, parents_option, reported_warnings


def register(main: click.Group) -> None:
    @main.command()
    @click.argument("input", type=click.Path(dir_okay=False))
    @click.argument("output", type=click.Path(dir_okay=False))
    @allow_outside_option
    @parents_option
    @click.option("--lossy", is_flag=True,
                  help="MPEG-4 outputs (.bt .xmt): drop, with a warning each, what has no MPEG-4 "
                       "form instead of refusing the scene.")
    def convert(input: str, output: str, allow_outside: bool, parents: bool, lossy: bool) -> None:
        """Convert INPUT to OUTPUT; formats from the extensions: .bt .xmt (MPEG-4 BT, XMT-A),
        .wrl (VRML97), .x3dv .x3d (X3D classic, XML), .gltf .glb, and .ply (output only)."""
        from .. import dump
        from ..formats import format_from_path

        format_from_path(output)  # refuse unknown extensions before any work
        check_output(output, parents)
        scene = load_scene(input, allow_outside)
        with reported_warnings(also=lambda: scene.warnings):
            dump(scene, output, allow_outside=allow_outside, lossy=lossy)
        click.echo(f"wrote {output}")
