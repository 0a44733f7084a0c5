"""Reader speed on the files DIBR produces: a 10+ MB BT file with a 512×512 PointTextureV2
(~300k depths and colours) and an IndexedFaceSet with 200k points.

Prints MB/s and the ratio of our parse time to ``numpy.fromstring(payload, sep=' ')``
on the same numbers, measured in the same run (targets: ≥ 60 MB/s, ratio ≤ 2), and
the peak memory of a parse in a fresh process (target ≤ 4× the file size).
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def make_file(path: Path, seed: int = 0) -> list[str]:
    """Write the benchmark scene; return the numeric payloads (for the baseline)."""
    rng = np.random.default_rng(seed)
    w = h = 512
    counts = rng.choice([0, 1, 2], size=w * h, p=[0.25, 0.45, 0.30])
    total = int(counts.sum())
    values = rng.integers(1, 4096, total)
    depth = np.empty(w * h + total, np.int64)
    pos = np.cumsum(np.concatenate([[0], counts[:-1] + 1]))
    depth[pos] = counts
    mask = np.ones(len(depth), bool)
    mask[pos] = False
    depth[mask] = values
    colors = rng.random((total, 3)).astype(np.float32)
    points = (rng.random((200_000, 3)) * 10 - 5).astype(np.float32)
    tris = rng.integers(0, 200_000, (400_000, 3))
    index = np.concatenate([tris, -np.ones((400_000, 1), np.int64)], axis=1).reshape(-1)

    def fmt_f(a):
        return " ".join(np.char.mod("%.6g", a.reshape(-1)).tolist())

    def fmt_i(a):
        return " ".join(a.astype(str).tolist())

    payloads = [fmt_i(depth), fmt_f(colors), fmt_f(points), fmt_i(index)]
    text = (
        "Group { children [\n"
        f" DepthImageV2 {{ diTexture PointTextureV2 {{ width {w} height {h} depthNbBits 11\n"
        f"  depth [{payloads[0]}]\n  color [{payloads[1]}] }} }}\n"
        " Shape { geometry IndexedFaceSet {\n"
        f"  coord Coordinate {{ point [{payloads[2]}] }}\n  coordIndex [{payloads[3]}] }} }}\n"
        "] }\n")
    path.write_text(text)
    return payloads


def _peak_rss_child(path: str) -> None:
    """Peak memory of one parse in a fresh process: the kernel's high-water mark (reset
    first, since a forked child inherits its parent's) and tracemalloc's peak."""
    import tracemalloc

    import pyafx

    def hwm_kb() -> int:
        for line in open("/proc/self/status"):
            if line.startswith("VmHWM:"):
                return int(line.split()[1])
        return 0

    try:
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")  # reset the peak-RSS counter
    except OSError:
        pass
    before = hwm_kb()
    tracemalloc.start()
    s = pyafx.load(path)
    traced = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    print(json.dumps({"before_kb": before, "after_kb": hwm_kb(), "traced": traced, "roots": len(s.roots)}))


def main() -> None:
    import pyafx

    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "big.bt"
        payloads = make_file(path)
        size_mb = path.stat().st_size / 1e6
        pyafx.load(path)  # warm up (imports, regex compilation)
        ours = []
        base = []
        for _ in range(3):
            t0 = time.perf_counter()
            scene = pyafx.load(path)
            ours.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            for i, p in enumerate(payloads):
                np.fromstring(p, dtype=np.int64 if i in (0, 3) else np.float64, sep=" ")
            base.append(time.perf_counter() - t0)
        t_ours, t_base = min(ours), min(base)
        pt = scene.roots[0].children[0].diTexture
        n_depth = len(pt.depth) - 512 * 512
        print(f"file: {size_mb:.1f} MB ({n_depth} depths, {len(pt.color)} colours, "
              f"{len(scene.roots[0].children[1].geometry.coord.point)} points)")
        print(f"pyafx.load:            {t_ours * 1e3:7.1f} ms  = {size_mb / t_ours:6.1f} MB/s  (target >= 60)")
        print(f"numpy.fromstring base: {t_base * 1e3:7.1f} ms  = {size_mb / t_base:6.1f} MB/s")
        print(f"ratio ours/baseline:   {t_ours / t_base:7.2f}   (target <= 2.0)")
        r = subprocess.run([sys.executable, "-c",
                            "import sys; from benchmarks.bench_parse import _peak_rss_child as f; f(sys.argv[1])",
                            str(path)], capture_output=True, text=True, cwd=Path(__file__).parent.parent)
        if r.returncode == 0:
            m = json.loads(r.stdout.strip().splitlines()[-1])
            grow_mb = (m["after_kb"] - m["before_kb"]) / 1e3
            print(f"peak memory of a parse: RSS +{grow_mb:.1f} MB = {grow_mb / size_mb:.2f}x the file; "
                  f"allocations (tracemalloc) {m['traced'] / 1e6:.1f} MB = {m['traced'] / 1e6 / size_mb:.2f}x "
                  f"(target <= 4x)")
        else:
            print("peak RSS: could not measure:", r.stderr.strip().splitlines()[-1:])


if __name__ == "__main__":
    main()
