"""Corpus report: load, validate, convert and render every scene under some folders.

Usage::

    python tools/corpus.py DIR... [--timeout 30] [--no-render] [--no-roundtrip]
                                  [--size 32x24] [--out report.md] [--json results.json]
                                  [--limit N] [--title TITLE]

Each scene file (``.bt .wrl .wrl.gz .wrz .x3dv .x3dv.gz .x3dvz .x3d .xmt``) goes through:

1. **load** — parse liberally, as every command does by default (unknown nodes and
   fields kept with a warning; ``allow_outside`` off: the scene's own folder tree);
2. **validate** — :func:`pyafx.check`, every error counted (kept unknowns are errors);
3. **round trip** — write it as BT, VRML97 and X3D classic (and X3D XML for ``.x3d``
   files) and read each back. In the file's own dialect the whole scene must come
   back equal (graph, ROUTEs, timed commands); in the others, what that dialect can
   hold (graph and ROUTEs: VRML and X3D have no timed commands);
4. **render** — a small image (default 64×48) with the default camera.

The warnings every file raised are counted by kind (their places and numbers taken
out, :func:`construct`).

Every file runs in a worker process with a time limit and a memory limit, so a
hang or a crash is a row of the report, never the end of the run. The report is
a Markdown table of outcomes and the failure reasons ranked by file count, then
every file that did not pass with its first failure.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import resource
import shlex
import sys
import time
import traceback
import warnings
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tools"))

from reasons import construct, reason  # noqa: E402

SUFFIXES = (".bt", ".wrl", ".wrl.gz", ".wrz", ".x3dv", ".x3dv.gz", ".x3dvz", ".x3d", ".xmt")
STAGES = ("load", "validate", "roundtrip", "render")
MEMORY_LIMIT_BYTES = 3 * 1024**3
RENDER_SIZE = (64, 48)


def scene_files(folders: list[Path]) -> list[Path]:
    """Every scene file under ``folders``, sorted."""
    out = []
    for d in folders:
        if d.is_file():
            out.append(d)
            continue
        for p in d.rglob("*"):
            if p.is_file() and p.name.lower().endswith(SUFFIXES):
                out.append(p)
    return sorted({p.resolve() for p in out})





def _graph_equal(a, b) -> bool:
    from pyafx.scene.scene import Scene

    return Scene(roots=a.roots, routes=a.routes) == Scene(roots=b.roots, routes=b.routes)


def _own_format(path: Path, scene) -> str:
    """The codec that wrote the file: X3D XML and XMT are read into the classic scene model."""
    name = path.name.lower()
    if name.endswith(".x3d"):
        return "x3d"
    if name.endswith(".xmt"):
        return "xmt"
    return scene.format


def run_one(path: Path, render: bool = True, roundtrip: bool = True) -> dict:
    """Every stage on one file; the result row."""
    import pyafx

    row: dict = {"file": str(path), "stages": {}, "warnings": []}
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            scene = pyafx.load(path)
        except Exception as exc:  # noqa: BLE001 -- the report lists it
            row["stages"]["load"] = reason(exc)
            row["crash"] = not isinstance(exc, pyafx.PyafxError)
            if row["crash"]:
                row["traceback"] = traceback.format_exc(limit=6)
            row["seconds"] = time.perf_counter() - t0
            return row
        row["format"] = scene.format
        row["stages"]["load"] = "ok"
        try:
            rep = pyafx.check(scene)
            row["stages"]["validate"] = "ok" if not rep.errors else \
                f"ValidationError: {rep.errors[0]}" + (f" (+{len(rep.errors) - 1} more)" if len(rep.errors) > 1 else "")
        except Exception as exc:  # noqa: BLE001
            row["stages"]["validate"] = reason(exc)
            row["crash"] = True
            row["traceback"] = traceback.format_exc(limit=6)
        trips = {}
        own = _own_format(path, scene)
        row["own_format"] = own
        formats = ("bt", "wrl", "x3dv") + ((own,) if own not in ("bt", "wrl", "x3dv") else ())
        for fmt in formats if roundtrip else ():
            try:
                with warnings.catch_warnings():   # a writer's notes are not the file's warnings
                    warnings.simplefilter("ignore")
                    text = pyafx.dumps(scene, fmt)
                again = pyafx.loads(text, fmt, filename=str(path))
                same = again == scene if fmt == own else _graph_equal(again, scene)
                trips[fmt] = "ok" if same else "values differ after the round trip"
            except Exception as exc:  # noqa: BLE001
                trips[fmt] = reason(exc)
                if not isinstance(exc, pyafx.PyafxError):
                    row["crash"] = True
                    row["traceback"] = traceback.format_exc(limit=6)
        row["roundtrip_by_format"] = trips
        bad = [f"{f}: {r}" for f, r in trips.items() if r != "ok"]
        if roundtrip:
            row["stages"]["roundtrip"] = "ok" if not bad else "; ".join(bad)
        if render:
            try:
                img = pyafx.render(scene, size=RENDER_SIZE)
                row["stages"]["render"] = "ok" if img.shape[:2] == RENDER_SIZE[::-1] else "wrong size"
            except Exception as exc:  # noqa: BLE001
                row["stages"]["render"] = reason(exc)
                if not isinstance(exc, pyafx.PyafxError):
                    row["crash"] = True
                    row["traceback"] = traceback.format_exc(limit=6)
        row["warnings"] = sorted({str(w.message).splitlines()[0][:200] for w in caught}
                                 | {m.splitlines()[0][:200] for m in scene.warnings})
    row["seconds"] = time.perf_counter() - t0
    return row


def _worker(conn, render: bool, roundtrip: bool = True, size=None) -> None:
    global RENDER_SIZE
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT_BYTES, MEMORY_LIMIT_BYTES))
    import pyafx  # noqa: F401  (import once, before the first file)

    if size:
        RENDER_SIZE = tuple(size)
    while True:
        path = conn.recv()
        if path is None:
            return
        this_render = render
        if isinstance(path, (tuple, list)):   # (path, render this one?)
            path, this_render = path
        try:
            conn.send(run_one(Path(path), this_render, roundtrip))
        except MemoryError:
            conn.send({"file": path, "stages": {"load": "MemoryError: over the memory limit"},
                       "crash": True})


class Runner:
    """A worker process fed one file at a time; killed and restarted on a timeout."""

    def __init__(self, timeout_s: float, render: bool, roundtrip: bool = True, size=None):
        self.timeout_s = timeout_s
        self.render = render
        self.roundtrip = roundtrip
        self.size = size
        self.ctx = mp.get_context("spawn")
        self.proc = None

    def _start(self):
        self.conn, child = self.ctx.Pipe()
        self.proc = self.ctx.Process(target=_worker, args=(child, self.render, self.roundtrip, self.size),
                                     daemon=True)
        self.proc.start()

    def run(self, path: Path, render: bool | None = None) -> dict:
        """One file's row; ``render`` overrides the runner's choice for this file."""
        if self.proc is None or not self.proc.is_alive():
            self._start()
            # the first import of pyafx (numba) is not the file's time
            self.conn.send(str(ROOT / "pyafx" / "examples" / "ifs.bt"))
            self.conn.poll(300)
            self.conn.recv()
        self.conn.send((str(path), self.render if render is None else render))
        if self.conn.poll(self.timeout_s):
            try:
                return self.conn.recv()
            except EOFError:
                pass
            self.proc = None
            return {"file": str(path), "stages": {"load": "crash: the worker process died"}, "crash": True}
        self.proc.kill()
        self.proc.join()
        self.proc = None
        return {"file": str(path), "stages": {"load": f"timeout: over {self.timeout_s:g} s"}, "timeout": True}

    def close(self):
        if self.proc is not None and self.proc.is_alive():
            self.conn.send(None)
            self.proc.join(5)


def outcome(row: dict) -> str:
    """``'ok'`` or the first stage that failed."""
    for s in STAGES:
        r = row["stages"].get(s)
        if r is not None and r != "ok":
            return s
    return "ok"


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def warning_kinds(rows: list[dict]) -> Counter:
    """Warning kinds (:func:`construct` of each message) → the number of files that raised one."""
    kinds: Counter = Counter()
    for row in rows:
        for k in {construct("warning: " + w) for w in row.get("warnings", [])}:
            kinds[k.removeprefix("warning: ")] += 1
    return kinds


def report(rows: list[dict], folders: list[Path], title: str | None = None,
           command: str | None = None) -> str:
    n = len(rows)
    loaded = sum(row["stages"].get("load") == "ok" for row in rows)
    valid = sum(row["stages"].get("validate") == "ok" for row in rows)
    trip = sum(row["stages"].get("roundtrip") == "ok" for row in rows)
    own = sum(row.get("roundtrip_by_format", {}).get(row.get("format", ""), "") == "ok" for row in rows)
    rendered = sum(row["stages"].get("render") == "ok" for row in rows)
    rendered_any = sum("render" in row["stages"] for row in rows)
    crashes = sum(bool(row.get("crash")) for row in rows)
    timeouts = sum(bool(row.get("timeout")) for row in rows)

    def pct(k):
        return f"{k} ({100 * k / n:.1f}%)" if n else "0"

    own = sum(row.get("roundtrip_by_format", {}).get(row.get("own_format", row.get("format", "")), "") == "ok"
              for row in rows)
    tripped = any("roundtrip" in row["stages"] for row in rows)
    lines = [f"# Corpus report: {title or ', '.join(Path(f).resolve().name for f in folders)}", ""]
    if command:
        lines += [f"Made with `{command}`.", ""]
    lines += [f"{n} scene files.", "",
              "| stage | files passing |", "|---|---|",
              f"| load | {pct(loaded)} |"]
    if tripped:
        lines.append(f"| load + round trip in its own dialect (equal values) | {pct(own)} |")
    lines.append(f"| validate (no error) | {pct(valid)} |")
    if tripped:
        lines.append(f"| round trip BT + VRML97 + X3D | {pct(trip)} |")
    if rendered_any == loaded:
        lines.append(f"| render {RENDER_SIZE[0]}×{RENDER_SIZE[1]} | {pct(rendered)} |")
    elif rendered_any:
        lines.append(f"| render {RENDER_SIZE[0]}×{RENDER_SIZE[1]} (a sample: {rendered_any} of the files that "
                     f"loaded) | {rendered} ({100 * rendered / rendered_any:.1f}% of the sample) |")
    retried = sum(bool(row.get("retried")) for row in rows)
    lines += [f"| crashes (an exception that is not pyafx's own) | {crashes} |",
              f"| timeouts | {timeouts} |"]
    if retried:
        lines.append(f"| files over the time limit once, run again with a longer one | {retried} |")
    lines.append("")
    by_ext = Counter()
    ok_ext = Counter()
    for row in rows:
        ext = "".join(Path(row["file"]).suffixes[-2:]) if row["file"].endswith(".gz") else Path(row["file"]).suffix
        by_ext[ext] += 1
        ok_ext[ext] += row["stages"].get("load") == "ok"
    lines += ["| extension | files | loaded |", "|---|---|---|"]
    lines += [f"| {e} | {c} | {ok_ext[e]} |" for e, c in sorted(by_ext.items())]
    lines.append("")
    kinds = warning_kinds(rows)
    if kinds:
        lines += ["## Warnings by kind (files raising each)", "", "| files | warning |", "|---|---|"]
        lines += [f"| {c} | {_cell(k)} |" for k, c in sorted(kinds.items(), key=lambda kv: (-kv[1], kv[0]))]
        lines.append("")
    for stage in STAGES:
        counts = Counter()
        for row in rows:
            r = row["stages"].get(stage)
            if r is None or r == "ok":
                continue
            if stage == "roundtrip":
                parts = [v for v in row.get("roundtrip_by_format", {}).values() if v != "ok"]
            else:
                parts = [r]
            for c in {construct(p) for p in parts}:
                counts[c] += 1
        if counts:
            lines += [f"## {stage}: failure reasons by file count", "", "| files | reason |", "|---|---|"]
            lines += [f"| {c} | {_cell(r)} |" for r, c in counts.most_common()]
            lines.append("")
    lines += ["## Every file that did not pass", "", "| file | first failure | reason |", "|---|---|---|"]
    common = os.path.commonpath([r["file"] for r in rows]) if rows else ""
    for row in rows:
        o = outcome(row)
        if o == "ok":
            continue
        name = os.path.relpath(row["file"], common) if common else row["file"]
        lines.append(f"| {name} | {o} | {_cell(row['stages'][o][:300])} |")
    text = "\n".join(lines) + "\n"
    # files are named from their folder's parent, so the report does not carry this machine's paths
    for f in folders:
        text = text.replace(str(Path(f).resolve().parent) + "/", "")
    return text


def _report_again(args, argv) -> int:
    """The report of a run from its saved rows (the command shown is the run's own)."""
    data = json.loads(args.from_json.read_text(encoding="utf-8"))
    rows = data
    command = args.command
    if rows and "render" in rows[0]["stages"] and args.size:
        global RENDER_SIZE
        RENDER_SIZE = tuple(int(v) for v in args.size.lower().split("x"))
    text = report(rows, args.folders, args.title, command)
    if args.out:
        args.out.write_text(text, encoding="utf-8")
    else:
        print(text)
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="Load, validate, convert and render every scene under DIR...")
    ap.add_argument("folders", nargs="+", type=Path)
    ap.add_argument("--timeout", type=float, default=30.0, help="seconds per file (default 30)")
    ap.add_argument("--no-render", action="store_true")
    ap.add_argument("--out", type=Path, help="write the Markdown report here (default: stdout)")
    ap.add_argument("--json", type=Path, help="write every row as JSON here")
    ap.add_argument("--limit", type=int, help="only the first N files")
    ap.add_argument("--no-roundtrip", action="store_true", help="skip the round trips (stage 3)")
    ap.add_argument("--size", default=None, help="render size WxH (default 64x48)")
    ap.add_argument("--title", default=None, help="the report's title (default: the folder names)")
    ap.add_argument("--retry-timeout", type=float, default=None, metavar="SECONDS",
                    help="run a file that timed out once more with this limit (a busy machine)")
    ap.add_argument("--render-every", type=int, default=1, metavar="N",
                    help="render only every Nth file (a sample, for a large corpus on a busy machine)")
    ap.add_argument("--from-json", type=Path, default=None,
                    help="write the report from the rows a run saved with --json (no file is read again)")
    ap.add_argument("--command", default=None, help="with --from-json: the run's command line, for the report")
    args = ap.parse_args(argv)
    if args.from_json:
        return _report_again(args, argv)
    size = tuple(int(v) for v in args.size.lower().split("x")) if args.size else None
    if size:
        global RENDER_SIZE
        RENDER_SIZE = size
    files = scene_files(args.folders)[: args.limit]
    runner = Runner(args.timeout, not args.no_render, not args.no_roundtrip, size)
    rows = []
    try:
        for i, f in enumerate(files, 1):
            render = None if (i - 1) % args.render_every == 0 else False
            row = runner.run(f, render=render)
            if row.get("timeout") and args.retry_timeout:
                # a busy shared machine can stall one file: once more with a longer limit,
                # and only a second timeout is reported (as a timeout)
                limit, runner.timeout_s = runner.timeout_s, args.retry_timeout
                row = runner.run(f, render=render)
                runner.timeout_s = limit
                row["retried"] = True
            rows.append(row)
            print(f"[{i}/{len(files)}] {outcome(row):9s} {f}", file=sys.stderr)
    finally:
        runner.close()
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1), encoding="utf-8")
    # the folders by their own names: the report must not point outside the repository
    shown = [Path(a).name if (Path(a).is_absolute() or a.startswith("..")) and Path(a).exists() else a
             for a in (argv or sys.argv[1:])]
    text = report(rows, args.folders, args.title, "python tools/corpus.py " + shlex.join(shown))
    if args.out:
        args.out.write_text(text, encoding="utf-8")
    else:
        print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
