"""BIFS decoding speed on the parse benchmark's scene (bench_parse.make_file: a 23 MB BT
file with a 512×512 PointTextureV2 and a 200k-point IndexedFaceSet) as binary BIFS.

With MP4Box (``PYAFX_MP4BOX`` or PATH) the scene is encoded by ``MP4Box -mp4`` and
``MP4Box -bt`` (GPAC's decode + BT dump) is timed on the same file in the same run;
without it, pyafx's own BIFS encoder writes the scene's access unit and the decode is
compared with our own BT parse of the scene.
Prints MB/s of BIFS (target ≥ 20) and the ratio to the baseline (target: faster
than MP4Box's decode + dump). With MP4Box it also times a node-heavy scene (25k small
nodes) against ``MP4Box -bt`` and against pyafx's Python path alone (the slow twin of
the compiled node walk), with the stages of our load. Medians of alternating rounds
(:func:`benchmarks.common.alternate`), load average printed.
"""

from __future__ import annotations

import os
import resource
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from benchmarks.bench_parse import make_file
from benchmarks.common import ROUNDS, alternate, print_load, record


def encode_au(scene) -> bytes:
    """The SceneReplace access unit of the benchmark scene, written by pyafx's BIFS encoder."""
    from pyafx.formats import bifs_write
    from pyafx.formats.mp4 import loads_movie

    movie = loads_movie(bifs_write.dumps(scene))
    return movie.tracks[0].samples[0].data


def node_heavy_bt(path: Path, n: int = 5000, seed: int = 0) -> None:
    """Many small nodes instead of big arrays: ``n`` Transform/Shape/Appearance/Material/Box."""
    rng = np.random.default_rng(seed)
    parts = [f"Transform {{ translation {x:.4f} {y:.4f} {z:.4f} children [ Shape {{ appearance Appearance {{ "
             f"material Material {{ diffuseColor {c:.3f} 0.5 0.5 }} }} geometry Box {{ size 1 2 3 }} }} ] }}"
             for x, y, z, c in rng.random((n, 4))]
    path.write_text("Group { children [\n" + "\n".join(parts) + "\n] }\n")


def _stages(path: Path) -> dict[str, float]:
    """Median milliseconds of the node-heavy load's stages (the kernel walk, building
    the nodes, everything else), from 7 instrumented loads."""
    import time

    from pyafx.formats import bifs
    from pyafx.formats.bifs import node_tape

    got: dict[str, list[float]] = {"walk": [], "build": []}
    walk, build = node_tape._walk, node_tape.build

    def timed(name, fn):
        def run(*args):
            t = time.perf_counter()
            out = fn(*args)
            got[name].append(time.perf_counter() - t)
            return out
        return run

    totals = []
    node_tape._walk, node_tape.build = timed("walk", walk), timed("build", build)
    try:
        for _ in range(7):
            got["walk"].clear()
            got["build"].clear()
            t = time.perf_counter()
            bifs.load(path)
            totals.append((time.perf_counter() - t, sum(got["walk"]), sum(got["build"])))
    finally:
        node_tape._walk, node_tape.build = walk, build
    total, w, b = (float(np.median([x[i] for x in totals])) * 1e3 for i in range(3))
    return {"walk_ms": w, "build_ms": b, "rest_ms": total - w - b, "total_ms": total}


def _python_path(fn):
    """``fn`` run with the decoder's Python path only (the compiled node walk off)."""
    from pyafx.formats.bifs.decoder import BifsDecoder

    def run():
        BifsDecoder.fast_nodes = False
        try:
            return fn()
        finally:
            BifsDecoder.fast_nodes = True
    return run


