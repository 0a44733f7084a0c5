"""Known answers for geometry nodes → TriangleMesh / LineSet / PointCloud."""

import numpy as np
import pytest

from pyafx.drawables import TriangleMesh
from pyafx.base.geometry import transform_matrix
from pyafx.draw.camera import Camera
from pyafx.draw.framebuffer import Framebuffer
from pyafx.draw.mesh_draw import draw_mesh
from pyafx.drawables import LineSet, PointCloud
from pyafx.shapes.tessellate import (cone_mesh, cylinder_mesh, default_texcoords,
                                     sphere_mesh, tessellate, transform_mesh, triangulate_faces)
from pyafx.scene.node import Node

L_POINTS = [[0, 0, 0], [2, 0, 0], [2, 1, 0], [1, 1, 0], [1, 2, 0], [0, 2, 0]]


def areas(m: TriangleMesh) -> np.ndarray:
    p = m.positions.astype(np.float64).reshape(-1, 3, 3)
    return 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)


def ifs(**kw) -> Node:
    points = kw.pop("points", L_POINTS)
    return Node("IndexedFaceSet", coord=Node("Coordinate", point=points), **kw)


@pytest.mark.parametrize("start", range(6))
def test_l_shape_nonconvex_exact_area_and_no_overlap(start):
    order = [(start + k) % 6 for k in range(6)]
    m = tessellate(ifs(coordIndex=order + [-1], convex=False))
    assert m.n_triangles == 4
    assert areas(m).sum() == pytest.approx(3.0, abs=1e-6)
    # every triangle lies inside the L (its centroid is not in the missing square)
    c = m.positions.reshape(-1, 3, 3).mean(axis=1)
    assert not np.any((c[:, 0] > 1) & (c[:, 1] > 1))


def test_l_shape_covers_exactly_the_right_pixels():
    # orthographic, 1 world unit = 8 px, the L occupies 3 of the 4 unit squares of [0, 2]²
    cam = Camera(position=(1, 1, 5), orthographic=True, ortho_size=2.0, width_px=16, height_px=16)
    fb = Framebuffer.create(16, 16)
    m = tessellate(ifs(coordIndex=[0, 1, 2, 3, 4, 5], convex=False, solid=False))
    draw_mesh(m, cam, fb)
    covered = fb.color[..., 3] > 0
    expected = np.ones((16, 16), bool)
    expected[:8, 8:] = False            # image top-right = world x > 1, y > 1
    assert np.array_equal(covered, expected)


def test_convex_true_fans_and_ccw_false_flips():
    quad = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]
    m = tessellate(ifs(points=quad, coordIndex=[0, 1, 2, 3]))
    p = m.positions.reshape(-1, 3, 3)
    assert np.all(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])[:, 2] > 0)
    assert np.allclose(m.normals, [0, 0, 1])
    m2 = tessellate(ifs(points=quad, coordIndex=[0, 1, 2, 3], ccw=False))
    p2 = m2.positions.reshape(-1, 3, 3)
    assert np.all(np.cross(p2[:, 1] - p2[:, 0], p2[:, 2] - p2[:, 0])[:, 2] < 0)
    assert np.allclose(m2.normals, [0, 0, -1])       # front is the clockwise side


def test_triangulate_faces_reports_positions_and_faces():
    pos, face = triangulate_faces(np.array(L_POINTS, float), [0, 1, 2, -1, 3, 4, 5, 0, -1])
    assert face.tolist() == [0, 1, 1]
    assert pos[0].tolist() == [0, 1, 2] and set(pos[1:].ravel()) == {4, 5, 6, 7}


TWO_QUADS = dict(points=[[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 0, 0], [2, 1, 0]],
                 coordIndex=[0, 1, 2, 3, -1, 1, 4, 5, 2, -1])
COLS = [[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 0], [0, 1, 1], [1, 0, 1]]


def face_color(m, face):   # triangles 0, 1 = face 0; 2, 3 = face 1
    return m.colors.reshape(-1, 3, 4)[2 * face:2 * face + 2, :, :3]


def test_colors_per_face_without_and_with_index():
    m = tessellate(ifs(color=Node("Color", color=COLS[:2]), colorPerVertex=False, **TWO_QUADS))
    assert np.allclose(face_color(m, 0), [1, 0, 0]) and np.allclose(face_color(m, 1), [0, 1, 0])
    m = tessellate(ifs(color=Node("Color", color=COLS), colorPerVertex=False, colorIndex=[5, 2],
                       **TWO_QUADS))
    assert np.allclose(face_color(m, 0), [1, 0, 1]) and np.allclose(face_color(m, 1), [0, 0, 1])


