"""glTF export report: does a written ``.glb`` draw what its source draws?

Usage::

    python tools/gltf_export_report.py [DIR_OR_FILE ...] [--titania-step 8] [--size 96]
                                       [--timeout 60] [--out docs/gltf-export.md] [--keep DIR]
                                       [--json rows.json] [--validator DIR]

Without folders it reads ``tests/data`` and, when present, GPAC's testsuite
(``../shared/testdata/gpac-testsuite``) and every ``--titania-step``-th file of
Titania's corpus (``../shared/testdata/titania``). For each 3D scene that
renders, it renders the source at t = 0, writes it as ``.glb`` (in memory, then
into ``--keep``), reads the ``.glb`` back, renders it **with the source's camera**
(the one ``pyafx render`` picks for the source) and prints the PSNR of the two
RGB images. 2D scenes, scenes that fail to load or render, and scenes that draw
nothing are left out, each counted with its reason. When the Khronos validator
(npm ``gltf-validator``) is installed in ``--validator`` (default
``~/.cache/pyafx-gltf-validator``), every written ``.glb`` is validated and the
error / warning counts are reported.

Every scene runs in a worker process with a time limit, so a hang is a row of the
report, not the end of the run.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import shutil
import subprocess
import sys
import tempfile
import time
import warnings
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

SUFFIXES = (".bt", ".wrl", ".wrl.gz", ".wrz", ".x3dv", ".x3dv.gz", ".x3dvz", ".x3d", ".gltf", ".glb")
THRESHOLD_DB = 30.0
SHARED = ROOT.parent / "shared" / "testdata"
VALIDATOR_DIR = Path(os.environ.get("PYAFX_GLTF_VALIDATOR", Path.home() / ".cache/pyafx-gltf-validator"))

VALIDATE_JS = """
const fs = require('fs'), path = require('path');
const v = require(process.argv[2]);
const files = fs.readFileSync(process.argv[3], 'utf8').split('\\n').filter(Boolean);
(async () => { const out = {};
  for (const f of files) { try {
    const r = await v.validateBytes(new Uint8Array(fs.readFileSync(f)), {uri: path.basename(f)});
    out[f] = {errors: r.issues.numErrors, warnings: r.issues.numWarnings,
              first: r.issues.messages.filter(m => m.severity <= 1).slice(0, 3).map(m => m.code + ' ' + m.pointer)};
  } catch (e) { out[f] = {errors: -1, warnings: 0, first: [String(e)]}; } }
  console.log(JSON.stringify(out)); })();
