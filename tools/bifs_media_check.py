"""Optional check: GPAC testsuite MP4s with images and video inside render as their BT
sources do with the media as files.

For every MP4 the testsuite report built (``--work`` folder of
``tools/bifs_testsuite_report.py``) whose textures name ``od:N`` of an image or video
track of the file, it renders the MP4 and its BT source (read in place) with each
``od:N`` replaced by the file the source's ``UPDATE OD`` imports (``muxInfo fileName``),
at a few scene times, and prints the PSNR. Target ≥ 35 dB.

Usage: ``python tools/bifs_media_check.py --work DIR [--data DIR] [--times 0,1.5]``
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def _mux_files(scene) -> dict[int, str]:
    """od id → the media file its ES's muxInfo names, from the scene's UPDATE OD."""
    out = {}
    for blk in scene.commands:
        for c in blk.commands:
            if c.kind != "od_update":
                continue
            for d in c.value:
                for es in d.get("esDescr") or []:
                    mux = es.get("muxInfo") if hasattr(es, "get") else None
                    f = mux.get("fileName") if mux is not None else None
                    if f:
                        out[int(d.get("objectDescriptorID"))] = f.strip('"')
    return out


def main() -> None:
    import pyafx
    from pyafx.media.embedded import embedded_stream

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--work", required=True)
    ap.add_argument("--data", default=str(ROOT.parent / "shared" / "testdata" / "gpac-testsuite" / "bifs"))
    ap.add_argument("--times", default="0,1.5")
    ap.add_argument("--size", default="160x120")
    ap.add_argument("names", nargs="*", help="only these files (stems)")
    args = ap.parse_args()
    w, h = (int(x) for x in args.size.split("x"))
    times = [float(t) for t in args.times.split(",")]
    results = []
    for mp4 in sorted(Path(args.work, "dec").glob("*/*.mp4")):
        if args.names and mp4.stem not in args.names:
            continue
        try:
            scene = pyafx.load(mp4)
        except pyafx.PyafxError:
            continue
        media = [n for n in scene.nodes() if embedded_stream(n) is not None]
        if not media:
            continue
        src_path = Path(args.data) / f"{mp4.stem}.bt"
        try:
            twin = pyafx.load(src_path, allow_outside=True)
        except pyafx.PyafxError as e:
            print(f"{mp4.stem}: BT source unreadable ({e})")
            continue
        files = _mux_files(twin)
        for n in twin.nodes():
            if "url" in n.decl.fields and n.is_set("url") and isinstance(n.get("url"), list):
                # BT writes an OD id as od:N or as the bare number N
                n.url = [files.get(int(u[3:] if u.startswith("od:") else u), u)
                         if (u[3:] if u.startswith("od:") else u).isdigit() else u for u in n.get("url")]
        worst = np.inf
        for t in times:
            try:
                a = np.asarray(pyafx.render(scene, size=(w, h), time_s=t))[..., :3]
                b = np.asarray(pyafx.render(twin, size=(w, h), time_s=t, allow_outside=True))[..., :3]
            except pyafx.PyafxError as e:
                print(f"{mp4.stem}: render failed ({e})")
                worst = -1
                break
            err = float(np.mean((a.astype(np.float64) - b) ** 2))
            worst = min(worst, np.inf if err == 0 else 10 * np.log10(1.0 / err))
        kinds = sorted({embedded_stream(n).object_type for n in media})
        results.append((mp4.stem, worst))
        print(f"{mp4.stem}: {len(media)} embedded textures (object types {', '.join(f'0x{k:02x}' for k in kinds)}), "
              f"PSNR {worst:.1f} dB" + ("" if worst >= 35 else "  < 35"))
    ok = sum(1 for _, p in results if p >= 35)
    print(f"\n{ok} of {len(results)} MP4s with media inside render as their BT source (PSNR >= 35 dB)")


if __name__ == "__main__":
    main()