def test_colors_per_vertex_without_and_with_index():
    m = tessellate(ifs(color=Node("Color", color=COLS), **TWO_QUADS))
    xyz = m.positions
    # without colorIndex: colour k belongs to coordinate k wherever it is used
    for k, p in enumerate(TWO_QUADS["points"]):
        at = np.all(np.isclose(xyz, p), axis=1)
        assert np.allclose(m.colors[at, :3], COLS[k])
    # with colorIndex parallel to coordIndex: the shared vertex 1 gets different colours per face
    ci = [0, 0, 0, 0, -1, 3, 3, 3, 3, -1]
    m = tessellate(ifs(color=Node("Color", color=COLS), colorIndex=ci, **TWO_QUADS))
    assert np.allclose(face_color(m, 0), [1, 0, 0]) and np.allclose(face_color(m, 1), [1, 1, 0])
    assert m.colors[:, 3].min() == 1.0


def test_color_rgba_alpha():
    m = tessellate(ifs(points=L_POINTS[:3], coordIndex=[0, 1, 2],
                       color=Node("ColorRGBA", color=[[1, 0, 0, 0.25], [0, 1, 0, 0.5], [0, 0, 1, 1]])))
    assert sorted(m.colors[:, 3].tolist()) == [0.25, 0.5, 1.0]


def test_normals_per_face_and_per_vertex_indices():
    normals = Node("Normal", vector=[[0, 0, 1], [1, 0, 0], [0, 1, 0]])
    m = tessellate(ifs(normal=normals, normalPerVertex=False, normalIndex=[2, 1], **TWO_QUADS))
    n = m.normals.reshape(-1, 3, 3)
    assert np.allclose(n[:2], [0, 1, 0]) and np.allclose(n[2:], [1, 0, 0])
    m = tessellate(ifs(normal=normals, normalIndex=[1] * 4 + [-1] + [2] * 4 + [-1], **TWO_QUADS))
    n = m.normals.reshape(-1, 3, 3)
    assert np.allclose(n[:2], [1, 0, 0]) and np.allclose(n[2:], [0, 1, 0])


def folded_pair(**kw):
    # two faces sharing the edge x = 1, folded by 90°: face normals +Z and +X
    pts = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [1, 0, -1], [1, 1, -1]]
    return tessellate(ifs(points=pts, coordIndex=[0, 1, 2, 3, -1, 1, 4, 5, 2, -1], **kw))


def test_crease_angle_zero_is_faceted_above_pi_is_smooth():
    n = folded_pair(creaseAngle=0.0).normals.reshape(-1, 3, 3)
    assert np.allclose(n[:2], [0, 0, 1]) and np.allclose(n[2:], [1, 0, 0])
    m = folded_pair(creaseAngle=3.2)
    on_edge = np.isclose(m.positions[:, 0], 1) & np.isclose(m.positions[:, 2], 0)
    assert np.allclose(m.normals[on_edge], [np.sqrt(0.5), 0, np.sqrt(0.5)], atol=1e-6)
    off = np.isclose(m.positions[:, 0], 0)
    assert np.allclose(m.normals[off], [0, 0, 1])
    # 90° fold with crease 1.6 rad (> 90°) smooths, with 1.5 rad keeps the edge sharp
    assert np.allclose(folded_pair(creaseAngle=1.6).normals[on_edge], m.normals[on_edge], atol=1e-6)
    assert np.allclose(folded_pair(creaseAngle=1.5).normals[on_edge][:1], [[0, 0, 1]]) or \
        np.allclose(folded_pair(creaseAngle=1.5).normals[on_edge][:1], [[1, 0, 0]])


