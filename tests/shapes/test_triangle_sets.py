"""X3D triangle, fan and strip sets (X3D §11.4) are drawn: counts, winding, attributes."""

from __future__ import annotations

import numpy as np
import pytest

from pyafx.scene.node import Node
from pyafx.shapes.tessellate import tessellate

# a zig-zag strip of the unit square row 0..2 (x) × 0..1 (y), counter-clockwise seen from +Z
STRIP = [[0, 0, 0], [0, 1, 0], [1, 0, 0], [1, 1, 0], [2, 0, 0], [2, 1, 0]]
ORDER = [1, 0, 3, 2, 5, 4]          # as a strip: 0-1 top/bottom alternating, first triangle ccw
FAN = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [-1, 1, 0]]


def _coord(points):
    return Node("Coordinate", point=points)


@pytest.mark.parametrize("node, n_tri", [
    (Node("TriangleSet", coord=_coord(FAN[:3] + [[0, 0, 1], [1, 0, 1], [0, 1, 1]])), 2),
    (Node("IndexedTriangleSet", index=[0, 1, 2, 0, 2, 3], coord=_coord(FAN[:4])), 2),
    (Node("TriangleFanSet", fanCount=[5], coord=_coord(FAN)), 3),
    (Node("IndexedTriangleFanSet", index=[0, 1, 2, 3, -1, 0, 3, 4], coord=_coord(FAN)), 3),
    (Node("TriangleStripSet", stripCount=[6], coord=_coord([STRIP[i] for i in ORDER])), 4),
    (Node("IndexedTriangleStripSet", index=ORDER[:4] + [-1] + ORDER[2:], coord=_coord(STRIP)), 4),
])
def test_planar_sets_make_their_triangles_all_facing_plus_z(node, n_tri):
    m = tessellate(node)
    assert m.n_triangles == n_tri
    t = m.positions.reshape(-1, 3, 3).astype(np.float64)
    area_z = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])[:, 2]
    assert np.all(area_z > 0)                      # counter-clockwise seen from +Z: every strip turn kept
    np.testing.assert_allclose(m.normals, np.tile([0, 0, 1.0], (len(m.normals), 1)), atol=1e-6)


def test_colours_follow_the_vertex_index():
    node = Node("IndexedTriangleSet", index=[2, 0, 1], coord=_coord(FAN[:3]),
                color=Node("Color", color=[[1, 0, 0], [0, 1, 0], [0, 0, 1]]))
    m = tessellate(node)
    got = {tuple(p): tuple(c[:3]) for p, c in zip(m.positions.tolist(), m.colors.tolist())}
    assert got == {(0.0, 0.0, 0.0): (1.0, 0.0, 0.0), (1.0, 0.0, 0.0): (0.0, 1.0, 0.0), (1.0, 1.0, 0.0): (0.0, 0.0, 1.0)}
