"""BIFS writing speed (``pyafx convert scene.bt scene.mp4``) on bench_bifs's two scenes: the
parse benchmark's 23 MB BT file (a 512×512 PointTextureV2 and a 200k-point IndexedFaceSet)
and the node-heavy scene (25k small nodes).

Ours: read the BT file and write the MP4 (:func:`pyafx.formats.bifs_write.dump`), the same
work as the baseline, ``MP4Box -mp4 scene.bt`` (GPAC's BT parse + BIFS encode + MP4 write),
timed in the same run (median of alternating rounds, wall and process CPU: MP4Box's is
its child's CPU). Also printed: our two stages alone, the BT parse (``pyafx.load``) and
the encode (:func:`~pyafx.formats.bifs_write.dumps` of the loaded scene), and the two
file sizes. Without MP4Box (``PYAFX_MP4BOX`` or PATH) the
baseline is pyafx's own BT writer on the same scene. Target: ratio MP4Box/ours ≥ 1.
"""

from __future__ import annotations

import os
import resource
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from benchmarks.bench_bifs import node_heavy_bt
from benchmarks.bench_parse import make_file
from benchmarks.common import alternate, print_load, record


def main() -> dict:
    import pyafx
    from pyafx.formats import bifs, bifs_write

    exe = os.environ.get("PYAFX_MP4BOX") or shutil.which("MP4Box")
    print_load("start")
    out = {}
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        make_file(d / "big.bt")
        node_heavy_bt(d / "nodes.bt")
        for name in ("big", "nodes"):
            bt = d / f"{name}.bt"
            mine = d / "ours" / f"{name}.mp4"
            mine.parent.mkdir(exist_ok=True)

            def ours():
                bifs_write.dump(pyafx.load(bt), mine)

            if exe:
                def base():
                    subprocess.run([exe, "-mp4", bt.name], cwd=d, capture_output=True, check=True)
                label = "MP4Box -mp4"
            else:
                def base():
                    (d / f"{name}.out.bt").write_text(pyafx.dumps(pyafx.load(bt), "bt"))
                label = "pyafx BT read + BT write (MP4Box not found)"
            child_cpu: list[float] = []

            def base_cpu():
                before = resource.getrusage(resource.RUSAGE_CHILDREN)
                base()
                after = resource.getrusage(resource.RUSAGE_CHILDREN)
                child_cpu.append(after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime)
            t = alternate({"ours": ours, "base": base_cpu})
            base_c = float(np.median(child_cpu[1:])) if exe else t.cpu["base"]  # (the first: warm-up)
            scene = pyafx.load(bt)
            stages = alternate({"parse": lambda: pyafx.load(bt), "encode": lambda: bifs_write.dumps(scene)})
            same = bifs.load(mine) == scene
            size = mine.stat().st_size
            line = (f"{name}: pyafx BT → MP4 {t['ours'] * 1e3:8.0f} ms (CPU {t.cpu['ours'] * 1e3:.0f} ms; "
                    f"parse {stages['parse'] * 1e3:.0f} ms, encode {stages['encode'] * 1e3:.0f} ms; CPU "
                    f"{stages.cpu['parse'] * 1e3:.0f} + {stages.cpu['encode'] * 1e3:.0f} ms), "
                    f"{label} {t['base'] * 1e3:8.0f} ms (CPU {base_c * 1e3:.0f} ms), ratio baseline/ours "
                    f"{t['base'] / t['ours']:.2f}, in CPU {base_c / t.cpu['ours']:.2f} (target ≥ 1); "
                    f"pyafx file {size / 1e3:.0f} kB")
            if exe:
                line += f", MP4Box file {(d / f'{name}.mp4').stat().st_size / 1e3:.0f} kB"
            print(line + f"; reads back equal: {same}", flush=True)
            out[name] = record("bifs_write", **{f"{name}_ours_s": t["ours"], f"{name}_base_s": t["base"],
                                                f"{name}_ratio": t["base"] / t["ours"],
                                                f"{name}_ours_cpu_s": t.cpu["ours"], f"{name}_base_cpu_s": base_c,
                                                f"{name}_parse_s": stages["parse"],
                                                f"{name}_encode_s": stages["encode"],
                                                f"{name}_parse_cpu_s": stages.cpu["parse"],
                                                f"{name}_encode_cpu_s": stages.cpu["encode"]})
    print_load("end")
    return out


if __name__ == "__main__":
    main()