def test_default_texture_mapping_on_box_shaped_ifs():
    # 4 × 2 × 1 box: S along X (0..1), T along Y (0..2/4)
    lo, hi = np.array([1.0, -1.0, 3.0]), np.array([5.0, 1.0, 4.0])
    pts = [[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
    faces = [0, 1, 3, 2, -1, 4, 6, 7, 5, -1, 0, 4, 5, 1, -1, 2, 3, 7, 6, -1, 0, 2, 6, 4, -1, 1, 5, 7, 3, -1]
    m = tessellate(ifs(points=pts, coordIndex=faces))
    p = m.positions.astype(np.float64)
    expected = np.stack([(p[:, 0] - 1) / 4, (p[:, 1] + 1) / 4], axis=1)
    assert np.allclose(m.texcoords[0], expected)
    assert default_texcoords(np.array([[0, 0, 0], [1, 1, 1]], float)).tolist() == [[0, 0], [1, 1]]


def test_texcoord_index_and_multi_texture_coordinate():
    quad = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]
    tc1 = Node("TextureCoordinate", point=[[0, 0], [1, 0], [1, 1], [0, 1]])
    tc2 = Node("TextureCoordinate", point=[[0, 0.8], [1, 0.8], [1, 1], [0, 1]])
    m = tessellate(ifs(points=quad, coordIndex=[0, 1, 2, 3],
                       texCoord=Node("MultiTextureCoordinate", texCoord=[tc1, tc2])))
    assert len(m.texcoords) == 2
    assert np.allclose(m.texcoords[0], m.positions[:, :2])
    assert np.allclose(m.texcoords[1][:, 1], 0.8 + 0.2 * m.positions[:, 1])
    m = tessellate(ifs(points=quad, coordIndex=[0, 1, 2, 3], texCoord=tc1, texCoordIndex=[2, 3, 0, 1]))
    assert np.allclose(m.texcoords[0], 1 - m.positions[:, :2])


def test_texture_coordinate_generator_coord():
    quad = [[0, 0, 0], [2, 0, 0], [2, 3, 0], [0, 3, 0]]
    m = tessellate(ifs(points=quad, coordIndex=[0, 1, 2, 3],
                       texCoord=Node("TextureCoordinateGenerator", mode="COORD")))
    assert np.allclose(m.texcoords[0], m.positions[:, :2])


def test_indexed_quad_set_matches_equivalent_ifs():
    pts = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 2, 0], [1, 2, 0], [1, 3, 0], [0, 3, 0]]
    q = tessellate(Node("IndexedQuadSet", coord=Node("Coordinate", point=pts), index=list(range(8)),
                        color=Node("Color", color=[[1, 0, 0], [0, 0, 1]]), colorPerVertex=False))
    f = tessellate(ifs(points=pts, coordIndex=[0, 1, 2, 3, -1, 4, 5, 6, 7],
                       color=Node("Color", color=[[1, 0, 0], [0, 0, 1]]), colorPerVertex=False))
    for a in ("positions", "normals", "colors"):
        assert np.allclose(getattr(q, a), getattr(f, a))
    assert np.allclose(q.texcoords[0], f.texcoords[0])


def test_line_set_and_point_set():
    pts = [[0, 0, 0], [1, 0, 0], [1, 1, 0]]
    ls = tessellate(Node("IndexedLineSet", coord=Node("Coordinate", point=pts), coordIndex=[0, 1, 2, -1, 2, 0],
                         color=Node("Color", color=[[1, 0, 0], [0, 1, 0]]), colorPerVertex=False))
    assert isinstance(ls, LineSet) and len(ls.positions) == 6
    assert ls.colors[:4, 0].tolist() == [1, 1, 1, 1] and ls.colors[4:, 1].tolist() == [1, 1]
    ps = tessellate(Node("PointSet", coord=Node("Coordinate", point=pts)), transform_matrix((0, 0, 5)))
    assert isinstance(ps, PointCloud) and ps.positions[:, 2].tolist() == [5, 5, 5]


def test_box_faces_are_upright_from_outside():
    m = tessellate(Node("Box", size=[2, 4, 6]))
    assert np.allclose(np.abs(m.positions), [1, 2, 3])
    n, tc, p = m.normals, m.texcoords[0], m.positions.astype(float)
    checks = {(0, 0, 1): (p[:, 0] / 2 + 0.5, p[:, 1] / 4 + 0.5),     # front: s +X, t +Y
              (0, 0, -1): (-p[:, 0] / 2 + 0.5, p[:, 1] / 4 + 0.5),   # back: s −X
              (1, 0, 0): (-p[:, 2] / 6 + 0.5, p[:, 1] / 4 + 0.5),    # right: s −Z
              (-1, 0, 0): (p[:, 2] / 6 + 0.5, p[:, 1] / 4 + 0.5),    # left: s +Z
              (0, 1, 0): (p[:, 0] / 2 + 0.5, -p[:, 2] / 6 + 0.5),    # top: t −Z
              (0, -1, 0): (p[:, 0] / 2 + 0.5, p[:, 2] / 6 + 0.5)}    # bottom: t +Z
    for normal, (s, t) in checks.items():
        on = np.all(np.isclose(n, normal), axis=1)
        assert on.sum() == 6
        assert np.allclose(tc[on, 0], s[on]) and np.allclose(tc[on, 1], t[on])
    assert areas(m).sum() == pytest.approx(2 * (8 + 12 + 24))


