"""BIFS decoding speed on the parse benchmark's scene (bench_parse.make_file: a 23 MB BT
file with a 512×512 PointTextureV2 and a 200k-point IndexedFaceSet) as binary BIFS.

With MP4Box (``PYAFX_MP4BOX`` or PATH) the scene is encoded by ``MP4Box -mp4`` and
``MP4Box -bt`` (GPAC's decode + BT dump) is timed on the same file in the same run;
without it, pyafx's own BIFS encoder writes the scene's access unit and the decode is
compared with our own BT parse of the scene.
Prints MB/s of BIFS (target ≥ 20) and the ratio to the baseline (target: faster
than MP4Box's decode + dump).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from benchmarks.bench_parse import make_file
from benchmarks.common import best_of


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


def main() -> None:
    import pyafx
    from pyafx.formats import bifs
    from pyafx.formats.bifs.decoder import BifsDecoder
    from pyafx.formats.bifs.descriptors import BifsConfig

    exe = os.environ.get("PYAFX_MP4BOX") or shutil.which("MP4Box")
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        bt = d / "big.bt"
        make_file(bt)
        if exe:
            subprocess.run([exe, "-mp4", "big.bt"], cwd=d, capture_output=True, check=True)
            mp4 = d / "big.mp4"
            size_mb = mp4.stat().st_size / 1e6
            t_ours = best_of(lambda: bifs.load(mp4), repeat=3)
            scene = bifs.load(mp4)
            dec = d / "dec"
            dec.mkdir()
            shutil.copy(mp4, dec / "big.mp4")

            def gpac():
                subprocess.run([exe, "-bt", "big.mp4"], cwd=dec, capture_output=True, check=True)
            t_base = best_of(gpac, repeat=3, warm_up=False)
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
            t_ours = best_of(ours, repeat=3)
            scene = pyafx.Scene(roots=ours()[0].value)
            t_base = best_of(lambda: pyafx.load(bt), repeat=3)
            base = "pyafx BT parse of the same scene"
            print(f"file: {size_mb:.1f} MB BIFS access unit written by pyafx's encoder (MP4Box not found)")
        print(f"pyafx BIFS decode: {t_ours * 1e3:8.1f} ms = {size_mb / t_ours:6.1f} MB/s  (target >= 20)")
        print(f"{base}: {t_base * 1e3:8.1f} ms")
        print(f"ratio baseline/ours: {t_base / t_ours:6.2f}x faster  (target > 1)")
        same = scene == pyafx.load(bt)
        print(f"decoded scene equals the BT source: {same}")
        if exe:
            nh = d / "nodes.bt"
            node_heavy_bt(nh)
            subprocess.run([exe, "-mp4", "nodes.bt"], cwd=d, capture_output=True, check=True)
            nmp4 = d / "nodes.mp4"
            t_nodes = best_of(lambda: bifs.load(nmp4), repeat=3)
            shutil.copy(nmp4, dec / "nodes.mp4")
            t_gpac = best_of(lambda: subprocess.run([exe, "-bt", "nodes.mp4"], cwd=dec, capture_output=True,
                                                    check=True), repeat=3, warm_up=False)
            kb = nmp4.stat().st_size / 1e3
            print(f"node-heavy scene (25k small nodes, {kb:.0f} kB of BIFS): pyafx {t_nodes * 1e3:.0f} ms "
                  f"= {kb / 1e3 / t_nodes:.2f} MB/s, MP4Box -bt {t_gpac * 1e3:.0f} ms "
                  f"(ratio MP4Box/ours {t_gpac / t_nodes:.2f})")


if __name__ == "__main__":
    main()
