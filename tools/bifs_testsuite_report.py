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


def repaired_reference(bt: Path) -> Path:
    """MP4Box's decode with its known faults mended (docs/bifs.md, "MP4Box's decode"):
    where its AU blocks are left unclosed (an ``UPDATE OD`` block of a file whose scene
    stream has several access units), the missing ``}`` are put back before the next
    ``AT``. Returns the file to read (a repaired copy beside it, or ``bt`` itself)."""
    text = bt.read_text(encoding="utf-8", errors="replace")
    lines, changed = _drop_broken_descriptors(text.splitlines(keepends=True))
    # An empty URL string: MP4Box writes od:0 (object descriptor 0 is forbidden, 14496-1 §7.2.6.3).
    for i, line in enumerate(lines):
        if "[od:0]" in line:
            lines[i] = line.replace("[od:0]", '[""]')
            changed = True
    out, depth = [], 0
    in_string = False
    for line in lines:
        head = line.lstrip()
        if not in_string and depth > 0 and (head.startswith("AT ") or head.startswith("RAP AT ")) \
                and line == head:
            out.append("}" * depth + "\n")
            depth, changed = 0, True
        for ch in line:
            if ch == '"':
                in_string = not in_string
            elif not in_string and ch == "{":
                depth += 1
            elif not in_string and ch == "}":
                depth -= 1
        out.append(line)
    # Its scene then sits in a block, "RAP AT 0 { REPLACE SCENE BY node ROUTE ... }": write
    # it as the file's scene (the BT reader takes no ROUTEs after a REPLACE SCENE).
    for i in range(len(out) - 1):
        if out[i].strip() == "RAP AT 0 {" and out[i + 1].lstrip().startswith("REPLACE SCENE BY "):
            depth = 0
            for j in range(i, len(out)):
                depth += out[j].count("{") - out[j].count("}")
                if depth == 0:
                    break
            if out[j].strip() != "}":
                break
            out[i + 1] = out[i + 1].lstrip()[len("REPLACE SCENE BY "):]
            del out[j]
            del out[i]
            changed = True
            break
    if not changed:
        return bt
    fixed = bt.with_name(bt.stem + ".repaired.bt")
    fixed.write_text("".join(out), encoding="utf-8")
    return fixed


def _drop_broken_descriptors(lines: list[str]) -> tuple[list[str], bool]:
    """MP4Box dumps descriptors it has no BT syntax for (segment, language, auxiliary
    video descriptors) as an unclosed ``DefaultDescriptor {`` with their data lost:
    drop those lists (pyafx does not decode OCI/extension descriptors either)."""
    out, changed, i = [], False, 0
    while i < len(lines):
        line = lines[i]
        if line.rstrip().endswith("DefaultDescriptor {") and not line.strip().startswith("DefaultDescriptor"):
            i, changed = i + 1, True          # 'langDescr DefaultDescriptor {'
            continue
        if line.rstrip().endswith("["):
            indent = len(line) - len(line.lstrip())
            j = i + 1
            while j < len(lines) and not (lines[j].strip() == "]" and
                                          len(lines[j]) - len(lines[j].lstrip()) == indent):
                j += 1
            if j < len(lines) and any(lines[k].strip() == "DefaultDescriptor {" and
                                      len(lines[k]) - len(lines[k].lstrip()) == indent + 1
                                      for k in range(i + 1, j)):
                i, changed = j + 1, True
                continue
        out.append(line)
        i += 1
    return out, changed


def normalised(scene):
    """The reference scene as a file means it: a ``REPLACE SCENE`` that MP4Box wrote in a
    block at time 0 (after an OD block) is the scene itself."""
    if not scene.roots and scene.commands:
        for i, blk in enumerate(scene.commands):
            if blk.time_ms != 0:
                break
            if blk.commands and blk.commands[0].kind == "replace_scene":
                scene.roots = list(blk.commands[0].value)
                blk.commands = blk.commands[1:]
                if not blk.commands:
                    del scene.commands[i]
                break
    return scene


def resolve_text_od_urls(scene) -> None:
    """``od:N`` → the URL that object descriptor N carries, from the scene's own
    ``UPDATE OD`` commands: what pyafx's MP4 reader does with the file's OD stream
    (docs/bifs.md), applied to the reference so both sides are compared alike."""
    from pyafx.formats.bifs import _resolve_od_urls
    from pyafx.formats.bifs.descriptors import ObjectDescriptor
    ods = {}
    for blk in scene.commands:
        for c in blk.commands:
            if c.kind != "od_update":
                continue
            for d in c.value:
                url = d.get("URLstring")
                oid = d.get("objectDescriptorID")
                if oid is not None and str(oid).isdigit():
                    ods[int(oid)] = ObjectDescriptor(int(oid), url=url.strip('"') if url else None)
    if ods:
        saved = list(scene.warnings)
        _resolve_od_urls(scene, ods)
        scene.warnings = saved


def equal(a, b) -> bool:
    """Scenes equal, where command blocks of one instant may come in either order
    (each is one stream's access unit; streams are independent, MP4Box orders them
    by its own rules)."""
    if a == b:
        return True
    from pyafx.scene.scene import commands_equal
    if len(a.commands) != len(b.commands):
        return False
    saved = a.commands
    try:
        a.commands = []
        rest = list(saved)
        order = []      # a's blocks in b's order
        for x in b.commands:
            match = next((blk for blk in rest if x.time_ms == blk.time_ms and x.rap == blk.rap
                          and len(x.commands) == len(blk.commands)
                          and all(commands_equal(p, q) for p, q in zip(blk.commands, x.commands))), None)
            if match is None:
                return False
            rest.remove(match)
            order.append(match)
        a.commands = order
        return a == b
    finally:
        a.commands = saved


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
    from pyafx.base.errors import PyafxError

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
            expected = pyafx.load(target if args.source else repaired_reference(target))
            if not args.source:
                expected = normalised(expected)
                resolve_text_od_urls(expected)
        except PyafxError as e:
            counts["decoded; the reference BT is unreadable by pyafx"] += 1
            print(f"{name}: reference unreadable: {str(e)[:160]}")
            continue
        if equal(decoded, expected):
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