def test_sphere_on_surface_area_and_texcoords():
    m = sphere_mesh(2.0, 48, 24)
    assert np.allclose(np.linalg.norm(m.positions, axis=1), 2.0, atol=1e-5)
    assert areas(m).sum() == pytest.approx(4 * np.pi * 4, rel=0.01)
    tc, p = m.texcoords[0], m.positions
    # s: 0 at the back (−Z), 0.25 at −X, 0.5 at +Z, 0.75 at +X; t: latitude from the south pole
    for point, s in (((0, 0, 2), 0.5), ((2, 0, 0), 0.75), ((-2, 0, 0), 0.25)):
        at = np.all(np.isclose(p, point, atol=1e-5), axis=1)
        assert at.any() and np.allclose(tc[at, 0], s) and np.allclose(tc[at, 1], 0.5)
    assert np.allclose(tc[:, 1], np.arccos(-p[:, 1] / 2) / np.pi, atol=1e-5)
    assert np.allclose(m.normals, p / 2, atol=1e-5)


def test_cylinder_and_cone_surfaces_areas_and_caps():
    c = cylinder_mesh(1.0, 3.0, 64)
    p = c.positions.astype(float)
    side = np.isclose(np.abs(c.normals[:, 1]), 0)
    assert np.allclose(np.hypot(p[side, 0], p[side, 2]), 1.0, atol=1e-5)
    assert areas(c).sum() == pytest.approx(2 * np.pi * 3 + 2 * np.pi, rel=0.01)
    top = np.isclose(c.normals[:, 1], 1)
    assert np.allclose(c.texcoords[0][top], np.stack([0.5 + p[top, 0] / 2, 0.5 - p[top, 2] / 2], 1))
    bottom = np.isclose(c.normals[:, 1], -1)
    assert np.allclose(c.texcoords[0][bottom], np.stack([0.5 + p[bottom, 0] / 2, 0.5 + p[bottom, 2] / 2], 1))
    k = cone_mesh(1.0, 2.0, 64, 4)
    q = k.positions.astype(float)
    sideq = ~np.isclose(k.normals[:, 1], -1)
    # on the side: radius = (1 − t) at height −1 + 2t
    t = k.texcoords[0][sideq, 1]
    assert np.allclose(np.hypot(q[sideq, 0], q[sideq, 2]), 1 - t, atol=1e-5)
    assert np.allclose(q[sideq, 1], -1 + 2 * t, atol=1e-5)
    assert areas(k).sum() == pytest.approx(np.pi * np.sqrt(5) + np.pi, rel=0.01)


def test_primitives_face_outward_and_world_transform():
    for m in (sphere_mesh(1, 16, 8), cylinder_mesh(1, 2, 16), cone_mesh(1, 2, 16, 2),
              tessellate(Node("Box"))):
        p = m.positions.reshape(-1, 3, 3).astype(float)
        g = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
        assert np.all(np.einsum("ij,ij->i", g, m.normals.reshape(-1, 3, 3).mean(1)) > 0)
    M = transform_matrix((1, 2, 3), (0, 1, 0, np.pi / 2), (2, 1, 1))
    w = tessellate(Node("Box"), M)
    b = tessellate(Node("Box"))
    assert np.allclose(w.positions, b.positions @ M[:3, :3].T + M[:3, 3], atol=1e-6)
    p = w.positions.reshape(-1, 3, 3).astype(float)
    g = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    assert np.all(np.einsum("ij,ij->i", g, w.normals.reshape(-1, 3, 3).mean(1)) > 0)
    mirrored = transform_mesh(b, np.diag([-1.0, 1, 1, 1]))
    p = mirrored.positions.reshape(-1, 3, 3).astype(float)
    g = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    assert np.all(np.einsum("ij,ij->i", g, mirrored.normals.reshape(-1, 3, 3).mean(1)) > 0)


def test_large_convex_ifs_is_the_fan_of_each_face():
    # A large convex IFS goes through the vectorised path; its triangles must be the
    # plain fan (a b c), (a c d) of every quad, in face order (speed: bench_parse/raster).
    n = 200_000
    rng = np.random.default_rng(0)
    pts = rng.random((n, 3))
    quads = rng.integers(0, n, (n, 4))
    ci = np.concatenate([quads, -np.ones((n, 1), int)], axis=1).ravel()
    m = tessellate(ifs(points=pts, coordIndex=ci))
    assert m.n_triangles == 2 * n
    fan = np.stack([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]], axis=1).reshape(-1, 3)
    assert np.allclose(m.positions.reshape(-1, 3, 3), pts[fan], atol=1e-6)
