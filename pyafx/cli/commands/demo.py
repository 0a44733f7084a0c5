"""``pyafx demo``: run the bundled examples end to end.

For every example scene: parse, validate, summarise, and write it back out in
each text format (BT, VRML97, X3D classic), checking that what is written reads
back with identical values. Later stages (rendering, morph evaluation) add their
outputs through :data:`STAGES`.
"""

from __future__ import annotations

import shutil
import sys
import time
import warnings
from pathlib import Path
from typing import Callable

import click

from pyafx import dump, load, loads
from pyafx.examples import EXAMPLES_DIR
from pyafx.scene.validate import check
from pyafx.cli.commands.summary import summarize

#: Extra demo stages: f(out_dir: Path, console) -> list of (label, path) outputs.
STAGES: list[Callable] = []


def example_files() -> list[Path]:
    """The bundled example scenes, sorted."""
    return sorted(p for p in EXAMPLES_DIR.iterdir() if p.suffix in (".bt", ".wrl", ".x3dv", ".glb", ".mp4"))


def run_demo(out_dir: Path, gallery: bool = True) -> list[dict]:
    """Run the demo, writing into ``out_dir``; returns one result row per example."""
    from rich.console import Console
    from rich.table import Table

    # piped or logged: wide enough that the example names are not cut
    con = Console() if sys.stdout.isatty() else Console(width=140)
    out_dir.mkdir(parents=True, exist_ok=True)
    # The written scenes reference the examples' images by relative URL: copy them along.
    for p in EXAMPLES_DIR.iterdir():
        if p.suffix.lower() in (".png", ".jpg", ".jpeg"):
            shutil.copy2(p, out_dir / p.name)
    rows = []
    table = Table("example", "format", "nodes", "AFX nodes", "valid",
                  "written back as, read again (= same values)",
                  title="pyafx demo: parse, validate, write back", title_justify="left")
    for path in example_files():
        t0 = time.perf_counter()
        scene = load(path)
        rep = check(scene)
        summary = summarize(scene)
        afx = ", ".join(sorted({a["type"] for a in summary["afx"]})) or "-"
        written = []
        for fmt, ext in (("bt", ".bt"), ("wrl", ".wrl"), ("x3dv", ".x3dv"), ("mp4", ".mp4")):
            # binary examples get their own names: morph_anim.mp4 must not overwrite
            # what morph_anim.bt wrote
            stem = path.stem if path.suffix in (".bt", ".wrl", ".x3dv") else f"{path.stem}_{path.suffix[1:]}"
            target = out_dir / f"{stem}{ext}"
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                dump(scene, target, fmt)
            # (MP4: pyafx's BIFS writer, read back by its BIFS decoder)
            again = load(target) if fmt == "mp4" else loads(target.read_text(), fmt, filename=str(target))
            # VRML and X3D cannot hold timed commands or glTF weight tracks (the writer
            # warns): there the graph must come back, not the animation
            timed = scene.commands or scene.weight_tracks
            same = again == scene if not (timed and fmt not in ("bt", "mp4")) else _same_graph(again, scene)
            written.append(f"{ext} {'=' if same else '≠'}{' (not animated)' if caught else ''}")
            if not same:
                raise RuntimeError(f"round trip of {path.name} through {fmt} changed values")
        rows.append({"example": path.name, "valid": rep.ok, "errors": [str(e) for e in rep.errors],
                     "seconds": time.perf_counter() - t0})
        table.add_row(path.name, summary["format"], str(summary["total_nodes"]), afx,
                      "[green]ok[/green]" if rep.ok else f"[red]{len(rep.errors)} problem(s)[/red]",
                      "  ".join(written))
    con.print(table)
    stages = list(STAGES)
    if gallery:
        from pyafx.cli.commands.gallery import run_gallery

        stages.insert(0, run_gallery)
    from pyafx.cli.commands.compile_notice import KERNELS, compile_notice

    every_kernel = [m for mods in KERNELS.values() for m in mods] + ["pyafx.draw.capture", "pyafx.drawables.texture"]
    for stage in stages:
        # each stage says what it does in words (its ``description``), and the gallery
        # names each picture as it renders it
        con.print((getattr(stage, "description", None) or getattr(stage, "__name__", "a demo stage")) + " ...")
        with compile_notice(every_kernel if stage is stages[0] else ()):
            outputs = stage(out_dir, con)
        for label, p in outputs:
            con.print(f"  {label}: {p}")
    con.print(f"outputs in [bold]{out_dir}[/bold]")
    return rows


def _same_graph(a, b) -> bool:
    """Equality of scene graphs only (formats without timed commands drop them)."""
    from pyafx.scene.node import nodes_equal

    return len(a.roots) == len(b.roots) and all(nodes_equal(x, y) for x, y in zip(a.roots, b.roots))


def register(main: click.Group) -> None:
    @main.command()
    @click.option("-o", "--output", "out_dir", default="pyafx-demo", show_default=True,
                  type=click.Path(file_okay=False), help="Folder for the demo's outputs.")
    @click.option("--no-gallery", is_flag=True, help="Skip rendering the gallery.")
    def demo(out_dir: str, no_gallery: bool) -> None:
        """Run the built-in examples: parse, validate, write them back out, render a gallery."""
        run_demo(Path(out_dir), gallery=not no_gallery)
