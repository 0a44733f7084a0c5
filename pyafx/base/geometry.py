"""Rotations, affine transforms and bounding boxes (VRML conventions).

All matrices are 4×4 float64 acting on column vectors: ``p' = M @ [x, y, z, 1]``.
"""

from __future__ import annotations

import numpy as np


def rotation_matrix(rotation) -> np.ndarray:
    """3×3 matrix of a VRML SFRotation ``(ax, ay, az, angle_rad)``.

    A zero axis means no rotation (VRML's ``0 0 0 0`` is common in exported files).

    Examples
    --------
    >>> import numpy as np
    >>> R = rotation_matrix((0, 0, 1, np.pi / 2))
    >>> np.round(R @ [1, 0, 0], 6).tolist()
    [0.0, 1.0, 0.0]
    """
    ax, ay, az, angle = (float(v) for v in rotation)
    n = np.sqrt(ax * ax + ay * ay + az * az)
    if n < 1e-12 or angle == 0.0:
        return np.eye(3)
    x, y, z = ax / n, ay / n, az / n
    c, s = np.cos(angle), np.sin(angle)
    t = 1.0 - c
    return np.array([
        [t * x * x + c, t * x * y - s * z, t * x * z + s * y],
        [t * x * y + s * z, t * y * y + c, t * y * z - s * x],
        [t * x * z - s * y, t * y * z + s * x, t * z * z + c],
    ])


def rotation_from_matrix(R: np.ndarray) -> np.ndarray:
    """Axis-angle ``(x, y, z, angle)`` of a 3×3 rotation matrix (inverse of :func:`rotation_matrix`)."""
    R = np.asarray(R, dtype=np.float64)
    angle = np.arccos(np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0))
    if angle < 1e-12:
        return np.array([0.0, 0.0, 1.0, 0.0])
    if np.pi - angle < 1e-6:
        # axis from the largest diagonal entry of (R + I)/2 = a a^T
        B = (R + np.eye(3)) / 2.0
        k = int(np.argmax(np.diag(B)))
        axis = B[:, k] / np.sqrt(B[k, k])
    else:
        axis = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
        axis /= 2.0 * np.sin(angle)
    return np.array([*axis, angle])


def translation(t) -> np.ndarray:
    """4×4 translation matrix."""
    m = np.eye(4)
    m[:3, 3] = np.asarray(t, dtype=np.float64)
    return m


def affine(R3: np.ndarray | None = None, t=None) -> np.ndarray:
    """4×4 matrix from a 3×3 linear part and a translation."""
    m = np.eye(4)
    if R3 is not None:
        m[:3, :3] = R3
    if t is not None:
        m[:3, 3] = t
    return m


def transform_matrix(translation_=(0, 0, 0), rotation=(0, 0, 1, 0), scale=(1, 1, 1),
                     scale_orientation=(0, 0, 1, 0), center=(0, 0, 0)) -> np.ndarray:
    """The VRML97 Transform matrix ``T·C·R·SR·S·SR⁻¹·C⁻¹``.

    Examples
    --------
    >>> import numpy as np
    >>> M = transform_matrix(translation_=(1, 0, 0), scale=(2, 2, 2))
    >>> (M @ [1, 1, 1, 1]).tolist()
    [3.0, 2.0, 2.0, 1.0]
    """
    T = translation(translation_)
    C = translation(center)
    Ci = translation(-np.asarray(center, dtype=np.float64))
    R = affine(rotation_matrix(rotation))
    SR = affine(rotation_matrix(scale_orientation))
    S = np.diag([*np.asarray(scale, dtype=np.float64), 1.0])
    return T @ C @ R @ SR @ S @ SR.T @ Ci


