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
    def convert(input: str, output: str, allow_outside: bool, parents: bool) -> None:
        """Convert INPUT to OUTPUT; formats from the extensions (.bt .wrl .x3dv ...)."""
        from .. import dump
        from ..formats import format_from_path

        format_from_path(output)  # refuse unknown extensions before any work
        check_output(output, parents)
        scene = load_scene(input, allow_outside)
        with reported_warnings(also=lambda: scene.warnings):
            dump(scene, output, allow_outside=allow_outside)
        click.echo(f"wrote {output}")
