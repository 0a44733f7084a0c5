"""The ``pyafx`` command.

Every error is one clear line on stderr and exit status 1 (2 for usage
errors); a Python traceback appears only with ``--debug``. Subcommands beyond
the core ones live in :mod:`pyafx.commands` (one module per capability).
"""

from __future__ import annotations

import json
import sys
import traceback
import warnings
from contextlib import contextmanager
from pathlib import Path

import click

from .errors import PyafxError, ValidationErrors


class _Group(click.Group):
    """Turns every failure into one line on stderr and a non-zero exit."""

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
@click.option("--debug", is_flag=True, help="Show Python tracebacks on errors.")
@click.version_option(package_name="pyafx")
def main(debug: bool) -> None:
    """pyafx — MPEG-4 AFX Amendment 1: MorphShape, DIBR v2 (DepthImageV2,
    SimpleTextureV2, PointTextureV2) and MultiTexture.

    Read, validate, convert and render scenes in MPEG-4 BT, VRML97 and X3D.
    """


allow_outside_option = click.option(
    "--allow-outside", is_flag=True,
    help="Let the scene read files outside its own folder tree (never the network).")


@contextmanager
def reported_warnings(also=None):
    """Collect Python warnings raised inside the block; on success print each distinct
    message once as ``warning: ...`` on stderr (not Python's ``file:line: UserWarning``
    form). ``also`` — a callable returning more messages (e.g. ``scene.warnings``) —
    is merged in, without duplicates."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        yield
    seen: list[str] = []
    for msg in [str(w.message) for w in caught] + list(also() if also else []):
        if msg not in seen:
            seen.append(msg)
            click.echo(f"warning: {msg}", err=True)


def load_scene(path: str, allow_outside: bool = False):
    """Load a scene for a command (errors propagate as PyafxError)."""
    from . import load

    return load(path, allow_outside=allow_outside)


@main.command()
@click.argument("file", type=click.Path(dir_okay=False))
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON.")
@allow_outside_option
def info(file: str, as_json: bool, allow_outside: bool) -> None:
    """Summarise FILE: format, node counts, DEF names, bounds, AFX nodes."""
    from .summary import summarize

    scene = load_scene(file, allow_outside)
    summary = summarize(scene)
    if as_json:
        click.echo(json.dumps(summary, indent=2))
        return
    from rich.console import Console
    from rich.table import Table

    con = Console()
    con.print(f"[bold]{file}[/bold]  format [cyan]{summary['format']}[/cyan], "
              f"{summary['total_nodes']} nodes, {summary['routes']} routes, "
              f"{summary['commands']} timed commands")
    if summary["bounds"]:
        lo, hi = summary["bounds"]
        con.print("bounds  " + " ".join(f"{v:.4g}" for v in lo) + "  ..  " + " ".join(f"{v:.4g}" for v in hi))
    if summary["defs"]:
        con.print("DEF     " + ", ".join(summary["defs"]))
    t = Table("node", "count", title="nodes by type", title_justify="left")
    for k, v in summary["nodes"].items():
        t.add_row(k, str(v))
    con.print(t)
    if summary["afx"]:
        t = Table("AFX node", "DEF", "parameters", title="AFX Amendment 1 nodes", title_justify="left")
        for a in summary["afx"]:
            params = ", ".join(f"{k}={v}" for k, v in a.items() if k not in ("type", "def"))
            t.add_row(a["type"], a["def"] or "", params)
        con.print(t)
    if summary.get("container"):
        _print_container(con, summary["container"])
    for w in summary["warnings"]:
        con.print(f"[yellow]warning[/yellow]: {w}")


def _print_container(con, c: dict) -> None:
    """Streams of an MP4 file: kind, access units and their times."""
    from rich.table import Table

    if c.get("profiles"):
        con.print("profiles  " + ", ".join(f"{k} 0x{v:02X}" for k, v in c["profiles"].items()))
    t = Table("track", "kind", "AUs", "times (ms)", "bytes", "config", title=f"{c['format']} streams",
              title_justify="left")
    for s in c["streams"]:
        times = s["au_times_ms"]
        shown = ", ".join(f"{x:g}" for x in times[:8]) + (f", ... ({len(times)})" if len(times) > 8 else "")
        b = s.get("bifs")
        cfg = (f"BIFS v{b['version']}, nodeIDbits {b['nodeIDbits']}, routeIDbits {b['routeIDbits']}"
               if b else "")
        t.add_row(str(s["track"]), f"{s['kind']} ({s['handler']})", str(s["access_units"]), shown,
                  str(s["bytes"]), cfg)
    con.print(t)


@main.command()
@click.argument("file", type=click.Path(dir_okay=False))
@allow_outside_option
def validate(file: str, allow_outside: bool) -> None:
    """Check FILE against every rule of the standard; print 'ok' or each problem."""
    from .scene.validate import check

    scene = load_scene(file, allow_outside)
    rep = check(scene, allow_outside=allow_outside)
    for w in rep.warnings:
        click.echo(f"warning: {w}", err=True)
    if rep.errors:
        for e in rep.errors:
            click.echo(str(e))
        click.echo(f"{len(rep.errors)} problem(s)", err=True)
        sys.exit(1)
    click.echo("ok")


@main.command()
@click.argument("input", type=click.Path(dir_okay=False))
@click.argument("output", type=click.Path(dir_okay=False))
@allow_outside_option
def convert(input: str, output: str, allow_outside: bool) -> None:
    """Convert INPUT to OUTPUT; formats from the extensions (.bt .wrl .x3dv ...)."""
    from . import dump
    from .formats import format_from_path

    format_from_path(output)  # refuse unknown extensions before any work
    scene = load_scene(input, allow_outside)
    with reported_warnings():
        dump(scene, output, allow_outside=allow_outside)
    click.echo(f"wrote {output}")


@main.command()
@click.option("-o", "--output", "out_dir", default="pyafx-demo", show_default=True,
              type=click.Path(file_okay=False), help="Folder for the demo's outputs.")
@click.option("--no-gallery", is_flag=True, help="Skip rendering the gallery.")
def demo(out_dir: str, no_gallery: bool) -> None:
    """Run the built-in examples: parse, validate, write them back out, render a gallery."""
    from .demo import run_demo

    run_demo(Path(out_dir), gallery=not no_gallery)


def _register_plugins() -> None:
    from . import commands

    for register in commands.registrars():
        register(main)


_register_plugins()

if __name__ == "__main__":  # pragma: no cover
    main()