def apply(matrix: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Apply a 4×4 affine matrix to ``(N, 3)`` points."""
    p = np.asarray(points, dtype=np.float64)
    return p @ matrix[:3, :3].T + matrix[:3, 3]


def bounds(points: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """``(min (3,), max (3,))`` of finite points, or None when there are none."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    p = p[np.isfinite(p).all(axis=1)]
    if len(p) == 0:
        return None
    return p.min(axis=0), p.max(axis=0)


# ---------------------------------------------------------------- quaternions
def quaternion_from_matrix(R: np.ndarray) -> np.ndarray:
    """(N, 4) unit quaternions ``w x y z`` of (N, 3, 3) rotation matrices (Shepperd's method).

    Examples
    --------
    >>> import numpy as np
    >>> R = np.array([[[0.0, -1, 0], [1, 0, 0], [0, 0, 1]]])      # 90° about z
    >>> quaternion_from_matrix(R).round(6).tolist()
    [[0.707107, 0.0, 0.0, 0.707107]]
    """
    R = np.asarray(R, np.float64)
    m00, m11, m22 = R[:, 0, 0], R[:, 1, 1], R[:, 2, 2]
    tr = m00 + m11 + m22
    q = np.empty((len(R), 4))
    # pick the largest of w, x, y, z to divide by (numerically stable branch)
    cand = np.stack([tr, m00, m11, m22], axis=1)
    k = np.argmax(cand, axis=1)
    for case in range(4):
        s = k == case
        if not np.any(s):
            continue
        r = R[s]
        if case == 0:
            t = np.sqrt(1.0 + tr[s]) * 2
            q[s] = np.stack([t / 4, (r[:, 2, 1] - r[:, 1, 2]) / t, (r[:, 0, 2] - r[:, 2, 0]) / t,
                             (r[:, 1, 0] - r[:, 0, 1]) / t], 1)
        else:
            i = case - 1
            j, l = (i + 1) % 3, (i + 2) % 3
            t = np.sqrt(np.maximum(1.0 + r[:, i, i] - r[:, j, j] - r[:, l, l], 1e-300)) * 2
            out = np.empty((int(s.sum()), 4))
            out[:, 0] = (r[:, l, j] - r[:, j, l]) / t
            out[:, 1 + i] = t / 4
            out[:, 1 + j] = (r[:, j, i] + r[:, i, j]) / t
            out[:, 1 + l] = (r[:, l, i] + r[:, i, l]) / t
            q[s] = out
    q *= np.where(q[:, :1] < 0, -1.0, 1.0)         # w >= 0: one of the two equal quaternions
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def quaternion_from_axis_angle(rotation) -> np.ndarray:
    """Unit quaternion ``(x, y, z, w)`` (glTF order) of a VRML rotation ``(ax, ay, az, angle)``;
    a zero axis or angle is the identity.

    Examples
    --------
    >>> quaternion_from_axis_angle((0, 0, 2, np.pi)).round(6).tolist()
    [0.0, 0.0, 1.0, 0.0]
    """
    r = np.asarray(rotation, np.float64)
    n = np.linalg.norm(r[:3])
    if n < 1e-12 or r[3] == 0:
        return np.array([0.0, 0.0, 0.0, 1.0])
    return np.concatenate([r[:3] / n * np.sin(r[3] / 2), [np.cos(r[3] / 2)]])


def axis_angle_from_quaternion(q) -> np.ndarray:
    """VRML rotation ``(ax, ay, az, angle)`` of a quaternion ``(x, y, z, w)`` (glTF order;
    normalised first); the identity gives ``(0, 0, 1, 0)``.

    Examples
    --------
    >>> q = quaternion_from_axis_angle((1, 0, 0, 0.5))
    >>> axis_angle_from_quaternion(q).round(6).tolist()
    [1.0, 0.0, 0.0, 0.5]
    """
    x, y, z, w = np.asarray(q, np.float64) / (np.linalg.norm(q) or 1.0)
    s = np.sqrt(x * x + y * y + z * z)     # sin(angle / 2)
    if s < 1e-12:
        return np.array([0.0, 0.0, 1.0, 0.0])
    # atan2, not arccos(w): keeps precision for angles near 0 and π
    return np.array([x / s, y / s, z / s, 2.0 * np.arctan2(s, w)])


# ---------------------------------------------------------------- transforms
def decompose_matrix(matrix: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(translation (3,), rotation (4,) axis-angle, scale (3,))`` of a 4×4 affine matrix.

    Exact for ``T·R·S`` matrices (what glTF's ``matrix`` must be); a mirroring
    matrix gets a negative x scale; a zero scale is kept tiny (1e-30) so the
    rotation stays defined. Shear has no TRS form and is lost.

    Examples
    --------
    >>> import numpy as np
    >>> M = transform_matrix((1, 2, 3), (0, 1, 0, 0.5), (2, 3, 4))
    >>> t, r, s = decompose_matrix(M)
    >>> np.allclose(transform_matrix(t, r, s), M)
    True
    """
    M = np.asarray(matrix, np.float64)
    s = np.linalg.norm(M[:3, :3], axis=0)
    if np.linalg.det(M[:3, :3]) < 0:
        s[0] = -s[0]
    R = M[:3, :3] / np.where(s == 0, 1.0, s)
    return M[:3, 3].copy(), rotation_from_matrix(R), np.where(s == 0, 1e-30, s)


def apply_to_normals(matrix: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """Unit normals ``(N, 3) float64`` carried by a 4×4 affine matrix (its inverse transpose).

    Examples
    --------
    >>> import numpy as np
    >>> M = transform_matrix(scale=(2, 1, 1), rotation=(0, 0, 1, np.pi / 4))
    >>> n = apply_to_normals(M, [[1, 1, 0]])
    >>> p = apply(M, [[1, -1, 0]]) - apply(M, [[0, 0, 0]])   # a tangent stays perpendicular
    >>> abs(float(n[0] @ p[0])) < 1e-12
    True
    """
    n = np.asarray(normals, np.float64).reshape(-1, 3) @ np.linalg.inv(matrix[:3, :3])
    length = np.linalg.norm(n, axis=1, keepdims=True)
    return n / np.where(length > 0, length, 1.0)
