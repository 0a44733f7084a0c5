"""Optional report: GPAC's conformance BT scenes through MP4Box's BIFS encoder, decoded by
pyafx and by MP4Box, compared.

For every ``*.bt`` of ``../shared/testdata/gpac-testsuite/bifs`` (read in place, never
copied into the project) it runs, in a work folder that mirrors the testsuite layout
(so ``../auxiliary_files`` media are imported into the MP4)::

    MP4Box -mp4 NAME.bt          -> NAME.mp4
    MP4Box -bt NAME.mp4          -> NAME.bt (GPAC's decode, in a folder of its own)

then compares ``pyafx.load(NAME.mp4)`` with pyafx's parse of GPAC's decode (the
reference: what the file says according to GPAC). Prints one line per file that is
not equal and the counts; ``--source`` compares with the BT source instead. With
``--work DIR`` the MP4Box outputs are kept and reused by the next run. Needs MP4Box
(``PYAFX_MP4BOX`` or PATH).

Usage: ``python tools/bifs_testsuite_report.py [--mp4box PATH] [--data DIR] [--work DIR] [--source]``
"""

from __future__ import annotations

import argparse
import collections
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))   # this checkout's pyafx


def build(exe: str, data: Path, work: Path) -> list[tuple[str, Path | None, Path | None]]:
    """(name, NAME.mp4 or None, GPAC's decode or None) per BT file, made once in ``work``."""
    enc = work / data.name
    enc.mkdir(parents=True, exist_ok=True)
    aux = data.parent / "auxiliary_files"
    link = work / "auxiliary_files"
    if aux.is_dir() and not link.exists():
        link.symlink_to(aux)
    out = []
    for src in sorted(data.glob("*.bt")):
        n = src.stem
        dec = work / "dec" / n
        done = work / "dec" / f"{n}.done"
        if not done.exists():
            shutil.copy(src, enc / src.name)
            try:
                subprocess.run([exe, "-mp4", src.name], cwd=enc, capture_output=True, timeout=60)
            except subprocess.TimeoutExpired:
                pass
            if (enc / f"{n}.mp4").exists():
                dec.mkdir(parents=True, exist_ok=True)
                shutil.copy(enc / f"{n}.mp4", dec / f"{n}.mp4")
                try:
                    subprocess.run([exe, "-bt", f"{n}.mp4"], cwd=dec, capture_output=True, timeout=60)
                except subprocess.TimeoutExpired:
                    pass
            done.parent.mkdir(parents=True, exist_ok=True)
            done.touch()
        mp4 = dec / f"{n}.mp4"
        bt = dec / f"{n}.bt"
        out.append((n, mp4 if mp4.exists() else None, bt if bt.exists() else None))
    return out


def first_difference(a, b) -> str:
    """Which part of two scenes differs first (roots, routes, commands at a time)."""
    from pyafx.scene.node import nodes_equal
    from pyafx.scene.scene import commands_equal
    if len(a.roots) != len(b.roots) or not all(nodes_equal(x, y) for x, y in zip(a.roots, b.roots)):
        return "root nodes"
    if len(a.routes) != len(b.routes):
        return f"routes ({len(a.routes)} vs {len(b.routes)})"
    if not a.__eq__(b):
        ta = [blk.time_ms for blk in a.commands]
        tb = [blk.time_ms for blk in b.commands]
        if ta != tb:
            return f"command blocks at {ta[:6]} vs {tb[:6]}"
        for x, y in zip(a.commands, b.commands):
            if len(x.commands) != len(y.commands):
                return f"AT {x.time_ms:g}: {len(x.commands)} vs {len(y.commands)} commands"
            for cx, cy in zip(x.commands, y.commands):
                if not commands_equal(cx, cy):
                    return f"AT {x.time_ms:g}: {cx.kind} differs"
        return "routes"
    return ""


def main() -> None:
    import pyafx
    from pyafx.errors import PyafxError

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mp4box")
    ap.add_argument("--data", default=str(ROOT.parent / "shared" / "testdata" / "gpac-testsuite" / "bifs"))
    ap.add_argument("--work", help="keep MP4Box's outputs here and reuse them")
    ap.add_argument("--source", action="store_true", help="compare with the BT source, not GPAC's decode")
    ap.add_argument("names", nargs="*", help="only these files (stems)")
    args = ap.parse_args()
    exe = args.mp4box or os.environ.get("PYAFX_MP4BOX") or shutil.which("MP4Box")
    if not exe:
        sys.exit("MP4Box not found: set PYAFX_MP4BOX or pass --mp4box")
    data = Path(args.data)
    if not data.is_dir():
        sys.exit(f"no GPAC test suite at {data}")
    tmp = None
    if args.work:
        work = Path(args.work)
    else:
        tmp = tempfile.TemporaryDirectory()
        work = Path(tmp.name)
    counts: collections.Counter = collections.Counter()
    for name, mp4, ref in build(exe, data, work):
        if args.names and name not in args.names:
            continue
        if mp4 is None:
            counts["MP4Box cannot encode it"] += 1
            continue
        try:
            decoded = pyafx.load(mp4)
        except PyafxError as e:
            counts["refused by pyafx"] += 1
            print(f"{name}: refused: {str(e)[:200]}")
            continue
        except Exception as e:    # a bug: pyafx must raise only its own errors
            counts["CRASH"] += 1
            print(f"{name}: CRASH {e!r}")
            continue
        target = data / f"{name}.bt" if args.source else ref
        if target is None:
            counts["decoded; MP4Box cannot decode its own file"] += 1
            print(f"{name}: MP4Box -bt fails on its own file")
            continue
        try:
            expected = pyafx.load(target)
        except PyafxError as e:
            counts["decoded; the reference BT is unreadable by pyafx"] += 1
            print(f"{name}: reference unreadable: {str(e)[:160]}")
            continue
        if decoded == expected:
            counts["decoded, equal"] += 1
        else:
            counts["decoded, differs"] += 1
            print(f"{name}: differs: {first_difference(decoded, expected)}")
    encoded = sum(v for k, v in counts.items() if k != "MP4Box cannot encode it")
    print()
    for k, v in counts.most_common():
        print(f"{v:4d}  {k}")
    if encoded:
        print(f"equal: {counts['decoded, equal']} of {encoded} MP4s MP4Box encodes "
              f"({100 * counts['decoded, equal'] / encoded:.1f}%)")
    if tmp is not None:
        tmp.cleanup()


if __name__ == "__main__":
    main()
