"""Field types: canonical representation, coercion and exact float formatting."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from pyafx.scene.fields import FIELD_TYPES, coerce, field_type, format_floats, values_equal


@pytest.mark.parametrize("name, value, shape, dtype", [
    ("MFVec3f", [[0, 1, 2], [3, 4, 5]], (2, 3), np.float32),
    ("MFVec3f", [0, 1, 2, 3, 4, 5], (2, 3), np.float32),
    ("MFInt32", [1, -1, 7], (3,), np.int32),
    ("MFFloat", [], (0,), np.float32),
    ("MFVec2f", [1, 2], (1, 2), np.float32),
    ("MFColor", [[1, 0, 0]], (1, 3), np.float32),
    ("MFRotation", [0, 1, 0, 3.14], (1, 4), np.float32),
    ("MFTime", [1.5], (1,), np.float64),
    ("SFVec3f", (1, 2, 3), (3,), np.float32),
    ("SFRotation", (0, 0, 1, 0), (4,), np.float32),
])
def test_numeric_shapes_and_dtypes(name, value, shape, dtype):
    arr = coerce(FIELD_TYPES[name], value)
    assert arr.shape == shape and arr.dtype == dtype and arr.flags.c_contiguous


@pytest.mark.parametrize("name, bad", [
    ("MFVec3f", [1, 2]), ("SFVec3f", [1, 2]), ("SFInt32", 1.5), ("SFBool", 1),
    ("MFInt32", [1.5]), ("SFInt32", 2**31), ("SFString", 3), ("MFBool", [1, 0]),
])
def test_coerce_refuses(name, bad):
    with pytest.raises((TypeError, ValueError)):
        coerce(FIELD_TYPES[name], bad)


def test_sfimage_is_hwc_uint8():
    img = coerce(FIELD_TYPES["SFImage"], np.zeros((2, 3)))
    assert img.shape == (2, 3, 1) and img.dtype == np.uint8


def test_sffloat_is_stored_at_float32_precision():
    v = coerce(FIELD_TYPES["SFFloat"], 0.1234567891)
    assert v == float(np.float32(0.1234567891))


def test_template_node_types_resolve():
    ft, ndt = field_type("SFTextureNode")
    assert ft.name == "SFNode" and ndt == "SFTextureNode"
    ft, ndt = field_type("MF3DNode")
    assert ft.name == "MFNode" and ndt == "SF3DNode"


@settings(max_examples=200, deadline=None)
@given(hnp.arrays(np.float32, st.integers(0, 50),
                  elements=st.floats(width=32, allow_nan=False, allow_infinity=False)))
def test_float32_formatting_round_trips_exactly(arr):
    text = format_floats(arr)
    back = np.array([float(s) for s in text], dtype=np.float64).astype(np.float32)
    assert np.array_equal(back, arr)
    # and no more than 9 significant digits are ever needed for float32
    assert all(len(s.lstrip("-").replace(".", "").split("e")[0].lstrip("0")) <= 9 for s in text)


@settings(max_examples=100, deadline=None)
@given(st.lists(st.floats(allow_nan=False, allow_infinity=False), max_size=20))
def test_float64_formatting_round_trips_exactly(vals):
    arr = np.array(vals, dtype=np.float64)
    assert [float(s) for s in format_floats(arr)] == vals


def test_values_equal_compares_shapes():
    ft = FIELD_TYPES["MFVec3f"]
    assert values_equal(ft, coerce(ft, [1, 2, 3]), coerce(ft, [[1, 2, 3]]))
    assert not values_equal(ft, coerce(ft, [1, 2, 3]), coerce(ft, [1, 2, 4]))
