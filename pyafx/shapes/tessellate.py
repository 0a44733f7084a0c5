"""Geometry nodes → the renderer's currency (:class:`~pyafx.drawables.TriangleMesh`,
:class:`~pyafx.drawables.LineSet`, :class:`~pyafx.drawables.PointCloud`).

Everything is built in object space as flat per-corner arrays (3 rows per
triangle) and then moved to world space by a 4×4 matrix (:func:`transform_mesh`:
points by the matrix, normals by its inverse transpose, winding flipped when the
matrix mirrors). Appearance (material, textures) is *not* set here; see
``shapes/appearance.py`` and ``shapes/drawables_from_nodes.py``.

Rules implemented (ISO/IEC 14772-1 = VRML97, ISO/IEC 19775-1 = X3D):

* IndexedFaceSet (VRML97 §6.23): faces of any size; ``convex TRUE`` faces are fan
  triangulated (vectorised); with ``convex FALSE`` the faces that are not convex
  in their own plane (a vectorised test) are ear clipped, the rest fanned;
  ``ccw FALSE`` flips the winding; ``colorPerVertex`` / ``normalPerVertex`` with
  and without index arrays; ``creaseAngle`` normal generation; the default
  texture mapping (§6.23: S along the bounding box's largest dimension, T along the
  second, T's range proportional; ties X, Y, Z); Color and X3D ColorRGBA.
* IndexedQuadSet (X3D §32.4.3): each 4 indices a quad; ``index`` serves every
  attribute; generated normals are faceted.
* IndexedLineSet, PointSet → :class:`LineSet`, :class:`PointCloud`.
* Box §6.4, Sphere §6.42, Cylinder §6.17, Cone §6.11 with the spec's texture
  mapping: Box faces each carry the whole image, upright seen from outside with +Y
  up (top: seen from above with −Z up; bottom: from below with +Z up); sphere,
  cylinder and cone sides wrap counter-clockwise seen from above starting at the
  back (−Z), so s = 0.5 at +Z and 0.75 at +X; caps are cut out of the unit square.
* Texture coordinates: TextureCoordinate, X3D MultiTextureCoordinate (one set per
  entry) and TextureCoordinateGenerator (:func:`generate_texcoords`).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from pyafx.drawables import LineSet, PointCloud, TriangleMesh, apply_points as _apply_points
from pyafx.base.errors import ValidationError

__all__ = [
    "TessellationLevels", "tessellate", "transform_mesh",
    "triangulate_faces", "polygon_normals", "default_texcoords", "generate_texcoords",
    "box_mesh", "sphere_mesh", "cylinder_mesh", "cone_mesh",
]


# ----------------------------------------------------------------------------- types
@dataclass(frozen=True)
class TessellationLevels:
    """How finely the quadric primitives are cut.

    Attributes
    ----------
    sphere_slices, sphere_stacks : int
        Longitude × latitude divisions of a Sphere.
    cylinder_slices : int
        Divisions around a Cylinder.
    cone_slices, cone_stacks : int
        Divisions around / along a Cone's side.
    """

    sphere_slices: int = 48
    sphere_stacks: int = 24
    cylinder_slices: int = 48
    cone_slices: int = 48
    cone_stacks: int = 4


def _unit_rows(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=1, keepdims=True)
    return v / np.maximum(n, 1e-30)


# ----------------------------------------------------------------------------- transform
def transform_mesh(mesh: TriangleMesh, matrix: np.ndarray | None) -> TriangleMesh:
    """Move a mesh by a 4×4 affine matrix.

    Points go through the matrix, normals through the inverse transpose of its
    3×3 part (renormalised). A mirroring matrix (negative determinant) would turn
    counter-clockwise triangles clockwise, so the corners 1 and 2 of every
    triangle are swapped to keep the front face front.

    Parameters
    ----------
    mesh : TriangleMesh
    matrix : (4, 4) float or None
        None ⇒ the mesh itself.

    Examples
    --------
    >>> import numpy as np
    >>> m = TriangleMesh(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32),
    ...                  normals=np.tile([0, 0, 1.0], (3, 1)))
    >>> mirror = np.diag([-1.0, 1.0, 1.0, 1.0])
    >>> w = transform_mesh(m, mirror)
    >>> w.positions.tolist(), w.normals[0].tolist()
    ([[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]], [0.0, 0.0, 1.0])
    """
    if matrix is None:
        return mesh
    m = np.asarray(matrix, np.float64)
    if np.array_equal(m, np.eye(4)):
        return mesh
    lin = m[:3, :3]
    pos = _apply_points(m, mesh.positions)
    nrm = None
    if mesh.normals is not None:
        nrm = _unit_rows(mesh.normals.astype(np.float64) @ np.linalg.inv(lin)).astype(np.float32)
    out = replace(mesh, positions=pos, normals=nrm)
    if np.linalg.det(lin) < 0:
        out = _swap_winding(out)
    return out


def _swap_winding(mesh: TriangleMesh) -> TriangleMesh:
    """Swap corners 1 and 2 of every triangle in every per-corner array."""
    order = np.arange(len(mesh.positions)).reshape(-1, 3)[:, [0, 2, 1]].ravel()
    pick = lambda a: None if a is None else a[order]  # noqa: E731
    return replace(mesh, positions=mesh.positions[order], normals=pick(mesh.normals),
                   colors=pick(mesh.colors), texcoords=[t[order] for t in mesh.texcoords])


# ----------------------------------------------------------------------------- faces
@dataclass
class _Faces:
    """Polygons of an indexed face list.

    ``corner_pos`` are positions in the original coordIndex array (so index arrays
    parallel to coordIndex can be read at them), ``corner_face`` the VRML face
    number of each corner, ``start``/``size`` each face's run in the corner list.
    """

    corner_pos: np.ndarray     # (C,) int64
    corner_vert: np.ndarray    # (C,) int64 — coordinate index
    corner_face: np.ndarray    # (C,) int64
    start: np.ndarray          # (F,) int64
    size: np.ndarray           # (F,) int64
    n_faces: int


def _split_faces(coord_index: np.ndarray) -> _Faces:
    ci = np.asarray(coord_index, np.int64).ravel()
    is_sep = ci < 0
    # VRML face k is the k-th run between -1 separators; a trailing -1 adds none.
    face_of_pos = np.concatenate([[0], np.cumsum(is_sep)[:-1]]) if len(ci) else np.zeros(0, np.int64)
    n_faces = int(is_sep.sum()) + (1 if len(ci) and not is_sep[-1] else 0)
    corner_pos = np.flatnonzero(~is_sep)
    corner_face = face_of_pos[corner_pos]
    size = np.bincount(corner_face, minlength=n_faces).astype(np.int64)
    start = np.concatenate([[0], np.cumsum(size)[:-1]]).astype(np.int64)
    return _Faces(corner_pos, ci[corner_pos], corner_face, start, size, n_faces)


def _ring_neighbours(faces: _Faces) -> tuple[np.ndarray, np.ndarray]:
    """Previous and next corner (in corner-list numbering) of every corner of its face."""
    C = len(faces.corner_pos)
    f = faces.corner_face
    s, n = faces.start[f], faces.size[f]
    local = np.arange(C) - s
    return s + (local - 1) % n, s + (local + 1) % n


def _newell(points: np.ndarray, faces: _Faces, nxt: np.ndarray) -> np.ndarray:
    """Newell normal of every face (length = 2 × area for planar faces), (F, 3) float64."""
    p = points[faces.corner_vert]
    q = points[faces.corner_vert[nxt]]
    c = np.cross(p, q)
    out = np.zeros((faces.n_faces, 3))
    for k in range(3):
        out[:, k] = np.bincount(faces.corner_face, weights=c[:, k], minlength=faces.n_faces)
    return out


def _fan(faces: _Faces, which: np.ndarray) -> np.ndarray:
    """Fan triangles ``(T, 3)`` (corner-list numbering) of the faces ``which``."""
    nt = np.maximum(faces.size[which] - 2, 0)
    fid = np.repeat(which, nt)
    k = np.arange(int(nt.sum())) - np.repeat(np.cumsum(nt) - nt, nt)
    s = faces.start[fid]
    return np.stack([s, s + k + 1, s + k + 2], axis=1)


def _ear_clip_2d(xy: np.ndarray) -> list[tuple[int, int, int]]:
    """Ear clipping of one simple polygon given counter-clockwise in 2-D.

    Returns local-index triangles. A polygon that has no ear left (self-
    intersecting or degenerate input) has its remainder fanned, so every corner
    still ends up in some triangle.
    """
    idx = list(range(len(xy)))
    tris: list[tuple[int, int, int]] = []
    scale = float(np.ptp(xy, axis=0).max()) or 1.0
    eps = 1e-12 * scale * scale
    while len(idx) > 3:
        m = len(idx)
        P = xy[idx]
        for k in range(m):
            a, b, c = P[k - 1], P[k], P[(k + 1) % m]
            turn = (b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0])
            if turn <= eps:
                continue                        # reflex or flat corner: not an ear
            others = np.delete(P, [(k - 1) % m, k, (k + 1) % m], axis=0)
            # drop duplicates of the ear's own corners (polygons touching themselves)
            same = (np.all(others == a, axis=1) | np.all(others == b, axis=1)
                    | np.all(others == c, axis=1))
            o = others[~same]
            if len(o):
                d1 = (b[0] - a[0]) * (o[:, 1] - a[1]) - (b[1] - a[1]) * (o[:, 0] - a[0])
                d2 = (c[0] - b[0]) * (o[:, 1] - b[1]) - (c[1] - b[1]) * (o[:, 0] - b[0])
                d3 = (a[0] - c[0]) * (o[:, 1] - c[1]) - (a[1] - c[1]) * (o[:, 0] - c[0])
                if np.any((d1 >= -eps) & (d2 >= -eps) & (d3 >= -eps)):
                    continue                    # another corner inside: not an ear
            tris.append((idx[k - 1], idx[k], idx[(k + 1) % m]))
            del idx[k]
            break
        else:
            break
    tris.extend((idx[0], idx[j], idx[j + 1]) for j in range(1, len(idx) - 1))
    return tris


def triangulate_faces(points: np.ndarray, coord_index, *, convex: bool = True
                      ) -> tuple[np.ndarray, np.ndarray]:
    """Triangulate an IndexedFaceSet's polygons.

    Parameters
    ----------
    points : (N, 3) float
        Coordinates.
    coord_index : (K,) int
        VRML ``coordIndex`` (faces separated by −1).
    convex : bool
        The node's ``convex``; False ⇒ faces that are not convex in their own
        plane are ear clipped (others are still fanned, which is exact for them).

    Returns
    -------
    tri_pos : (T, 3) int64
        Per triangle corner, the *position in* ``coord_index`` (so arrays parallel
        to coordIndex — normalIndex, texCoordIndex … — can be read there).
    tri_face : (T,) int64
        The VRML face number of each triangle.

    Examples
    --------
    >>> import numpy as np
    >>> L = np.array([[0, 0, 0], [2, 0, 0], [2, 1, 0], [1, 1, 0], [1, 2, 0], [0, 2, 0]], float)
    >>> pos, face = triangulate_faces(L, [0, 1, 2, 3, 4, 5, -1], convex=False)
    >>> p = L[np.array([0, 1, 2, 3, 4, 5, -1])[pos]]
    >>> float(0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1).sum())
    3.0
    """
    pts = np.asarray(points, np.float64).reshape(-1, 3)
    faces = _split_faces(coord_index)
    tri = _triangulate(pts, faces, convex)
    return faces.corner_pos[tri], faces.corner_face[tri[:, 0]]


def _triangulate(pts: np.ndarray, faces: _Faces, convex: bool) -> np.ndarray:
    """Triangles (T, 3) in corner-list numbering, in face order."""
    usable = np.flatnonzero(faces.size >= 3)
    if convex:
        return _fan(faces, usable)
    prev, nxt = _ring_neighbours(faces)
    normal = _newell(pts, faces, nxt)
    p = pts[faces.corner_vert]
    turn = np.einsum("ij,ij->i", np.cross(p - p[prev], p[nxt] - p), normal[faces.corner_face])
    # scale-free tolerance: relative to |edge|² × |normal|
    tol = 1e-9 * np.einsum("ij,ij->i", p - p[prev], p - p[prev]) * np.linalg.norm(
        normal[faces.corner_face], axis=1)
    reflex = np.bincount(faces.corner_face, weights=(turn < -tol), minlength=faces.n_faces) > 0
    fan_faces = usable[~reflex[usable]]
    clip_faces = usable[reflex[usable]]
    if len(clip_faces) == 0:
        return _fan(faces, fan_faces)
    parts, order = [_fan(faces, fan_faces)], [np.repeat(fan_faces, faces.size[fan_faces] - 2)]
    for f in clip_faces:
        s, n = int(faces.start[f]), int(faces.size[f])
        local = pts[faces.corner_vert[s:s + n]]
        axis = int(np.argmax(np.abs(normal[f])))
        keep = [a for a in range(3) if a != axis]
        xy = local[:, keep]
        if normal[f, axis] < 0:                  # dropping the axis mirrored the polygon
            xy = xy[:, ::-1]
        t = np.asarray(_ear_clip_2d(xy), np.int64).reshape(-1, 3) + s
        parts.append(t)
        order.append(np.full(len(t), f))
    tri = np.concatenate(parts)
    return tri[np.argsort(np.concatenate(order), kind="stable")]


# ----------------------------------------------------------------------------- normals
def polygon_normals(points: np.ndarray, faces: _Faces, crease_angle_rad: float) -> np.ndarray:
    """Generated per-corner normals ``(C, 3) float64`` of polygons (VRML97 §6.23).

    Each corner of face f gets the mean of the unit face normals of the faces that
    share its vertex and whose normal makes an angle below ``crease_angle_rad``
    with f's (f itself always counts): smooth across gentle edges, faceted across
    sharp ones. ``0`` ⇒ faceted, ``≥ π`` ⇒ smooth everywhere.
    """
    prev, nxt = _ring_neighbours(faces)
    fn = _unit_rows(_newell(points, faces, nxt))
    cf = faces.corner_face
    if crease_angle_rad <= 0 or len(cf) == 0:
        return fn[cf]
    cv = faces.corner_vert
    if crease_angle_rad >= np.pi:
        acc = np.zeros((int(cv.max()) + 1, 3))
        np.add.at(acc, cv, fn[cf])
        return _unit_rows(acc[cv])
    # Pairs (corner i, corner j) sharing a vertex, built group by group after sorting.
    order = np.argsort(cv, kind="stable")
    sv = cv[order]
    bounds = np.flatnonzero(np.diff(sv)) + 1
    g_start = np.concatenate([[0], bounds])
    g_len = np.diff(np.concatenate([g_start, [len(sv)]]))
    group = np.repeat(np.arange(len(g_start)), g_len)          # group of sorted corner
    reps = g_len[group]
    i_sorted = np.repeat(np.arange(len(sv)), reps)
    j_sorted = np.repeat(g_start[group], reps) + (
        np.arange(int(reps.sum())) - np.repeat(np.cumsum(reps) - reps, reps))
    ci, cj = order[i_sorted], order[j_sorted]
    cos_lim = np.cos(crease_angle_rad)
    ok = (np.einsum("ij,ij->i", fn[cf[ci]], fn[cf[cj]]) > cos_lim) | (cf[ci] == cf[cj])
    # a face that uses the vertex twice counts once: keep the first corner of each (i, face)
    ci, cj = ci[ok], cj[ok]
    key = ci * (faces.n_faces + 1) + cf[cj]
    _, first = np.unique(key, return_index=True)
    ci, cj = ci[first], cj[first]
    acc = np.zeros((len(cf), 3))
    np.add.at(acc, ci, fn[cf[cj]])
    return _unit_rows(acc)


# ----------------------------------------------------------------------------- texcoords
def default_texcoords(points: np.ndarray, box_points: np.ndarray | None = None) -> np.ndarray:
    """VRML97 §6.23 default texture coordinates of ``(N, 3)`` points → ``(N, 2) float32``.

    S runs 0 → 1 along the bounding box's largest dimension, T along the second
    largest, from 0 to (second size / largest size); ties go X, then Y, then Z.

    Examples
    --------
    >>> import numpy as np
    >>> default_texcoords(np.array([[0, 0, 0], [4, 2, 1]], float)).tolist()
    [[0.0, 0.0], [1.0, 0.5]]
    """
    p = np.asarray(points, np.float64).reshape(-1, 3)
    if len(p) == 0:
        return np.zeros((0, 2), np.float32)
    b = p if box_points is None else np.asarray(box_points, np.float64).reshape(-1, 3)
    lo, size = b.min(axis=0), np.ptp(b, axis=0)
    # stable sort of −size keeps X before Y before Z on ties
    s_axis, t_axis = np.argsort(-size, kind="stable")[:2]
    big = size[s_axis] if size[s_axis] > 0 else 1.0
    return np.stack([(p[:, s_axis] - lo[s_axis]) / big,
                     (p[:, t_axis] - lo[t_axis]) / big], axis=1).astype(np.float32)


#: TextureCoordinateGenerator modes :func:`generate_texcoords` implements.
GENERATOR_MODES = ("SPHERE", "CAMERASPACENORMAL", "CAMERASPACEPOSITION",
                   "CAMERASPACEREFLECTIONVECTOR", "SPHERE-LOCAL", "COORD", "COORD-EYE")


def generate_texcoords(mode: str, positions: np.ndarray, normals: np.ndarray,
                       world_matrix: np.ndarray | None = None,
                       view_matrix: np.ndarray | None = None) -> np.ndarray:
    """X3D TextureCoordinateGenerator (19775-1 §18.4.8) at corners → ``(M, 2) float32``.

    Parameters
    ----------
    mode : str
        One of :data:`GENERATOR_MODES`. ``COORD``: object-space (x, y);
        ``COORD-EYE``/``CAMERASPACEPOSITION``: camera-space (x, y);
        ``CAMERASPACENORMAL``: camera-space normal (x, y); ``SPHERE``: OpenGL sphere
        map of the camera-space reflection vector; ``SPHERE-LOCAL``: 0.5·n + 0.5 of
        the object-space normal; ``CAMERASPACEREFLECTIONVECTOR``: reflection (x, y).
        Others (NOISE, NOISE-EYE, SPHERE-REFLECT, SPHERE-REFLECT-LOCAL) raise.
    positions, normals : (M, 3) float
        Object space.
    world_matrix, view_matrix : (4, 4) float, optional
        Object → world and world → camera (identity when None). Only the first two
        texture-coordinate components are produced (2-D textures).

    Examples
    --------
    >>> import numpy as np
    >>> generate_texcoords("COORD", np.array([[0.25, 0.5, 9.0]]), np.array([[0, 0, 1.0]])).tolist()
    [[0.25, 0.5]]
    """
    m = mode.strip().upper()
    p = np.asarray(positions, np.float64).reshape(-1, 3)
    n = np.asarray(normals, np.float64).reshape(-1, 3)
    if m == "COORD":
        return p[:, :2].astype(np.float32)
    if m == "SPHERE-LOCAL":
        return (0.5 * _unit_rows(n)[:, :2] + 0.5).astype(np.float32)
    if m not in GENERATOR_MODES:
        raise ValidationError(f"TextureCoordinateGenerator mode {mode!r} is not supported "
                              f"(supported: {', '.join(GENERATOR_MODES)})")
    mv = (np.eye(4) if view_matrix is None else np.asarray(view_matrix, np.float64)) @ (
        np.eye(4) if world_matrix is None else np.asarray(world_matrix, np.float64))
    pe = p @ mv[:3, :3].T + mv[:3, 3]
    ne = _unit_rows(n @ np.linalg.inv(mv[:3, :3]))
    if m in ("COORD-EYE", "CAMERASPACEPOSITION"):
        return pe[:, :2].astype(np.float32)
    if m == "CAMERASPACENORMAL":
        return ne[:, :2].astype(np.float32)
    u = _unit_rows(pe)
    r = u - 2.0 * np.einsum("ij,ij->i", ne, u)[:, None] * ne
    if m == "CAMERASPACEREFLECTIONVECTOR":
        return r[:, :2].astype(np.float32)
    # SPHERE: OpenGL GL_SPHERE_MAP
    mm = 2.0 * np.sqrt(r[:, 0] ** 2 + r[:, 1] ** 2 + (r[:, 2] + 1.0) ** 2)
    return (r[:, :2] / np.maximum(mm, 1e-30)[:, None] + 0.5).astype(np.float32)


# ----------------------------------------------------------------------------- indexed sets
def _node_array(node, name: str, width: int) -> np.ndarray | None:
    if node is None:
        return None
    a = np.asarray(node.get(name), np.float64)
    return a.reshape(-1, width)


def _color_array(color_node) -> np.ndarray | None:
    """RGBA ``(N, 4)`` of a Color (alpha 1) or ColorRGBA node."""
    if color_node is None:
        return None
    if color_node.type_name == "ColorRGBA":
        return _node_array(color_node, "color", 4)
    c = _node_array(color_node, "color", 3)
    return np.concatenate([c, np.ones((len(c), 1))], axis=1)


def _lookup(values: np.ndarray, index: np.ndarray, what: str) -> np.ndarray:
    if len(index) and (index.min() < 0 or index.max() >= len(values)):
        bad = int(index[(index < 0) | (index >= len(values))][0])
        raise ValidationError(f"{what}: index {bad} outside 0..{len(values) - 1}")
    return values[index]


def _check_coord_index(ci: np.ndarray, n_points: int, what: str) -> None:
    """Every coordIndex entry is −1 (separator) or in ``0..n_points − 1``, else a
    ValidationError worded like :func:`pyafx.check`'s (position and value)."""
    bad = np.flatnonzero((ci < -1) | (ci >= n_points))
    if len(bad):
        k = int(bad[0])
        raise ValidationError(f"{what}[{k}] = {int(ci[k])} is out of range: there are {n_points} "
                              f"values to index (-1 ends a face or polyline)")


