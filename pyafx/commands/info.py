"""``pyafx info``: summarise a scene file."""

from __future__ import annotations

import json

import click

from pyafx.cli.commands.options import allow_outside_option, load_scene, max_memory_option


def register(main: click.Group) -> None:
    @main.command()
    @click.argument("file", type=click.Path(dir_okay=False))
    @click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON.")
    @max_memory_option
    @allow_outside_option
    def info(file: str, as_json: bool, allow_outside, max_memory) -> None:
        """Summarise FILE: format, node counts, DEF names, bounds, AFX nodes."""
        from pyafx.cli.commands.summary import summarize

        scene = load_scene(file, allow_outside)
        summary = summarize(scene)
        if as_json:
            click.echo(json.dumps(summary, indent=2))
            return
        from rich.console import Console
        from rich.table import Table

        con = Console()
        fmt = summary["format"]
        if summary.get("container"):   # a binary container holding a scene (MP4: BIFS, BT's binary form)
            fmt = f"{summary['container']['format']} (BIFS)"
        con.print(f"[bold]{file}[/bold]  format [cyan]{fmt}[/cyan], "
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
    """Streams of an MP4 file: kind, access units and their times, BIFS configuration."""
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
