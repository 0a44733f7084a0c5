"""Optional report: pyafx's BIFS writer against MP4Box's, on the bundled examples, the
BIFS test corpus and GPAC's testsuite (read in place). Needs MP4Box (``PYAFX_MP4BOX`` or PATH).

For every BT scene it runs, in a work folder mirroring the testsuite layout (so
``../auxiliary_files`` media resolve):

- ``MP4Box -mp4 NAME.bt`` (the scene's own QuantizationParameters) and the same with the
  QuantizationParameter nodes taken out (written back as BT by pyafx): "MP4Box unquantised";
- pyafx's encoding (no names, like MP4Box without ``-def``; and ``--quantize auto`` at
  1e-3, 1e-4, 1e-5, each checked by decoding);
- ``MP4Box -info`` on pyafx's file (no error) and ``MP4Box -bt`` on both files: pyafx's
  file passes when GPAC's decode of it equals GPAC's decode of MP4Box's own file.

Prints the pass counts and a Markdown size table (``--table``: examples and every scene
with a QuantizationParameter, or with more than ``--min-bytes`` of BIFS).

Usage: ``python tools/bifs_write_report.py [--mp4box PATH] [--only examples|corpus|testsuite] [--grep TEXT] [--match TEXT] [--table]``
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

ERRORS = (1e-3, 1e-4, 1e-5)


def run(exe: str, args: list[str], cwd: Path) -> subprocess.CompletedProcess:
    try:
        return subprocess.run([exe, *args], cwd=cwd, capture_output=True, text=True, timeout=120)
    except subprocess.TimeoutExpired as e:
        return subprocess.CompletedProcess(e.cmd, 124, "", "timeout")


def strip_qp(scene):
    """The scene without its QuantizationParameter nodes (a copy)."""
    import copy

    from pyafx.scene.node import NODE_TYPES, walk
    s = copy.deepcopy(scene, {id(d): d for d in NODE_TYPES.values()})
    n = 0
    for node in list(walk(s.roots)):
        for name, fd in node.decl.fields.items():
            if fd.type.kind == "node" and fd.type.multi and name in node.values:
                kids = node.values[name]
                keep = [k for k in kids if k.type_name != "QuantizationParameter"]
                n += len(kids) - len(keep)
                node.values[name] = keep
    return s, n


def one(exe: str, src: Path, work: Path) -> dict:
    import pyafx
    from pyafx.formats import bifs_write

    row: dict = {"name": src.name}
    name = src.stem.split(".")[0]
    d = work / name
    d.mkdir(parents=True, exist_ok=True)
    shutil.copy(src, d / f"{name}.bt")
    r = run(exe, ["-mp4", f"{name}.bt"], d)
    gpac_mp4 = d / f"{name}.mp4"
    if r.returncode or not gpac_mp4.exists():
        row["gpac"] = None
        return row
    row["gpac"] = gpac_mp4.stat().st_size
    try:
        scene = pyafx.load(src)
    except Exception as e:      # noqa: BLE001 - reported
        row["error"] = f"pyafx cannot read: {e}"
        return row
    bare, nqp = strip_qp(scene)
    row["qp_nodes"] = nqp
    if nqp:
        u = d / "unq"
        u.mkdir(exist_ok=True)
        (u / f"{name}.bt").write_text(pyafx.dumps(bare, "bt"))
        r = run(exe, ["-mp4", f"{name}.bt"], u)
        row["gpac_unq"] = (u / f"{name}.mp4").stat().st_size if (u / f"{name}.mp4").exists() else None
    else:
        row["gpac_unq"] = row["gpac"]
    ours = d / "ours"
    ours.mkdir(exist_ok=True)
    out = ours / f"{name}.mp4"
    try:
        bifs_write.dump(scene, out, use_names=False, allow_outside=True)   # ../auxiliary_files
    except Exception as e:      # noqa: BLE001 - reported
        row["error"] = str(e)
        return row
    row["ours"] = out.stat().st_size
    info = run(exe, ["-info", out.name], ours)
    row["info_ok"] = info.returncode == 0 and "rror" not in info.stdout + info.stderr
    for e in ERRORS:
        try:
            row[e] = len(bifs_write.dumps(bare if nqp else scene, quantize="auto", max_error=e, use_names=False,
                                          allow_outside=True))
        except Exception as ex:     # noqa: BLE001 - reported
            row[e] = None
            row.setdefault("quant_error", str(ex)[:200])
    # GPAC's decode of both files, compared as scenes
    dec_g, dec_o = d / "dec_gpac", d / "dec_ours"
    for dd, f in ((dec_g, gpac_mp4), (dec_o, out)):
        dd.mkdir(exist_ok=True)
        shutil.copy(f, dd / f"{name}.mp4")
        run(exe, ["-bt", f"{name}.mp4"], dd)
    try:
        g = pyafx.load(dec_g / f"{name}.bt")
    except Exception:      # noqa: BLE001 - GPAC's decode of its own file does not load
        row["same"] = "gpac-dump"
        return row
    try:
        o = pyafx.load(dec_o / f"{name}.bt")
        row["same"] = o == g
        if not row["same"]:
            row["same_but_od"] = _without_od(o) == _without_od(g)
    except Exception as e:     # noqa: BLE001 - reported
        row["same"] = False
        row["error"] = f"GPAC's decode of pyafx's file does not load: {e}"
    return row


def _without_od(scene):
    """The scene with its OD commands left out (the object descriptors' ES details: decoder
    configs, bit rates, the media tracks pyafx does not import)."""
    from pyafx.scene.scene import CommandBlock
    s = scene
    s.commands = [CommandBlock(b.time_ms, [c for c in b.commands if not c.kind.startswith(("od_", "esd_"))],
                               stream_id=b.stream_id, rap=b.rap) for b in s.commands]
    s.commands = [b for b in s.commands if b.commands]
    return s


def sources(which: str | None, grep: str | None = None) -> list[tuple[str, Path]]:
    """The BT sources of each group (``grep``: only those whose text holds that string)."""
    from pyafx.examples import EXAMPLES_DIR
    out = []
    if which in (None, "examples"):
        out += [("examples", p) for p in sorted(EXAMPLES_DIR.glob("*.bt"))]
    if which in (None, "corpus"):
        out += [("corpus", p) for p in sorted((ROOT / "tests/data/bifs/src").glob("*.bt"))]
    if which in (None, "testsuite"):
        ts = ROOT.parent / "shared/testdata/gpac-testsuite/bifs"
        out += [("testsuite", p) for p in sorted(ts.glob("*.bt"))]
    if grep:
        out = [(g, p) for g, p in out if grep in p.read_text(errors="replace")]
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mp4box", default=os.environ.get("PYAFX_MP4BOX") or shutil.which("MP4Box"))
    ap.add_argument("--only", choices=("examples", "corpus", "testsuite"))
    ap.add_argument("--table", action="store_true")
    ap.add_argument("--min-bytes", type=int, default=5000)
    ap.add_argument("--grep", help="only the scenes whose BT text holds this string (e.g. Script)")
    ap.add_argument("--match", help="only scenes whose file name holds this text (e.g. proto)")
    a = ap.parse_args()
    if not a.mp4box:
        sys.exit("MP4Box not found (--mp4box or PYAFX_MP4BOX)")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        ts = ROOT.parent / "shared/testdata/gpac-testsuite"
        (work / "testsuite" / "x").mkdir(parents=True)
        if (ts / "auxiliary_files").is_dir():     # NAME/NAME.bt's ../auxiliary_files
            (work / "testsuite" / "x" / "auxiliary_files").symlink_to(ts / "auxiliary_files")
        for group, src in sources(a.only, a.grep):
            if a.match and a.match not in src.name:
                continue
            base = work / group / "x" if group == "testsuite" else work / group
            row = one(a.mp4box, src, base)
            row["group"] = group
            rows.append(row)
            if row.get("gpac") and (row.get("error") or row.get("same") is False or not row.get("info_ok", True)):
                print(f"  {group}/{src.name}: {row.get('error') or ('-info error' if not row.get('info_ok') else 'GPAC decodes differ' + (' (OD descriptors only)' if row.get('same_but_od') else ''))}")
    for group in ("examples", "corpus", "testsuite"):
        g = [r for r in rows if r["group"] == group]
        if not g:
            continue
        enc = [r for r in g if r.get("gpac")]
        ours = [r for r in enc if r.get("ours")]
        info = [r for r in ours if r.get("info_ok")]
        same = [r for r in ours if r.get("same") is True]
        dump_bug = [r for r in ours if r.get("same") == "gpac-dump"]
        od_only = [r for r in ours if r.get("same_but_od")]
        le = [r for r in ours if r["ours"] <= r["gpac"]]
        ratio = sum(r["ours"] for r in ours) / max(1, sum(r["gpac"] for r in ours))
        why = collections.Counter((r.get("error") or "").split(": ")[-1][:70] for r in enc if not r.get("ours"))
        print(f"{group}: {len(g)} scenes, MP4Box encodes {len(enc)}, pyafx encodes {len(ours)}; "
              f"MP4Box -info clean {len(info)}; GPAC decodes equal {len(same)} "
              f"(+{len(dump_bug)} whose MP4Box-made file GPAC cannot dump either; +{len(od_only)} equal but "
              f"for their OD commands' ES descriptors); "
              f"pyafx ≤ MP4Box size {len(le)}/{len(ours)}, total size ratio {ratio:.3f}")
        for k, v in why.most_common():
            print(f"    not encoded ({v}): {k}")
        for r in ours:
            if r["ours"] > r["gpac"]:
                print(f"    larger than MP4Box's: {r['name']} ({r['ours']} against {r['gpac']} bytes)")
    if a.table:
        print()
        print("| scene | MP4Box unquantised | MP4Box own QP | pyafx (none) | pyafx auto 1e-3 | 1e-4 | 1e-5 |")
        print("|---|---:|---:|---:|---:|---:|---:|")
        for r in rows:
            if not r.get("ours"):
                continue
            if r["group"] != "examples" and not r.get("qp_nodes") and r["gpac"] < a.min_bytes:
                continue
            cells = [r.get("gpac_unq"), r["gpac"], r["ours"]] + [r.get(e) for e in ERRORS]
            print(f"| {r['group']}/{r['name']} | " + " | ".join("—" if c is None else str(c) for c in cells) + " |")


if __name__ == "__main__":
    main()