def _attribute(values: np.ndarray, per_vertex: bool, index, coord_index: np.ndarray,
               tri_pos: np.ndarray, tri_face: np.ndarray, what: str) -> np.ndarray:
    """Per-corner ``(T*3, K)`` values by VRML97 §6.23's four cases.

    per vertex + index: ``index[position in coordIndex]``; per vertex, no index:
    ``coordIndex[...]``; per face + index: ``index[face]``; per face, no index: face.
    """
    idx = np.asarray(index if index is not None else [], np.int64).ravel()
    if per_vertex:
        src = idx if len(idx) else coord_index
        if len(idx) and tri_pos.max(initial=-1) >= len(idx):
            raise ValidationError(f"{what}: index array shorter than coordIndex")
        k = src[tri_pos.ravel()]
    else:
        if len(idx) and tri_face.max(initial=-1) >= len(idx):
            raise ValidationError(f"{what}: fewer indices than faces")
        k = np.repeat(idx[tri_face] if len(idx) else tri_face, 3)
    return _lookup(values, k, what)


def _texcoord_sets(tc_node, corner_xyz, corner_nrm, texcoord_index, coord_index, tri_pos,
                   tri_face, all_points, world_matrix, view_matrix, label) -> list[np.ndarray]:
    """One ``(T*3, 2)`` set per texture-coordinate node (MultiTextureCoordinate: per entry)."""
    if tc_node is None:
        return [_attribute(default_texcoords(all_points[0], all_points[1]), True, None, coord_index, tri_pos,
                           tri_face, label)]
    nodes = (list(tc_node.get("texCoord")) if tc_node.type_name == "MultiTextureCoordinate"
             else [tc_node])
    out = []
    for n in nodes:
        if n is None:
            continue
        if n.type_name == "TextureCoordinateGenerator":
            out.append(generate_texcoords(n.get("mode"), corner_xyz, corner_nrm,
                                          world_matrix, view_matrix))
        else:
            out.append(_attribute(_node_array(n, "point", 2), True, texcoord_index, coord_index,
                                  tri_pos, tri_face, f"{label}.texCoordIndex"))
    return out


