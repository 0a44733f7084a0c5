"""Rotations and transforms against independent formulas."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from pyafx.geometry import rotation_from_matrix, rotation_matrix, transform_matrix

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
