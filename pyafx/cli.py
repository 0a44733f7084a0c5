"""The ``pyafx`` command.

Every error is one clear line on stderr and exit status 1 (2 for usage
errors); a Python traceback appears only with ``--debug``.
This module is only the group and that error policy: every subcommand lives in
:mod:`pyafx.cli.commands`, one module per command (shared options in
:mod:`pyafx.cli.commands.options`).
"""

from __future__ import annotations

import sys
import traceback

import click

from pyafx.cli.commands.options import (allow_outside_option, debug_option, load_scene,  # noqa: F401
                               reported_warnings)
from pyafx.base.errors import PyafxError, ValidationErrors


class _Group(click.Group):
    """Turns every failure into one line on stderr and a non-zero exit."""

    def main(self, args=None, prog_name=None, complete_var=None, standalone_mode=True, **extra):
        if not standalone_mode:
            return super().main(args, prog_name, complete_var, standalone_mode=False, **extra)
        try:
            rv = super().main(args, prog_name, complete_var, standalone_mode=False, **extra)
        except click.UsageError as e:
            if type(e).__name__ == "NoArgsIsHelpError":     # plain `pyafx`: the help, as asked
                click.echo(e.ctx.get_help())
                sys.exit(0)
            # click prints usage, a hint and the error on three lines; ours is one
            cmd = e.ctx.command_path if e.ctx is not None else "pyafx"
            click.echo(f"{cmd}: error: {e.format_message().rstrip('.')} (see '{cmd} --help')", err=True)
            sys.exit(e.exit_code)
        except click.ClickException as e:
            click.echo(f"pyafx: error: {e.format_message()}", err=True)
            sys.exit(e.exit_code)
        except click.exceptions.Abort:
            click.echo("pyafx: aborted", err=True)
            sys.exit(1)
        sys.exit(rv if isinstance(rv, int) else 0)

    def invoke(self, ctx: click.Context):
        debug = bool(ctx.params.get("debug"))
        try:
            return super().invoke(ctx)
        except (click.exceptions.Exit, click.exceptions.Abort, click.ClickException):
            raise
        except ValidationErrors as e:
            if debug:
                traceback.print_exc()
            for err in e.errors:
                click.echo(f"pyafx: {err}", err=True)
            ctx.exit(1)
        except PyafxError as e:
            if debug:
                traceback.print_exc()
            click.echo(f"pyafx: error: {e}", err=True)
            ctx.exit(1)
        except (OSError, MemoryError) as e:
            if debug:
                traceback.print_exc()
            click.echo(f"pyafx: error: {e}", err=True)
            ctx.exit(1)
        except KeyboardInterrupt:
            click.echo("pyafx: interrupted", err=True)
            ctx.exit(130)
        except Exception as e:  # a bug of ours: still one line, details with --debug
            if debug:
                traceback.print_exc()
            click.echo(f"pyafx: internal error: {type(e).__name__}: {e} (run with --debug for the "
                       f"traceback, and please report it)", err=True)
            ctx.exit(1)


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"]})
@debug_option
@click.version_option(package_name="pyafx")
def main(debug: bool) -> None:
    """pyafx — MPEG-4 AFX Amendment 1: MorphShape, DIBR v2 (DepthImageV2,
    SimpleTextureV2, PointTextureV2) and MultiTexture.

    Read, validate, convert and render scenes in MPEG-4 BT and XMT-A, VRML97, X3D
    (classic and XML), glTF.
    """


def _register_plugins() -> None:
    from pyafx.cli import commands

    for register in commands.registrars():
        register(main)


_register_plugins()

if __name__ == "__main__":  # pragma: no cover
    main()
