"""``pyafx validate``: check a scene against every rule of the standard."""

from __future__ import annotations

import sys

import click

from pyafx.cli.commands.options import allow_outside_option, load_scene, max_memory_option


def register(main: click.Group) -> None:
    @main.command()
    @click.argument("file", type=click.Path(dir_okay=False))
    @max_memory_option
    @allow_outside_option
    def validate(file: str, allow_outside, max_memory) -> None:
        """Check FILE against every rule of the standard; print 'ok' or each problem."""
        from pyafx.scene.validate import check

        scene = load_scene(file, allow_outside)
        rep = check(scene, allow_outside=allow_outside, max_memory=max_memory)
        for w in rep.warnings:
            click.echo(f"warning: {w}", err=True)
        if rep.errors:
            for e in rep.errors:
                click.echo(str(e))
            click.echo(f"{len(rep.errors)} problem(s)", err=True)
            sys.exit(1)
        click.echo("ok")
