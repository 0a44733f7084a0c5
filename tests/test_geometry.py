"""Rotations and transforms against independent formulas."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from pyafx.base.geometry import rotation_from_matrix, rotation_matrix, transform_matrix

unit = st.floats(-1, 1, allow_nan=False)


def _rodrigues(axis, angle, v):
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    return v * np.cos(angle) + np.cross(k, v) * np.sin(angle) + k * np.dot(k, v) * (1 - np.cos(angle))


@settings(max_examples=100, deadline=None)
@given(st.tuples(unit, unit, unit), st.floats(-6.3, 6.3), st.tuples(unit, unit, unit))
def test_rotation_matrix_matches_rodrigues(axis, angle, v):
    if np.linalg.norm(axis) < 1e-3:
        return
    R = rotation_matrix((*axis, angle))
    np.testing.assert_allclose(R @ np.array(v), _rodrigues(axis, angle, np.array(v)), atol=1e-9)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)


@settings(max_examples=100, deadline=None)
@given(st.tuples(unit, unit, unit), st.floats(0.01, 3.14))
def test_rotation_from_matrix_inverts(axis, angle):
    if np.linalg.norm(axis) < 1e-3:
        return
    R = rotation_matrix((*axis, angle))
    np.testing.assert_allclose(rotation_matrix(rotation_from_matrix(R)), R, atol=1e-7)


def test_vrml_transform_order():
    # VRML97: P' = T·C·R·SR·S·SR⁻¹·C⁻¹·P — scale about the centre, then rotate, then translate.
    M = transform_matrix(translation_=(10, 0, 0), rotation=(0, 0, 1, np.pi / 2), scale=(2, 1, 1),
                         center=(1, 0, 0))
    p = np.array([2.0, 0, 0, 1])
    # about centre (1,0,0): offset 1 → scaled to 2 → rotated 90° → (0,2) → + centre → (1,2) → +T
    np.testing.assert_allclose(M @ p, [11, 2, 0, 1], atol=1e-12)


# ---------------------------------------------------- quaternions, TRS (glTF's conventions)
def _quat_matrix(x, y, z, w):
    """Rotation matrix of a unit quaternion (the textbook formula, independent of pyafx)."""
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def test_quaternion_rotation_round_trip_matches_the_textbook_matrix():
    from pyafx.base.geometry import quaternion_from_axis_angle, axis_angle_from_quaternion, rotation_matrix

    rng = np.random.default_rng(7)
    for q in [*rng.normal(size=(50, 4)), [0, 0, 0, 1], [0, 0.7071067, -0.7071068, 0.0], [1e-9, 0, 0, 1]]:
        q = np.asarray(q, np.float64) / np.linalg.norm(q)
        r = axis_angle_from_quaternion(q * 3.0)                      # scale does not matter
        np.testing.assert_allclose(rotation_matrix(r), _quat_matrix(*q), atol=1e-9)
        q2 = quaternion_from_axis_angle(r)
        np.testing.assert_allclose(_quat_matrix(*q2), _quat_matrix(*q), atol=1e-9)


def test_decompose_matrix_recovers_trs():
    from pyafx.base.geometry import decompose_matrix, transform_matrix

    M = transform_matrix((1, -2, 3), (1, 2, 3, 2.5), (0.5, 2, 3))
    t, r, s = decompose_matrix(M)
    np.testing.assert_allclose(t, [1, -2, 3])
    np.testing.assert_allclose(s, [0.5, 2, 3])
    np.testing.assert_allclose(transform_matrix(t, r, s), M, atol=1e-12)
    mirror = M @ np.diag([-1.0, 1, 1, 1])
    t, r, s = decompose_matrix(mirror)
    np.testing.assert_allclose(transform_matrix(t, r, s), mirror, atol=1e-12)
