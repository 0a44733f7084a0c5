"""Prototype (issue 25): fill numba's kernel cache at install time, so a user's first
``pyafx render`` finds compiled kernels instead of compiling them.

Renders every bundled example that draws (meshes, DIBR, MultiTexture, morphs) at
32×32 in this process, which compiles and caches each kernel those renders use, then
prints the CPU seconds it took and the cache files written. Run it once after
``pip install``, as the user who will render (numba caches beside the modules when
the package folder is writable, else in ``~/.cache/pyafx/numba``,
``pyafx.base.numba_cache``)::

    python tools/warm_numba_cache.py [--cache-dir DIR]

What it cannot do (docs/speed.md, "Third session"): numba keys a cached kernel on the
source file's modification time and size and on the CPU's name and features, so
the cache is only valid on the machine (and for the files) it was built with; it
can be warmed at install time, not shipped in a wheel. It leaves ``import numba``
and numba's target initialisation (~0.8 s) in every render.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

#: The bundled examples that draw kernels of every kind (mesh raster and shading,
#: EWA splatting of SimpleTexture, PointTexture and BoxTexture, MultiTexture, morphs).
SCENES = ("ifs.bt", "dibr_simple_sphere.bt", "dibr_point_sphere.bt", "dibr_boxtexture_torus.bt",
          "mixed_mesh_dibr.bt", "multitexture_modes.bt", "morph_anim.bt", "morph_blob.glb")


def cache_files(folder: Path) -> list[Path]:
    """numba's cache files (``*.nbi`` index, ``*.nbc`` object code) under ``folder``."""
    return sorted(p for p in folder.rglob("*") if p.suffix in (".nbi", ".nbc"))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cache-dir", help="NUMBA_CACHE_DIR to fill (default: numba's, see above)")
    opts = ap.parse_args(argv)
    if opts.cache_dir:
        os.environ["NUMBA_CACHE_DIR"] = str(Path(opts.cache_dir).resolve())
    c0, w0 = time.process_time(), time.perf_counter()
    import pyafx                       # the installed package (or PYTHONPATH's)
    from pyafx.cli.main import main as cli

    package = Path(pyafx.__file__).resolve().parent

    with tempfile.TemporaryDirectory() as tmp:
        for name in SCENES:
            c = time.process_time()
            cli(["render", str(package / "examples" / name), "-o", str(Path(tmp) / "w.png"), "--size", "32x32"],
                standalone_mode=False)
            print(f"  {name:32s} {time.process_time() - c:6.1f} s CPU")
    folder = Path(os.environ.get("NUMBA_CACHE_DIR") or package)
    files = cache_files(folder)
    print(f"warmed in {time.process_time() - c0:.1f} s CPU ({time.perf_counter() - w0:.1f} s wall): "
          f"{len(files)} cache files, {sum(p.stat().st_size for p in files) / 1e6:.1f} MB under {folder}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