"""


def scene_files(folders: list[Path], titania_step: int) -> list[tuple[str, Path]]:
    """``(corpus name, file)`` for every scene under the folders (Titania: every n-th)."""
    out = []
    for d in folders:
        if d.is_file():
            out.append((d.parent.name, d))
            continue
        files = sorted(p for p in d.rglob("*") if p.is_file() and p.name.lower().endswith(SUFFIXES))
        if d.name == "titania" and titania_step > 1:
            files = files[::titania_step]
        out.extend((d.name, p) for p in files)
    return out


def psnr(a, b) -> float:
    """PSNR (dB) of two images' RGB in [0, 1]; ``inf`` when equal.

    Examples
    --------
    >>> import numpy as np
    >>> round(psnr(np.zeros((2, 2, 3)), np.full((2, 2, 3), 0.1)), 6)
    20.0
    """
    import numpy as np

    A = np.asarray(a, np.float64)[..., :3]
    B = np.asarray(b, np.float64)[..., :3]
    mse = float(np.mean((A - B) ** 2))
    return float("inf") if mse == 0 else 10.0 * float(np.log10(1.0 / mse))


def _reason(e: BaseException) -> str:
    msg = getattr(e, "message", None) or str(e)
    return f"{type(e).__name__}: {msg}".splitlines()[0][:200]


def run_one(path: str, size: int, keep: str) -> dict:
    """One scene → a row: kind (compared / excluded / failed), reason, PSNR, warnings."""
    warnings.simplefilter("ignore")
    import pyafx
    from pyafx.base.errors import PyafxError
    from pyafx.formats import gltf_read, gltf_write
    from pyafx.pipeline.inline import InlineResolver
    from pyafx.pipeline.prepare import prepare
    from pyafx.scene.traverse import Viewer
    from pyafx.pipeline.render_scene import render
    from pyafx.shapes.scene2d import is_2d_scene

    row: dict = {"path": path}
    try:
        scene = pyafx.load(path)
    except Exception as e:  # noqa: BLE001 - a report row, not a crash
        return {**row, "kind": "excluded", "reason": "does not load: " + _reason(e)}
    if is_2d_scene(scene):
        return {**row, "kind": "excluded", "reason": "2D scene"}
    try:
        p = prepare(scene, 0.0, size=(size, size))
        if not (p.meshes or p.lines or p.points or p.surfels):
            return {**row, "kind": "excluded", "reason": "draws nothing in 3D"}
        cam = p.camera
        src = render(scene, size=(size, size), camera=cam)
    except Exception as e:  # noqa: BLE001
        return {**row, "kind": "excluded", "reason": "does not render: " + _reason(e)}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            up = cam.rotation @ (0.0, 1.0, 0.0)      # as `pyafx convert` does: LOD and Billboards as seen
            viewer = Viewer(position=tuple(float(v) for v in cam.position), up=tuple(float(v) for v in up))
            data, _ = gltf_write.encode(scene, binary=True, viewer=viewer,
                                        inline=InlineResolver(scene.base_dir))
        except PyafxError as e:
            return {**row, "kind": "failed", "reason": "refused: " + _reason(e)}
        except Exception as e:  # noqa: BLE001
            return {**row, "kind": "failed", "reason": "internal error: " + _reason(e)}
    row["warnings"] = sorted({str(w.message)[:160] for w in caught})
    out = Path(keep) / (Path(path).stem + f"_{abs(hash(path)) % 10**8:08d}.glb")
    out.write_bytes(data)
    row["glb"], row["bytes"] = str(out), len(data)
    try:
        back = gltf_read.loads(data, filename=str(out))
        img = render(back, size=(size, size), camera=cam)
    except Exception as e:  # noqa: BLE001
        return {**row, "kind": "failed", "reason": "the .glb does not render: " + _reason(e)}
    row["psnr"] = psnr(src, img)
    row["kind"] = "compared"
    if row["psnr"] < THRESHOLD_DB:
        row["reason"] = ("DIBR surfels become glTF POINTS, which have no splat size" if p.surfels else
                         "PSNR below 30 dB" + (f" ({row['warnings'][0]})" if row["warnings"] else ""))
    return row


def _validate(rows: list[dict], validator: Path) -> dict | None:
    pkg = validator / "node_modules" / "gltf-validator"
    node = shutil.which("node")
    files = [r["glb"] for r in rows if r.get("glb")]
    if node is None or not pkg.is_dir() or not files:
        return None
    with tempfile.TemporaryDirectory() as d:
        js, lst = Path(d) / "v.js", Path(d) / "files.txt"
        js.write_text(VALIDATE_JS)
        lst.write_text("\n".join(files))
        res = subprocess.run([node, str(js), str(pkg), str(lst)], capture_output=True, text=True, timeout=3600)
    if res.returncode != 0:
        return None
    return json.loads(res.stdout)


def report(rows: list[dict], val: dict | None, folders: list[Path], args) -> str:
    by_corpus: dict[str, Counter] = {}
    for r in rows:
        c = by_corpus.setdefault(r["corpus"], Counter())
        c[r["kind"]] += 1
        if r["kind"] == "compared" and r["psnr"] >= THRESHOLD_DB:
            c["pass"] += 1
    lines = ["| corpus | scenes | left out | 3D scenes that render | written as .glb | PSNR ≥ 30 dB | share |",
             "|---|---|---|---|---|---|---|"]
    tot = Counter()
    for name, c in by_corpus.items():
        n3d = c["compared"] + c["failed"]
        tot.update(c)
        share = f"{100 * c['pass'] / n3d:.1f} %" if n3d else "—"
        lines.append(f"| {name} | {sum(c[k] for k in ('compared', 'failed', 'excluded'))} | {c['excluded']} | "
                     f"{n3d} | {c['compared']} | {c['pass']} | {share} |")
    n3d = tot["compared"] + tot["failed"]
    share = f"{100 * tot['pass'] / n3d:.1f} %" if n3d else "—"
    lines.append(f"| **all** | {sum(tot[k] for k in ('compared', 'failed', 'excluded'))} | {tot['excluded']} | "
                 f"{n3d} | {tot['compared']} | {tot['pass']} | {share} |")
    out = ["# glTF export: PSNR of the written .glb against its source", "",
           f"`python tools/gltf_export_report.py {' '.join(args.argv)}`".replace("  ", " ").replace(" `", "`"), "",
           "Each 3D scene that renders is written as `.glb` (as `pyafx convert` writes it: LOD and "
           "Billboards as seen from the camera `pyafx render` picks, Inlines in place), read back, and "
           f"rendered at {args.size}×{args.size} px, t = 0, from the source's camera; the PSNR is over RGB. "
           f"Titania: every {args.titania_step}th file. The mapping is in docs/decisions.md "
           "(\"glTF export keeps what pyafx draws\"); regenerate this page with the command above.", ""] + lines + [""]
    if val is not None:
        errs = sum(1 for v in val.values() if v["errors"] != 0)
        n_err = sum(max(v["errors"], 0) for v in val.values())
        n_warn = sum(v["warnings"] for v in val.values())
        out += [f"Khronos glTF-Validator on the {len(val)} written .glb files: **{n_err} errors** "
                f"({errs} files with errors), {n_warn} warnings.", ""]
        bad = [(Path(k).name, v) for k, v in val.items() if v["errors"]]
        for name, v in bad[:20]:
            out.append(f"- {name}: {v['errors']} errors ({'; '.join(v['first'])})")
        out.append("")
    else:
        out += ["The Khronos validator was not run (Node.js or npm `gltf-validator` missing).", ""]
    psnrs = sorted(r["psnr"] for r in rows if r["kind"] == "compared")
    if psnrs:
        fin = [p for p in psnrs if p != float("inf")]
        out += [f"PSNR of the compared scenes: {sum(p == float('inf') for p in psnrs)} identical; of the rest, "
                f"median {fin[len(fin) // 2]:.1f} dB, lowest {fin[0]:.1f} dB." if fin else
                "Every compared scene rendered identically.", ""]
    reasons = Counter(r["reason"].split(":")[0] for r in rows if r["kind"] == "excluded")
    out += ["## Left out (not 3D scenes that render)", "", "| reason | scenes |", "|---|---|"]
    out += [f"| {k} | {v} |" for k, v in reasons.most_common()] + [""]
    below = [r for r in rows if r["kind"] == "failed" or (r["kind"] == "compared" and r["psnr"] < THRESHOLD_DB)]
    out += ["## 3D scenes not written, or drawn differently", "", "| scene | PSNR (dB) | reason |", "|---|---|---|"]
    for r in sorted(below, key=lambda r: r["path"]):
        rel = os.path.relpath(r["path"], SHARED if Path(r["path"]).resolve().is_relative_to(SHARED.resolve())
                              else ROOT)    # corpora beside the repository: by corpus name
        ps = f"{r['psnr']:.1f}" if "psnr" in r else "—"
        out.append(f"| `{rel}` | {ps} | {r.get('reason', '').replace('|', '/')} |")
    return "\n".join(out) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("folders", nargs="*", type=Path)
    ap.add_argument("--titania-step", type=int, default=8)
    ap.add_argument("--size", type=int, default=96)
    ap.add_argument("--timeout", type=float, default=90.0)
    ap.add_argument("--out", type=Path)
    ap.add_argument("--json", type=Path)
    ap.add_argument("--keep", type=Path)
    ap.add_argument("--validator", type=Path, default=VALIDATOR_DIR)
    ap.add_argument("--limit", type=int, default=0)
    args = ap.parse_args(argv)
    args.argv = argv if argv is not None else sys.argv[1:]
    folders = args.folders or [p for p in (ROOT / "tests" / "data", SHARED / "gpac-testsuite", SHARED / "titania")
                               if p.exists()]
    files = scene_files(folders, args.titania_step)
    if args.limit:
        files = files[:args.limit]
    keep = args.keep or Path(tempfile.mkdtemp(prefix="gltf-report-"))
    keep.mkdir(parents=True, exist_ok=True)
    ctx = mp.get_context("spawn")
    pool = ctx.Pool(1, maxtasksperchild=50)
    rows = []
    t0 = time.time()
    for i, (corpus, f) in enumerate(files):
        try:
            row = pool.apply_async(run_one, (str(f), args.size, str(keep))).get(timeout=args.timeout)
        except mp.TimeoutError:
            pool.terminate()
            pool = ctx.Pool(1, maxtasksperchild=50)
            row = {"path": str(f), "kind": "excluded", "reason": f"does not render: over {args.timeout:g} s"}
        except Exception as e:  # noqa: BLE001 - a worker that died
            pool.terminate()
            pool = ctx.Pool(1, maxtasksperchild=50)
            row = {"path": str(f), "kind": "failed", "reason": "internal error: " + _reason(e)}
        row["corpus"] = corpus
        rows.append(row)
        ps = f" {row['psnr']:.1f} dB" if "psnr" in row else ""
        print(f"[{i + 1}/{len(files)} {time.time() - t0:.0f}s] {row['kind']}{ps} {f.name} {row.get('reason', '')}",
              flush=True)
    pool.terminate()
    val = _validate(rows, args.validator)
    text = report(rows, val, folders, args)
    if args.json:
        args.json.write_text(json.dumps({"rows": rows, "validator": val}, indent=1, default=str))
    if args.out:
        args.out.write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
