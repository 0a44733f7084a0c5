"""Point layouts of meshes keep every surface along a ray unless ``layers`` is given."""

from __future__ import annotations

import numpy as np

import pyafx
import pyafx.dibr  # noqa: F401  (pyafx.make_dibr)


def _plates(n: int) -> str:
    """``n`` unit squares stacked along z, 0.1 apart (one surface each per ray)."""
    pts = " ".join(f"-1 -1 {0.1 * k:g} 1 -1 {0.1 * k:g} 1 1 {0.1 * k:g} -1 1 {0.1 * k:g}"
                   for k in range(n))
    idx = " ".join(f"{4 * k} {4 * k + 1} {4 * k + 2} {4 * k + 3} -1" for k in range(n))
    return ("#VRML V2.0 utf8\nShape { geometry IndexedFaceSet { solid FALSE "
            f"coord Coordinate {{ point [{pts}] }} coordIndex [{idx}] }} }}")


def test_point_layout_keeps_all_layers_by_default(tmp_path):
    scene = pyafx.loads(_plates(12))
    made = pyafx.make_dibr(scene, tmp_path / "all", layout="point:z", resolution=16)
    s = pyafx.dibr.decode(made)
    z = np.round(s.positions[:, 2].astype(np.float64), 2)
    assert sorted(set(z.tolist())) == [round(0.1 * k, 2) for k in range(12)]   # 12 layers, not 8
    per_plate = np.bincount(np.round(z * 10).astype(int))
    assert per_plate.min() == per_plate.max() > 50                             # every ray, every plate
    capped = pyafx.dibr.decode(pyafx.make_dibr(scene, tmp_path / "k", layout="point:z",
                                               resolution=16, layers=5))
    assert len(capped) == 5 * per_plate[0]
    # the nearest five along the view: the PointTexture looks down -z from above
    assert np.round(capped.positions[:, 2].astype(np.float64), 2).min() == 0.7
