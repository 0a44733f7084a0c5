"""``pyafx convert``: rewrite a scene in another format."""

from __future__ import annotations

import click

from .options import allow_outside_option, load_scene, reported_warnings


def register(main: click.Group) -> None:
    @main.command()
    @click.argument("input", type=click.Path(dir_okay=False))
    @click.argument("output", type=click.Path(dir_okay=False))
    @allow_outside_option
    def convert(input: str, output: str, allow_outside: bool) -> None:
        """Convert INPUT to OUTPUT; formats from the extensions (.bt .wrl .x3dv ...)."""
        from .. import dump
        from ..formats import format_from_path

        format_from_path(output)  # refuse unknown extensions before any work
        scene = load_scene(input, allow_outside)
        with reported_warnings():
            dump(scene, output, allow_outside=allow_outside)
        click.echo(f"wrote {output}")
