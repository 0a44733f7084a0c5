"""Optional report: GPAC's conformance BT scenes through MP4Box's BIFS encoder and pyafx's decoder.

For every ``*.bt`` of ``../shared/testdata/gpac-testsuite/bifs`` (read in place, never
copied into the project) it runs ``MP4Box -mp4`` in a scratch folder, decodes the
result with pyafx and compares it with pyafx's parse of the BT source. Prints one
line per file that is not equal, and the counts. Needs MP4Box (``PYAFX_MP4BOX`` or
PATH); takes a few minutes.

Usage: ``python tools/bifs_testsuite_report.py [--mp4box PATH] [--data DIR]``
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


def main() -> None:
    import pyafx
    from pyafx.base.errors import PyafxError

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mp4box")
    ap.add_argument("--data", default=str(ROOT.parent / "shared" / "testdata" / "gpac-testsuite" / "bifs"))
    args = ap.parse_args()
    exe = args.mp4box or os.environ.get("PYAFX_MP4BOX") or shutil.which("MP4Box")
    if not exe:
        sys.exit("MP4Box not found: set PYAFX_MP4BOX or pass --mp4box")
    data = Path(args.data)
    if not data.is_dir():
        sys.exit(f"no GPAC test suite at {data}")
    counts: collections.Counter = collections.Counter()
    for src in sorted(data.glob("*.bt")):
        with tempfile.TemporaryDirectory() as tmp:
            shutil.copy(src, tmp)
            try:
                subprocess.run([exe, "-mp4", src.name], cwd=tmp, capture_output=True, timeout=60)
            except subprocess.TimeoutExpired:
                counts["MP4Box timed out"] += 1
                continue
            mp4 = Path(tmp) / (src.stem + ".mp4")
            if not mp4.exists():
                counts["MP4Box cannot encode it"] += 1
                continue
            try:
                decoded = pyafx.load(mp4)
            except PyafxError as e:
                counts["refused by pyafx"] += 1
                print(f"{src.name}: refused: {str(e).split(': ', 3)[-1][:120]}")
                continue
            except Exception as e:    # a bug: pyafx must raise only its own errors
                counts["CRASH"] += 1
                print(f"{src.name}: CRASH {e!r}")
                continue
        try:
            source = pyafx.load(src)
        except PyafxError:
            counts["decoded; BT source unreadable by pyafx"] += 1
            continue
        if decoded == source:
            counts["decoded, equal to the BT source"] += 1
        else:
            counts["decoded, differs from the BT source"] += 1
            print(f"{src.name}: differs from the source")
    print()
    for k, v in counts.most_common():
        print(f"{v:4d}  {k}")


if __name__ == "__main__":
    main()