def _indexed_mesh(geom, coord_index: np.ndarray, *, convex: bool, crease_angle_rad: float,
                  index_field: dict, world_matrix, view_matrix) -> TriangleMesh:
    """The IndexedFaceSet / IndexedQuadSet core. ``index_field`` maps attribute →
    its index array (or None to use ``coord_index``)."""
    label = geom.type_name
    pts = _node_array(geom.get("coord"), "point", 3)
    if pts is None or len(pts) == 0 or len(coord_index) == 0:
        return TriangleMesh(np.zeros((0, 3), np.float32), solid=bool(geom.get("solid")))
    ci = np.asarray(coord_index, np.int64)
    _check_coord_index(ci, len(pts), "index" if label == "IndexedQuadSet" else "coordIndex")
    faces = _split_faces(ci)
    tri = _triangulate(pts, faces, convex)
    ccw = bool(geom.get("ccw"))
    if not ccw:
        tri = tri[:, [0, 2, 1]]
    tri_pos = faces.corner_pos[tri]
    tri_face = faces.corner_face[tri[:, 0]]
    xyz = pts[ci[tri_pos.ravel()]]

    normal_node = geom.get("normal")
    if normal_node is not None and len(normal_node.get("vector")):
        nrm = _unit_rows(_attribute(_node_array(normal_node, "vector", 3),
                                    bool(geom.get("normalPerVertex")), index_field["normal"],
                                    ci, tri_pos, tri_face, f"{label}.normal"))
    else:
        crease = crease_angle_rad if geom.get("normalPerVertex") else 0.0
        gen = polygon_normals(pts, faces, crease)[tri.ravel()]
        nrm = gen if ccw else -gen        # ccw FALSE: the front is the clockwise side

    colors = _color_array(geom.get("color"))
    if colors is not None and len(colors):
        col = _attribute(colors, bool(geom.get("colorPerVertex")), index_field["color"],
                         ci, tri_pos, tri_face, f"{label}.color")
    else:
        col = None
    tcs = _texcoord_sets(geom.get("texCoord"), xyz, nrm, index_field["texCoord"], ci, tri_pos,
                         tri_face, (pts, pts[np.unique(faces.corner_vert)]), world_matrix,
                         view_matrix, label)
    return TriangleMesh(xyz, normals=nrm, colors=col, texcoords=tcs, solid=bool(geom.get("solid")))


