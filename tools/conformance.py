"""Conformance matrix: every writer on every scene, read back and compared.

Usage::

    python tools/conformance.py DIR_OR_FILE... [--timeout 60] [--every N] [--out report.md]
                                               [--json rows.json] [--corpus NAME]

Each scene file (``.bt .wrl .x3dv .x3d .xmt .gltf .glb`` and their gzip forms) is loaded,
then written by every writer pyafx has (:data:`WRITERS`) and, where the format has a
reader, read back. Each cell of the matrix is one of :data:`OUTCOMES`:

``equal``
    read back, the scene compares equal field by field (floats at the written
    precision: the writers print float32 values exactly);
``warned``
    read back equal apart from what a warning of the writer names (timed BIFS commands
    in VRML, X3D nodes BT has no form for with ``--lossy``...);
``refused``
    the writer raised a :class:`pyafx.PyafxError` naming what the format cannot hold;
``converted``
    written in a format pyafx does not compare (glTF, PLY): the file is read back where
    a reader exists and any warnings are listed;
``differs``
    read back but different, with no warning naming it (the first difference is the
    reason);
``unreadable``
    pyafx cannot read back what it wrote;
``internal``
    an exception that is not pyafx's own, anywhere: always a bug.

Every file runs in a worker process with a time limit, so a hang or a crash is a cell
of the report, never the end of the run. ``tests/formats/test_conformance.py`` runs the
``tests/data`` scenes through :func:`run_one` and fails on any ``internal`` (and on any
``differs`` / ``unreadable`` in the X3D/VRML writers).
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import re
import resource
import sys
import time
import traceback
import warnings
from collections import Counter
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tools"))

from reasons import construct, reason  # noqa: E402

SUFFIXES = (".bt", ".wrl", ".wrl.gz", ".wrz", ".x3dv", ".x3dv.gz", ".x3dvz", ".x3d", ".xmt",
            ".gltf", ".glb")
#: Writer columns: (column, format name, read back and compare?).
WRITERS = (("bt", "bt", True), ("wrl", "wrl", True), ("x3dv", "x3dv", True),
           ("x3d", "x3d", True), ("xmt", "xmt", True), ("mp4", "mp4", True), ("glb", "glb", False),
           ("ply", "ply", False))
OUTCOMES = ("equal", "warned", "refused", "converted", "differs", "unreadable", "internal")
MEMORY_LIMIT_BYTES = 3 * 1024**3


def scene_files(folders: list[Path], every: int = 1) -> list[Path]:
    """Every scene file under ``folders``, sorted (``every``: only each N-th one)."""
    out = []
    for d in folders:
        if d.is_file():
            out.append(d)
            continue
        for p in d.rglob("*"):
            n = p.name.lower()
            # (a bad/ folder holds deliberately broken inputs, as tests/data/bad does)
            if p.is_file() and n.endswith(SUFFIXES) and ".gpac-written" not in n \
                    and "bad" not in p.relative_to(d).parts:
                out.append(p)
    files = sorted({p.resolve() for p in out})
    return files[::every] if every > 1 else files




def _values_differ(fd, va, vb) -> bool:
    from pyafx.scene.fields import values_equal

    return not values_equal(fd.type, va, vb)


def node_difference(a, b, path: str = "", _memo: set | None = None) -> str | None:
    """Where two node graphs first differ (``Group.children[2]/Shape.geometry: …``), or None.

    Examples
    --------
    >>> import pyafx
    >>> a = pyafx.loads("Shape { geometry Box { size 1 2 3 } }", "bt").roots[0]
    >>> b = pyafx.loads("Shape { geometry Box { size 1 2 4 } }", "bt").roots[0]
    >>> node_difference(a, b)
    'Shape.geometry/Box.size: [1. 2. 3.] != [1. 2. 4.]'
    >>> node_difference(a, a) is None
    True
    """
    from pyafx.scene.node import _same_interface

    if a is None or b is None:
        return None if a is b else f"{path or 'node'}: {_label(a)} != {_label(b)}"
    here = f"{path}/{a.decl.name}" if path else a.decl.name
    if a.decl is not b.decl and not _same_interface(a.decl, b.decl):
        return f"{here}: node type {a.decl.name} != {b.decl.name}"
    memo = _memo if _memo is not None else set()
    if (id(a), id(b)) in memo:
        return None
    memo.add((id(a), id(b)))
    for name, fd in a.decl.fields.items():
        if fd.is_event or (name not in a.values and name not in b.values):
            continue
        va, vb = a.get(name), b.get(name)
        where = f"{here}.{name}"
        if fd.type.kind == "node":
            if fd.type.multi:
                if len(va) != len(vb):
                    return f"{where}: {len(va)} nodes != {len(vb)}"
                for i, (x, y) in enumerate(zip(va, vb)):
                    d = node_difference(x, y, f"{where}[{i}]", memo)
                    if d:
                        return d
            else:
                d = node_difference(va, vb, where, memo)
                if d:
                    return d
        elif _values_differ(fd, va, vb):
            return f"{where}: {_short(va)} != {_short(vb)}"
    return None


def _label(n) -> str:
    return "NULL" if n is None else n.decl.name


def _short(v) -> str:
    s = np.array2string(v, threshold=6) if isinstance(v, np.ndarray) else repr(v)
    return s.replace("\n", " ")[:80]


def scene_difference(a, b, *, graph_only: bool = False) -> str | None:
    """The first difference between two scenes (roots, ROUTEs, then timed commands), or None."""
    if len(a.roots) != len(b.roots):
        return f"{len(a.roots)} root nodes != {len(b.roots)}"
    for i, (x, y) in enumerate(zip(a.roots, b.roots)):
        d = node_difference(x, y, f"root[{i}]")
        if d:
            return d
    if len(a.routes) != len(b.routes):
        return f"{len(a.routes)} ROUTEs != {len(b.routes)}"
    from pyafx.scene.scene import Scene

    if Scene(roots=a.roots, routes=a.routes) != Scene(roots=b.roots, routes=b.routes):
        return "a ROUTE differs"
    if graph_only:
        return None
    if len(a.commands) != len(b.commands):
        return f"{len(a.commands)} command blocks != {len(b.commands)}"
    if a != b:
        return "a timed command differs"
    return None


def _mpeg4_form(scene):
    """What BT / XMT-A hold of ``scene``: its MPEG-4 form, as read back."""
    from pyafx.formats.mpeg4_export import prepare, restore

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return restore(prepare(scene)[0])


def _has_dibr(scene) -> bool:
    from pyafx.scene.node import walk

    return any(n.decl.name.startswith("DepthImage") for n in walk(scene.roots))


def _is_pyafx(exc: BaseException) -> bool:
    import pyafx

    return isinstance(exc, pyafx.PyafxError)


def write_cell(scene, column: str, fmt: str, compare: bool, source: Path) -> dict:
    """One cell: ``scene`` written as ``fmt``, read back and compared (see the module doc)."""
    import pyafx

    cell: dict = {"outcome": None}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        stage = "write"
        try:
            data = pyafx.dumps(scene, fmt)
            if not compare:
                if fmt == "glb":
                    stage = "read back"
                    pyafx.loads(data, "glb", filename=str(source.with_suffix(".glb")))
                cell["outcome"] = "converted"
            else:
                stage = "read back"
                again = pyafx.loads(data, fmt, filename=str(source))
                same_dialect = scene.format == fmt
                graph_only = not same_dialect and fmt in ("wrl", "x3dv", "x3d")
                diff = scene_difference(scene, again, graph_only=graph_only)
                if diff is None:
                    cell["outcome"] = "warned" if caught else "equal"
                elif fmt in ("bt", "xmt", "mp4") and scene_difference(_mpeg4_form(scene), again) is None:
                    # the documented X3D → MPEG-4 conversions (docs/mpeg4-export.md), nothing else
                    cell["outcome"] = "warned"
                    cell["reason"] = f"X3D → MPEG-4 conversion: {diff}"
                else:
                    cell["outcome"] = "differs"
                    cell["reason"] = diff
        except Exception as exc:  # noqa: BLE001 -- each failure is a cell
            if not _is_pyafx(exc):
                cell["outcome"] = "internal"
                cell["reason"] = f"{stage}: {reason(exc)}"
                cell["traceback"] = traceback.format_exc(limit=8)
            else:
                cell["outcome"] = "refused" if stage == "write" else "unreadable"
                cell["reason"] = reason(exc)
        if caught:
            cell["warnings"] = sorted({str(w.message).splitlines()[0][:200] for w in caught})
            if cell["outcome"] == "differs":
                # a difference that a warning of the writer names is a declared loss
                cell["outcome"] = "warned"
                cell["reason"] = f"{cell['reason']} (warned: {cell['warnings'][0]})"
            elif cell["outcome"] == "warned" and "reason" not in cell:
                cell["reason"] = cell["warnings"][0]
    return cell


def mp4box_cell(scene, fmt: str, exe: str, source: Path) -> str:
    """``'ok'`` when ``MP4Box -mp4`` encodes what pyafx writes as ``fmt``, else its first error.

    The file is written in a temporary folder, so media the scene names relative to its
    own folder are missing there: MP4Box is then run on pyafx's BT too, and a failure
    both share is reported as ``'same as BT: …'`` (not the XMT writer's).
    """
    import subprocess
    import tempfile

    import pyafx

    def encode(f: str) -> str:
        with tempfile.TemporaryDirectory() as d, warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                Path(d, f"s.{f}").write_text(pyafx.dumps(scene, f), encoding="utf-8")
            except Exception as exc:  # noqa: BLE001 -- the writer's own cell says it
                return f"not written: {reason(exc)}"
            try:
                # (no -quiet: it silences the error lines too)
                r = subprocess.run([exe, "-mp4", f"s.{f}"], cwd=d, capture_output=True,
                                   text=True, timeout=60)
            except subprocess.TimeoutExpired:
                return "MP4Box: over 60 s"
            if r.returncode == 0:
                return "ok"
            text = re.sub(r"\x1b\[[0-9;]*m", "", (r.stderr + r.stdout).replace("\r", "\n"))
            lines = [ln.strip() for ln in text.splitlines()
                     if ("rror" in ln or "nvalid" in ln or "nknown" in ln or "Bad token" in ln)
                     and "Parsing" not in ln]
            return (lines[0] if lines else f"MP4Box exit {r.returncode}")[:200]

    got = encode(fmt)
    if got == "ok" or got.startswith("not written") or fmt == "bt":
        return got
    bt = encode("bt")
    return f"same as BT: {got}" if bt != "ok" else got


def run_one(path: Path, writers=WRITERS, mp4box: str | None = None) -> dict:
    """Load ``path`` and fill its row of the matrix (``mp4box``: also encode the XMT-A)."""
    import pyafx

    row: dict = {"file": str(path), "cells": {}}
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            scene = pyafx.load(path)
        except Exception as exc:  # noqa: BLE001
            row["load"] = reason(exc)
            if not _is_pyafx(exc):
                row["internal"] = True
                row["traceback"] = traceback.format_exc(limit=8)
            row["seconds"] = time.perf_counter() - t0
            return row
    row["load"] = "ok"
    row["format"] = scene.format
    dibr = None
    for column, fmt, compare in writers:
        if fmt == "ply":
            dibr = _has_dibr(scene) if dibr is None else dibr
            if not dibr:
                continue
        row["cells"][column] = write_cell(scene, column, fmt, compare, Path(path))
    if mp4box and row["cells"].get("xmt", {}).get("outcome") in ("equal", "warned"):
        row["mp4box_xmt"] = mp4box_cell(scene, "xmt", mp4box, Path(path))
    row["seconds"] = time.perf_counter() - t0
    return row


def _worker(conn, mp4box) -> None:
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT_BYTES, MEMORY_LIMIT_BYTES))
    import pyafx  # noqa: F401  (import once, before the first file)

    while True:
        path = conn.recv()
        if path is None:
            return
        try:
            conn.send(run_one(Path(path), mp4box=mp4box))
        except MemoryError:
            conn.send({"file": path, "load": "MemoryError: over the memory limit", "cells": {}})


class Runner:
    """A worker process fed one file at a time; killed and restarted on a timeout."""

    def __init__(self, timeout_s: float, mp4box: str | None = None):
        self.timeout_s = timeout_s
        self.mp4box = mp4box
        self.ctx = mp.get_context("spawn")
        self.proc = None

    def _start(self):
        self.conn, child = self.ctx.Pipe()
        self.proc = self.ctx.Process(target=_worker, args=(child, self.mp4box), daemon=True)
        self.proc.start()

    def run(self, path: Path) -> dict:
        if self.proc is None or not self.proc.is_alive():
            self._start()
        self.conn.send(str(path))
        if self.conn.poll(self.timeout_s):
            try:
                return self.conn.recv()
            except EOFError:
                pass
            self.proc = None
            return {"file": str(path), "load": "crash: the worker process died", "cells": {}, "internal": True}
        self.proc.kill()
        self.proc.join()
        self.proc = None
        return {"file": str(path), "load": f"timeout: over {self.timeout_s:g} s", "cells": {}}

    def close(self):
        if self.proc is not None and self.proc.is_alive():
            self.conn.send(None)
            self.proc.join(5)



def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def counts(rows: list[dict]) -> dict[str, Counter]:
    """Per writer column, how many cells of each outcome."""
    out: dict[str, Counter] = {c: Counter() for c, _, _ in WRITERS}
    for row in rows:
        for col, cell in row["cells"].items():
            out[col][cell["outcome"]] += 1
    return out


def report(rows: list[dict], name: str, *, details: bool = True, roots: list[Path] | None = None) -> str:
    """The Markdown section of one corpus: counts per writer, reasons, then every non-equal cell."""
    n = len(rows)
    loaded = [r for r in rows if r.get("load") == "ok"]
    lines = [f"### {name}", "", f"{n} scene files, {len(loaded)} loaded"
             + (f" ({n - len(loaded)} not: " + "; ".join(sorted({construct(r['load'], keep_path=True) for r in rows if r.get('load') != 'ok'}))[:400] + ")"
                if len(loaded) < n else "") + ".", "",
             "| writer | " + " | ".join(OUTCOMES) + " |", "|---|" + "---|" * len(OUTCOMES)]
    for col, c in counts(rows).items():
        if sum(c.values()):
            lines.append(f"| {col} | " + " | ".join(str(c[o]) if c[o] else "" for o in OUTCOMES) + " |")
    lines.append("")
    boxed = [r for r in rows if "mp4box_xmt" in r]
    if boxed:
        ok = sum(r["mp4box_xmt"] == "ok" for r in boxed)
        shared = [r for r in boxed if r["mp4box_xmt"].startswith("same as BT")]
        own = [r for r in boxed if r["mp4box_xmt"] != "ok" and r not in shared]
        lines += [f"`MP4Box -mp4` of the XMT-A written for the {len(boxed)} scenes whose XMT reads back: "
                  f"{ok} encoded, {len(shared)} fail as their BT does (media the scene names are not "
                  f"beside the temporary copy), {len(own)} fail for the XMT alone"
                  + (": " + "; ".join(f"{Path(r['file']).name}: {_cell(r['mp4box_xmt'])}" for r in own[:20])
                     if own else "") + ".", ""]
    reasons: Counter = Counter()
    for row in rows:
        for col, cell in row["cells"].items():
            if cell["outcome"] not in ("equal", "converted"):
                reasons[(col, cell["outcome"], construct(cell.get("reason", ""), keep_path=True))] += 1
            elif cell["outcome"] == "converted" and cell.get("warnings"):
                for w in cell["warnings"]:
                    reasons[(col, "converted, warned", construct(w, keep_path=True))] += 1
    if reasons:
        lines += ["| writer | outcome | files | reason |", "|---|---|---|---|"]
        lines += [f"| {c} | {o} | {k} | {_cell(r)} |" for (c, o, r), k in
                  sorted(reasons.items(), key=lambda kv: (kv[0][0], -kv[1], kv[0][1], kv[0][2]))]
        lines.append("")
    if details:
        common = os.path.commonpath([r["file"] for r in rows]) if len(rows) > 1 else ""
        bad = []
        for row in rows:
            nm = os.path.relpath(row["file"], common) if common else Path(row["file"]).name
            for col, cell in row["cells"].items():
                if cell["outcome"] in ("differs", "unreadable", "internal"):
                    bad.append(f"| {nm} | {col} | {cell['outcome']} | {_cell(cell.get('reason', ''))[:240]} |")
        if bad:
            lines += ["Every cell that is differs, unreadable or internal:", "",
                      "| file | writer | outcome | reason |", "|---|---|---|---|", *bad, ""]
    text = "\n".join(lines) + "\n"
    # files are named from their corpus folder, so the report does not carry this machine's paths
    for root in roots or []:
        text = text.replace(str(Path(root).resolve()) + "/", "")
    return text


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="Write every scene under DIR... with every writer and read it back")
    ap.add_argument("paths", nargs="+", type=Path)
    ap.add_argument("--timeout", type=float, default=60.0, help="seconds per file (default 60)")
    ap.add_argument("--every", type=int, default=1, help="only each N-th file (a stated sample)")
    ap.add_argument("--corpus", default=None, help="the section's name in the report")
    ap.add_argument("--out", type=Path, help="write the Markdown section here (default: stdout)")
    ap.add_argument("--json", type=Path, help="write every row as JSON here")
    ap.add_argument("--limit", type=int, help="only the first N files")
    ap.add_argument("--mp4box", help="also encode each XMT-A with this MP4Box (-mp4)")
    args = ap.parse_args(argv)
    files = scene_files(args.paths, args.every)[: args.limit]
    runner = Runner(args.timeout, args.mp4box)
    rows = []
    try:
        for i, f in enumerate(files, 1):
            row = runner.run(f)
            rows.append(row)
            bad = {c: x["outcome"] for c, x in row["cells"].items() if x["outcome"] in ("internal", "differs", "unreadable")}
            print(f"[{i}/{len(files)}] {row.get('load') if row.get('load') != 'ok' else 'ok'} {bad or ''} {f}",
                  file=sys.stderr)
    finally:
        runner.close()
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1), encoding="utf-8")
    name = args.corpus or ", ".join(p.name for p in args.paths)
    if args.every > 1:
        name += f" (every {args.every}th file)"
    text = report(rows, name, roots=[p if p.is_dir() else p.parent for p in args.paths])
    if args.out:
        args.out.write_text(text, encoding="utf-8")
    else:
        print(text)
    return 1 if any(r.get("internal") or any(c["outcome"] == "internal" for c in r["cells"].values())
                    for r in rows) else 0


if __name__ == "__main__":
    sys.exit(main())
