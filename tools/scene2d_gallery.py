"""Pictures of GPAC's MPEG-4 2D test scenes for docs/rendering-nodes.md.

    python tools/scene2d_gallery.py [GPAC_BIFS_DIR]   # writes docs/images/scene2d_gallery.png

The scenes are read from GPAC's testsuite (default ../shared/testdata/gpac-testsuite/bifs);
they are not copied into the repository.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import pyafx  # noqa: E402
from pyafx.media.images import save_image  # noqa: E402
from pyafx.shapes.scene2d import default_size_2d  # noqa: E402

SCENES = ["bifs-2D-shapes-all.bt", "bifs-2D-shapes-indexfaceset2D.bt", "bifs-2D-painting-material2D.bt",
          "bifs-2D-positioning-transform2D.bt"]
HEIGHT_PX = 300


def main(argv: list[str]) -> int:
    src = Path(argv[0]) if argv else ROOT.parent / "shared" / "testdata" / "gpac-testsuite" / "bifs"
    if not src.is_dir():
        print(f"no GPAC testsuite at {src}")
        return 1
    tiles = []
    for name in SCENES:
        scene = pyafx.load(src / name)
        w, h = default_size_2d(scene)
        size = (max(1, round(w * HEIGHT_PX / h)), HEIGHT_PX)
        img = np.asarray(pyafx.render(scene, size=size, supersample=2))
        for msg in scene.warnings:
            print(f"{name}: {msg}")
        rgb = img[..., :3] * img[..., 3:] + (1 - img[..., 3:])       # over white
        tiles.append(np.pad(rgb, ((4, 4), (4, 4), (0, 0)), constant_values=0.55))
    rows, row, width = [], [], 0
    for t in tiles:                                                     # two per row
        row.append(t)
        if len(row) == 2:
            rows.append(np.concatenate(row, axis=1))
            row = []
    if row:
        rows.append(np.concatenate(row, axis=1))
    width = max(r.shape[1] for r in rows)
    rows = [np.pad(r, ((0, 0), (0, width - r.shape[1]), (0, 0)), constant_values=1.0) for r in rows]
    out = np.concatenate(rows, axis=0)
    out = np.concatenate([out, np.ones(out.shape[:2] + (1,))], axis=2).astype(np.float32)
    path = ROOT / "docs" / "images" / "scene2d_gallery.png"
    save_image(path, out, vrml_order=False)
    print(f"wrote {path.relative_to(ROOT)} {out.shape[1]}x{out.shape[0]}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