def _ifs(geom, levels, world_matrix, view_matrix) -> TriangleMesh:
    return _indexed_mesh(
        geom, np.asarray(geom.get("coordIndex"), np.int64), convex=bool(geom.get("convex")),
        crease_angle_rad=float(geom.get("creaseAngle")),
        index_field={"normal": geom.get("normalIndex"), "color": geom.get("colorIndex"),
                     "texCoord": geom.get("texCoordIndex")},
        world_matrix=world_matrix, view_matrix=view_matrix)


def _iqs(geom, levels, world_matrix, view_matrix) -> TriangleMesh:
    idx = np.asarray(geom.get("index"), np.int64)
    quads = idx[: len(idx) // 4 * 4].reshape(-1, 4)
    # X3D §32.4.3: index serves every attribute; per-face values count quads.
    ci = np.concatenate([quads, -np.ones((len(quads), 1), np.int64)], axis=1).ravel()
    return _indexed_mesh(geom, ci, convex=True, crease_angle_rad=0.0,
                         index_field={"normal": None, "color": None, "texCoord": None},
                         world_matrix=world_matrix, view_matrix=view_matrix)


def _ils(geom, levels, world_matrix, view_matrix) -> LineSet:
    pts = _node_array(geom.get("coord"), "point", 3)
    ci = np.asarray(geom.get("coordIndex"), np.int64)
    if pts is None or len(ci) < 2:
        return LineSet(np.zeros((0, 3), np.float32))
    _check_coord_index(ci, len(pts), "coordIndex")
    nxt_ok = (ci[:-1] >= 0) & (ci[1:] >= 0)
    a = np.flatnonzero(nxt_ok)                      # segment k joins positions a, a + 1
    seg_pos = np.stack([a, a + 1], axis=1)
    polyline = np.concatenate([[0], np.cumsum(ci < 0)[:-1]])[a]
    xyz = _lookup(pts, ci[seg_pos.ravel()], "IndexedLineSet.coordIndex")
    colors = _color_array(geom.get("color"))
    col = None
    if colors is not None and len(colors):
        cidx = np.asarray(geom.get("colorIndex"), np.int64)
        if geom.get("colorPerVertex"):
            k = (cidx if len(cidx) else ci)[seg_pos.ravel()]
        else:
            k = np.repeat(cidx[polyline] if len(cidx) else polyline, 2)
        col = _lookup(colors, k, "IndexedLineSet.color").astype(np.float32)
    return LineSet(xyz.astype(np.float32), col)


def _pointset(geom, levels, world_matrix, view_matrix) -> PointCloud:
    pts = _node_array(geom.get("coord"), "point", 3)
    if pts is None:
        return PointCloud(np.zeros((0, 3), np.float32))
    colors = _color_array(geom.get("color"))
    col = None
    if colors is not None and len(colors):
        if len(colors) < len(pts):
            raise ValidationError(f"PointSet: {len(colors)} colours for {len(pts)} points")
        col = colors[: len(pts)].astype(np.float32)
    return PointCloud(pts.astype(np.float32), col)


# ----------------------------------------------------------------------------- primitives
def _orient(xyz: np.ndarray, want: np.ndarray, *arrays: np.ndarray) -> tuple:
    """Swap corners 1, 2 of triangles whose geometric normal opposes ``want`` (T, 3)."""
    p = xyz.reshape(-1, 3, 3)
    g = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    flip = np.einsum("ij,ij->i", g, want) < 0
    order = np.arange(len(xyz)).reshape(-1, 3)
    order[flip] = order[flip][:, [0, 2, 1]]
    o = order.ravel()
    return (xyz[o],) + tuple(a[o] for a in arrays)


def box_mesh(size=(2.0, 2.0, 2.0)) -> TriangleMesh:
    """A VRML97 Box (§6.4): 12 triangles, each face textured with the whole image.

    Examples
    --------
    >>> m = box_mesh((2, 2, 2))
    >>> m.n_triangles, m.positions.min(axis=0).tolist()
    (12, [-1.0, -1.0, -1.0])
    """
    h = 0.5 * np.asarray(size, np.float64)
    X, Y, Z = np.eye(3)
    # (outward normal, s axis, t axis) with s × t = normal: upright seen from outside
    faces = [(Z, X, Y), (-Z, -X, Y), (X, -Z, Y), (-X, Z, Y), (Y, X, -Z), (-Y, X, Z)]
    st = np.array([[0, 0], [1, 0], [1, 1], [0, 0], [1, 1], [0, 1]], np.float64)
    pos, nrm, tc = [], [], []
    for n, s_ax, t_ax in faces:
        pos.append((n + np.outer(2 * st[:, 0] - 1, s_ax) + np.outer(2 * st[:, 1] - 1, t_ax)) * h)
        nrm.append(np.tile(n, (6, 1)))
        tc.append(st)
    return TriangleMesh(np.concatenate(pos), normals=np.concatenate(nrm),
                        texcoords=[np.concatenate(tc)])


def _param_grid(slices: int, stacks: int, pole_bottom: bool, pole_top: bool) -> np.ndarray:
    """Triangles of a (s, t) grid on [0,1]² as ``(T*3, 2)`` corner parameters.

    A collapsed row (a pole or apex) gets one triangle per slice whose pole corner
    sits at the slice's middle s, so texture and normals stay symmetric there.
    """
    s = np.arange(slices) / slices
    ds = 1.0 / slices
    tris = []
    for i in range(stacks):
        t0, t1 = i / stacks, (i + 1) / stacks
        a, b = np.stack([s, np.full(slices, t0)], 1), np.stack([s + ds, np.full(slices, t0)], 1)
        c, d = np.stack([s + ds, np.full(slices, t1)], 1), np.stack([s, np.full(slices, t1)], 1)
        mid0 = np.stack([s + 0.5 * ds, np.full(slices, t0)], 1)
        mid1 = np.stack([s + 0.5 * ds, np.full(slices, t1)], 1)
        if i == 0 and pole_bottom:
            tris.append(np.stack([mid0, c, d], 1))
        elif i == stacks - 1 and pole_top:
            tris.append(np.stack([a, b, mid1], 1))
        else:
            tris.append(np.stack([a, b, c], 1))
            tris.append(np.stack([a, c, d], 1))
    return np.concatenate(tris).reshape(-1, 2)


def _around(s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit (x, z) direction at wrap parameter s: s = 0 at −Z, counter-clockwise seen
    from +Y, so s = 0.25 at −X, 0.5 at +Z, 0.75 at +X (VRML97 §6.42)."""
    ang = 2.0 * np.pi * s
    return -np.sin(ang), -np.cos(ang)


def sphere_mesh(radius: float = 1.0, slices: int = 48, stacks: int = 24) -> TriangleMesh:
    """A VRML97 Sphere (§6.42): s wraps from the back (−Z) counter-clockwise seen
    from above, t from the south pole (0) to the north pole (1).

    Examples
    --------
    >>> m = sphere_mesh(2.0, 16, 8)
    >>> bool(np.allclose(np.linalg.norm(m.positions, axis=1), 2.0))
    True
    """
    st = _param_grid(slices, stacks, True, True)
    phi = np.pi * st[:, 1]
    x, z = _around(st[:, 0])
    n = np.stack([np.sin(phi) * x, -np.cos(phi), np.sin(phi) * z], axis=1)
    return TriangleMesh(radius * n, normals=n, texcoords=[st])


def _disk(radius: float, y: float, slices: int, up: bool) -> tuple:
    """Cap fan at height y: positions, normals, texcoords (VRML97 §6.17 caps: a
    circle cut from the unit square; top upright when tilted toward +Z, bottom when
    tilted toward −Z, i.e. t runs along −Z on top and +Z underneath)."""
    s = np.arange(slices) / slices
    x0, z0 = _around(s)
    x1, z1 = _around(s + 1.0 / slices)
    zeros = np.zeros(slices)
    ux = np.stack([zeros, x0, x1], 1).ravel()
    uz = np.stack([zeros, z0, z1], 1).ravel()
    pos = np.stack([radius * ux, np.full(len(ux), y), radius * uz], 1)
    n = np.tile([0.0, 1.0 if up else -1.0, 0.0], (len(ux), 1))
    tc = np.stack([0.5 + 0.5 * ux, 0.5 - 0.5 * uz if up else 0.5 + 0.5 * uz], 1)
    return _orient(pos, n[::3], n, tc)


def _solid_of_revolution(parts: list[tuple]) -> TriangleMesh:
    parts = [p for p in parts if p is not None]
    if not parts:
        return TriangleMesh(np.zeros((0, 3), np.float32))
    pos, nrm, tc = (np.concatenate(c) for c in zip(*parts))
    return TriangleMesh(pos, normals=nrm, texcoords=[tc])


def cylinder_mesh(radius: float = 1.0, height: float = 2.0, slices: int = 48, *,
                  side: bool = True, top: bool = True, bottom: bool = True) -> TriangleMesh:
    """A VRML97 Cylinder (§6.17) centred at the origin, axis +Y.

    Examples
    --------
    >>> m = cylinder_mesh(1.0, 2.0, 8, top=False, bottom=False)
    >>> m.n_triangles
    16
    """
    parts = []
    if side:
        st = _param_grid(slices, 1, False, False)
        x, z = _around(st[:, 0])
        n = np.stack([x, np.zeros_like(x), z], 1)
        pos = np.stack([radius * x, height * (st[:, 1] - 0.5), radius * z], 1)
        parts.append((pos, n, st))
    if top:
        parts.append(_disk(radius, 0.5 * height, slices, True))
    if bottom:
        parts.append(_disk(radius, -0.5 * height, slices, False))
    return _solid_of_revolution(parts)


def cone_mesh(bottom_radius: float = 1.0, height: float = 2.0, slices: int = 48, stacks: int = 4,
              *, side: bool = True, bottom: bool = True) -> TriangleMesh:
    """A VRML97 Cone (§6.11): apex at +height/2, side texture wrapping from the back,
    t from the base (0) to the apex (1); bottom cap as Cylinder's.

    Examples
    --------
    >>> m = cone_mesh(1.0, 2.0, 8, 1, bottom=False)
    >>> m.n_triangles, float(m.positions[:, 1].max())
    (8, 1.0)
    """
    parts = []
    if side:
        st = _param_grid(slices, stacks, False, True)
        x, z = _around(st[:, 0])
        r = bottom_radius * (1.0 - st[:, 1])
        pos = np.stack([r * x, height * (st[:, 1] - 0.5), r * z], 1)
        # outward slant normal: radial·height + up·radius
        n = _unit_rows(np.stack([height * x, np.full_like(x, bottom_radius), height * z], 1))
        parts.append((pos, n, st))
    if bottom:
        parts.append(_disk(bottom_radius, -0.5 * height, slices, False))
    return _solid_of_revolution(parts)


def _box(geom, levels, world_matrix, view_matrix):
    return replace(box_mesh(geom.get("size")), solid=bool(geom.get("solid")))


def _sphere(geom, levels, world_matrix, view_matrix):
    return replace(sphere_mesh(float(geom.get("radius")), levels.sphere_slices, levels.sphere_stacks),
                   solid=bool(geom.get("solid")))


def _cylinder(geom, levels, world_matrix, view_matrix):
    return replace(cylinder_mesh(float(geom.get("radius")), float(geom.get("height")),
                                 levels.cylinder_slices, side=bool(geom.get("side")),
                                 top=bool(geom.get("top")), bottom=bool(geom.get("bottom"))),
                   solid=bool(geom.get("solid")))


def _cone(geom, levels, world_matrix, view_matrix):
    return replace(cone_mesh(float(geom.get("bottomRadius")), float(geom.get("height")),
                             levels.cone_slices, levels.cone_stacks, side=bool(geom.get("side")),
                             bottom=bool(geom.get("bottom"))),
                   solid=bool(geom.get("solid")))


def _elevation_grid(geom, levels, world_matrix, view_matrix) -> TriangleMesh:
    from pyafx.shapes.grids import elevation_grid_ifs
    return _ifs(elevation_grid_ifs(geom), levels, world_matrix, view_matrix)


def _extrusion(geom, levels, world_matrix, view_matrix) -> TriangleMesh:
    from pyafx.shapes.grids import extrusion_ifs
    return _ifs(extrusion_ifs(geom), levels, world_matrix, view_matrix)


def _text(geom, levels, world_matrix, view_matrix) -> TriangleMesh:
    from pyafx.shapes.text import text_mesh
    return text_mesh(geom)


_BUILDERS = {
    "ElevationGrid": _elevation_grid, "Extrusion": _extrusion, "Text": _text,
    "IndexedFaceSet": _ifs, "IndexedQuadSet": _iqs, "IndexedLineSet": _ils,
    "PointSet": _pointset, "Box": _box, "Sphere": _sphere, "Cylinder": _cylinder, "Cone": _cone,
}


def tessellate(geometry, world_matrix: np.ndarray | None = None, *,
               levels: TessellationLevels = TessellationLevels(),
               view_matrix: np.ndarray | None = None):
    """A geometry node in world space.

    Parameters
    ----------
    geometry : Node
        IndexedFaceSet, IndexedQuadSet, IndexedLineSet, PointSet, Box, Sphere,
        Cylinder, Cone, ElevationGrid, Extrusion or Text.
    world_matrix : (4, 4) float, optional
        Object → world (identity when None).
    levels : TessellationLevels
    view_matrix : (4, 4) float, optional
        World → camera; only TextureCoordinateGenerator's camera-space modes read it.

    Returns
    -------
    TriangleMesh (no material, no textures; ``texcoords`` has one set, or one per
    MultiTextureCoordinate entry), LineSet, PointCloud, or None for node types
    that draw nothing here (Text …).

    Examples
    --------
    >>> from pyafx.scene.node import Node
    >>> m = tessellate(Node("Box", size=[1, 2, 3]))
    >>> m.n_triangles, m.positions.max(axis=0).tolist()
    (12, [0.5, 1.0, 1.5])
    """
    build = _BUILDERS.get(geometry.type_name)
    if build is None:
        return None
    item = build(geometry, levels, world_matrix, view_matrix)
    if isinstance(item, TriangleMesh):
        return transform_mesh(item, world_matrix)
    return item.transformed(world_matrix) if world_matrix is not None else item

