"""``pyafx info``: summarise a scene file."""

from __future__ import annotations

import json

import click

from pyafx.cli.commands.options import allow_outside_option, load_scene, max_memory_option


def register(main: click.Group) -> None:
    @main.command()
    @click.argument("file", type=click.Path())
    @click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON.")
    @max_memory_option
    @allow_outside_option
    def info(file: str, as_json: bool, allow_outside, max_memory) -> None:
        """Summarise FILE: format, node counts, DEF names, bounds, AFX nodes."""
        from pyafx.cli.commands.summary import summarize

        scene = load_scene(file, allow_outside)
        summary = summarize(scene)     # runs no kernel: DIBR and morph bounds come without one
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
        if summary["animations"]:
            _print_animations(con, summary["animations"])
        if summary["afx"]:
            t = Table("AFX node", "DEF", "parameters", title="AFX Amendment 1 nodes", title_justify="left")
            for a in summary["afx"]:
                params = ", ".join(f"{k}={v}" for k, v in a.items() if k not in ("type", "def"))
                t.add_row(a["type"], a["def"] or "", params)
            con.print(t)
        unk = summary["unknown"]
        if unk["nodes"] or unk["fields"] or unk["routes"]:
            t = Table("kept as written (not drawn, not run)", "count", title="unknown to pyafx",
                      title_justify="left")
            for k, v in unk["nodes"].items():
                t.add_row(f"node {k}", str(v))
            for k, v in unk["fields"].items():
                t.add_row(f"field {k}", str(v))
            for r in unk["routes"]:
                t.add_row(f"ROUTE {r}", "1")
            con.print(t)
        if summary.get("container"):
            _print_container(con, summary["container"])
        for w in summary["warnings"]:
            con.print(f"[yellow]warning[/yellow]: {w}")


def _print_animations(con, anims: list) -> None:
    """Time sensors with the ROUTE chains they drive, weight tracks with their keys."""
    from rich.table import Table

    t = Table("animation", "name", "duration", "drives", title="animations", title_justify="left")
    for a in anims:
        if a["kind"] == "TimeSensor":
            t.add_row("TimeSensor", a["def"] or "", f"{a['cycle_s']:g} s" + (" (loop)" if a["loop"] else ""),
                      "\n".join(a["chains"]) or "(no ROUTE)")
        else:
            how = f"{a['keys']} {a['interpolation']} keys" + (
                ", stored as " + " → ".join(x.split()[0] for x in a["stored_as"]) if a["stored_as"] else "")
            cycle = f" of a {a['cycle_s']:g} s cycle" if a.get("cycle_s") else ""
            t.add_row("weight track", f"{a['animation']}", f"{a['duration_s']:g} s{cycle}",
                      f"{a['target']}.weights ({how})")
    con.print(t)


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
    if c.get("od_targets"):
        t = Table("OD", "ES", "track", "what", title="object descriptors", title_justify="left")
        for d in c["od_targets"]:
            t.add_row(str(d["od"]), str(d.get("es_id", "")), str(d.get("track") or ""),
                      d.get("kind", "") + (f" {d['url']}" if d.get("url") else ""))
        con.print(t)
