"""Prototype (issue 25): one kernel compiled ahead of time with ``numba.pycc``.

Builds ``aot_raster`` (the rasteriser's band binning ``raster._bin``, a serial kernel
that allocates arrays) as a C extension in ``--out``, then checks it against the JIT
kernel and times both, and the extension's import without numba::

    python tools/aot_prototype.py [--out DIR]

Figures and what stands in the way of shipping it: docs/speed.md, "Third session".
``numba.pycc`` has been pending deprecation since numba 0.57 ("replacement technology
is being developed"); exports need explicit signatures, and pycc has no ``parallel`` or
``nogil`` option, so ``run_ranges`` could not spread them over threads.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]


def build(out: Path) -> float:
    """Compile the extension into ``out``; returns the CPU seconds of this process."""
    c = time.process_time()
    warnings.simplefilter("ignore")                  # pycc's pending-deprecation warning
    from numba.pycc import CC

    from pyafx.draw import raster

    cc = CC("aot_raster")
    cc.output_dir = str(out)
    cc.export("bin_bands", "Tuple((i8[::1], i4[::1]))(i4[:,::1], i8, i8)")(raster._bin.py_func)
    cc.compile()
    return time.process_time() - c


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=None, help="folder for the extension (default: a temporary one)")
    opts = ap.parse_args(argv)
    sys.path.insert(0, str(REPO))
    out = Path(opts.out or tempfile.mkdtemp())
    out.mkdir(parents=True, exist_ok=True)
    print(f"pycc build: {build(out):.1f} s CPU in this process (plus the C compiler's)")
    probe = ("import time, sys, numpy; t = time.perf_counter(); import aot_raster; "
             "print(f'{time.perf_counter() - t:.4f}', 'numba' in sys.modules)")
    t_import, numba_loaded = subprocess.run([sys.executable, "-c", probe], cwd=out, check=True,
                                            capture_output=True, text=True).stdout.split()
    print(f"import aot_raster (numpy already imported): {float(t_import) * 1e3:.1f} ms, "
          f"numba imported: {numba_loaded}")
    sys.path.insert(0, str(out))
    import aot_raster

    from pyafx.draw import raster

    rng = np.random.default_rng(1)
    y0 = rng.integers(0, 1000, 100_000)
    y1 = np.minimum(y0 + rng.integers(0, 40, len(y0)), 1023)
    box = np.ascontiguousarray(np.stack([0 * y0, 0 * y0, y0, y1], 1).astype(np.int32))
    same = all(np.array_equal(a, b) for a, b in zip(aot_raster.bin_bands(box, 64, 16),
                                                     raster._bin(box, 64, 16)))
    times = {}
    for name, f in (("AOT", aot_raster.bin_bands), ("JIT", raster._bin)):
        runs = []
        for _ in range(9):
            c = time.process_time()
            f(box, 64, 16)
            runs.append(time.process_time() - c)
        times[name] = float(np.median(runs))
    print(f"AOT == JIT: {same}; 100k boxes into 64 bands: AOT {times['AOT'] * 1e3:.2f} ms, "
          f"JIT {times['JIT'] * 1e3:.2f} ms (medians of 9)")
    return 0 if same else 1


if __name__ == "__main__":
    raise SystemExit(main())