def main() -> None:
    import pyafx
    from pyafx.formats import bifs
    from pyafx.formats.bifs.decoder import BifsDecoder
    from pyafx.formats.bifs.descriptors import BifsConfig

    print_load("start")
    exe = os.environ.get("PYAFX_MP4BOX") or shutil.which("MP4Box")
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        bt = d / "big.bt"
        make_file(bt)
        if exe:
            subprocess.run([exe, "-mp4", "big.bt"], cwd=d, capture_output=True, check=True)
            mp4 = d / "big.mp4"
            size_mb = mp4.stat().st_size / 1e6
            dec = d / "dec"
            dec.mkdir()
            shutil.copy(mp4, dec / "big.mp4")

            def gpac():
                subprocess.run([exe, "-bt", "big.mp4"], cwd=dec, capture_output=True, check=True)
            m = alternate({"ours": lambda: bifs.load(mp4), "base": gpac,
                           "python": _python_path(lambda: bifs.load(mp4))})
            scene = bifs.load(mp4)
            base = "MP4Box -bt (decode + BT dump)"
            print(f"file: {size_mb:.1f} MB of BIFS in MP4 (from {bt.stat().st_size / 1e6:.1f} MB of BT, "
                  "encoded by MP4Box)")
        else:
            src = pyafx.load(bt)
            au = encode_au(src)
            size_mb = len(au) / 1e6
            cfg = BifsConfig()

            def ours():
                return BifsDecoder(cfg, "bench").decode(au, 0.0, "AU 0")
            m = alternate({"ours": ours, "base": lambda: pyafx.load(bt), "python": _python_path(ours)}, 3)
            scene = pyafx.Scene(roots=ours()[0].value)
            base = "pyafx BT parse of the same scene"
            print(f"file: {size_mb:.1f} MB BIFS access unit written by pyafx's encoder (MP4Box not found)")
        t_ours, t_base = m["ours"], m["base"]
        print(f"pyafx BIFS decode: {t_ours * 1e3:8.1f} ms = {size_mb / t_ours:6.1f} MB/s  (target >= 20)")
        print(f"{base}: {t_base * 1e3:8.1f} ms")
        print(f"pyafx's Python path alone (no compiled node walk): {m['python'] * 1e3:.1f} ms; CPU "
              f"{m.cpu['python'] * 1e3:.1f} ms against {m.cpu['ours'] * 1e3:.1f} ms with the walk")
        print(f"ratio baseline/ours: {t_base / t_ours:6.2f}x faster  (target > 1)")
        same = scene == pyafx.load(bt)
        print(f"decoded scene equals the BT source: {same}")
        record("bifs", mb_per_s=size_mb / t_ours, ms=t_ours * 1e3, baseline_ms=t_base * 1e3,
               python_path_ms=m["python"] * 1e3, cpu_ms=m.cpu["ours"] * 1e3, python_path_cpu_ms=m.cpu["python"] * 1e3,
               ratio=t_base / t_ours, baseline=base)
        if exe:
            nh = d / "nodes.bt"
            node_heavy_bt(nh)
            subprocess.run([exe, "-mp4", "nodes.bt"], cwd=d, capture_output=True, check=True)
            nmp4 = d / "nodes.mp4"
            shutil.copy(nmp4, dec / "nodes.mp4")

            gpac_cpu: list[float] = []

            def gpac_nodes():
                # the child's CPU (user + system) as well: under load, wall time is mostly waiting
                before = resource.getrusage(resource.RUSAGE_CHILDREN)
                subprocess.run([exe, "-bt", "nodes.mp4"], cwd=dec, capture_output=True, check=True)
                after = resource.getrusage(resource.RUSAGE_CHILDREN)
                gpac_cpu.append(after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime)
            m = alternate({"ours": lambda: bifs.load(nmp4), "python": _python_path(lambda: bifs.load(nmp4)),
                           "gpac": gpac_nodes})
            cpu_gpac = float(np.median(gpac_cpu[1:]))          # (the first was the warm-up)
            kb = nmp4.stat().st_size / 1e3
            st = _stages(nmp4)
            print(f"node-heavy scene (25k small nodes, {kb:.0f} kB of BIFS), medians of {ROUNDS} alternating "
                  f"rounds: pyafx {m['ours'] * 1e3:.0f} ms = {kb / 1e3 / m['ours']:.2f} MB/s "
                  f"(CPU {m.cpu['ours'] * 1e3:.0f} ms; Python path alone {m['python'] * 1e3:.0f} ms), "
                  f"MP4Box -bt {m['gpac'] * 1e3:.0f} ms (CPU {cpu_gpac * 1e3:.0f} ms): "
                  f"ratio MP4Box/ours {m['gpac'] / m['ours']:.2f} wall, {cpu_gpac / m.cpu['ours']:.2f} CPU "
                  "(target >= 1)")
            print(f"  stages of the pyafx load: kernel walk {st['walk_ms']:.1f} ms, building nodes "
                  f"{st['build_ms']:.1f} ms, the rest (MP4, descriptors) {st['rest_ms']:.1f} ms")
            record("bifs", nodes_ms=m["ours"] * 1e3, nodes_python_ms=m["python"] * 1e3,
                   nodes_mp4box_ms=m["gpac"] * 1e3, nodes_ratio=m["gpac"] / m["ours"],
                   nodes_cpu_ms=m.cpu["ours"] * 1e3, nodes_mp4box_cpu_ms=cpu_gpac * 1e3,
                   nodes_cpu_ratio=cpu_gpac / m.cpu["ours"], **st)
    print_load("end")


if __name__ == "__main__":
    main()
