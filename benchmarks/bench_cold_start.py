"""Cold and warm start of ``pyafx render``: a fresh numba cache, then the same command again.

For a small mesh scene (``ifs.bt``: an IndexedFaceSet) and a small DIBR scene
(``dibr_simple_sphere.bt``: one 64² SimpleTextureV2 with normals), each in its own
empty ``NUMBA_CACHE_DIR``: the first ``pyafx render`` compiles the kernels it uses
(cold), the second loads them from the cache (warm). Baseline measured in the same
run: ``python -c "import pyafx"`` (interpreter and package import, no kernels).

Targets (issue 9): cold ≤ 20 s on the 2-core machine, warm ≤ 1 s.

    python -m benchmarks.bench_cold_start [--repeat N]
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
EXAMPLES = REPO / "pyafx" / "examples"
SCENES = {"mesh (ifs.bt)": EXAMPLES / "ifs.bt", "DIBR (dibr_simple_sphere.bt)": EXAMPLES / "dibr_simple_sphere.bt"}


def _timed(args: list[str], env: dict) -> tuple[float, float]:
    """(wall seconds, CPU seconds of the child: user + system)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    r = subprocess.run(args, cwd=REPO, env=env, capture_output=True, text=True)
    dt = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if r.returncode != 0:
        raise SystemExit(f"{' '.join(args)} failed:\n{r.stderr}")
    return dt, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=1, help="cold/warm pairs per scene (best kept)")
    opts = ap.parse_args()
    base_env = dict(os.environ, PYTHONPATH=str(REPO))
    base = min(_timed([sys.executable, "-c", "import pyafx"], base_env)[0] for _ in range(3))
    print(f"baseline: python -c 'import pyafx' {base:.2f} s; load average {os.getloadavg()[0]:.1f} "
          f"on {os.cpu_count()} cores (wall times grow with it; CPU times much less)")
    print(f"{'scene':32s} {'cold wall s':>11s} {'cold CPU s':>10s} {'warm wall s':>11s} {'warm CPU s':>10s} "
          f"{'warm/baseline':>14s}")
    with tempfile.TemporaryDirectory() as tmp:
        for label, scene in SCENES.items():
            cold = warm = (float("inf"), float("inf"))
            for k in range(opts.repeat):
                env = dict(base_env, NUMBA_CACHE_DIR=str(Path(tmp) / f"cache-{label[:4]}-{k}"))
                cmd = [sys.executable, "-m", "pyafx.cli.main", "render", str(scene), "-o",
                       str(Path(tmp) / "out.png"), "--size", "128x128"]
                cold = min(cold, _timed(cmd, env))
                warm = min(warm, _timed(cmd, env))
            print(f"{label:32s} {cold[0]:11.1f} {cold[1]:10.1f} {warm[0]:11.2f} {warm[1]:10.2f} "
                  f"{warm[0] / base:13.1f}x")
    print("targets: cold <= 20 s (2 cores), warm <= 1 s")


if __name__ == "__main__":
    main()
