"""MorphShape evaluation: known answers, an independent formula, kernels vs twins, bad input."""

from __future__ import annotations


import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import pyafx
from pyafx.morph import evaluation as morph
from pyafx.base.errors import ValidationError, ValidationErrors
from pyafx.reference.morph import dense_reference, sparse_reference
from pyafx.scene.node import Node
from pyafx.scene.validate import check

from .conftest import TESTDATA, needs_testdata

BT = TESTDATA / "gpac-bt"
needs_bt = needs_testdata


def formula(base: np.ndarray, targets: list[np.ndarray], weights) -> np.ndarray:
    """ADM1-1 written out, in float64, independent of pyafx.morph."""
    b = np.asarray(base, np.float64)
    out = b.copy()
    for t, w in zip(targets, weights):
        out += (np.asarray(t, np.float64) - b) * w
    return out


def ifs_shape(points, colors=None, normals=None, index=(0, 1, 2, -1), material=None) -> Node:
    geo = Node("IndexedFaceSet", coord=Node("Coordinate", point=points), coordIndex=list(index))
    if colors is not None:
        geo.set("color", Node("Color", color=colors))
    if normals is not None:
        geo.set("normal", Node("Normal", vector=normals))
    shape = Node("Shape", geometry=geo)
    if material is not None:
        shape.set("appearance", Node("Appearance", material=Node("Material", **material)))
    return shape


# ------------------------------------------------------------ known answers
@needs_bt
def test_morph_bt_known_answer():
    s = pyafx.load(BT / "morph.bt")
    m = s.find("MS")
    out = morph.evaluate(m)  # weights [0.25 0.75]: z = 0.25·1 + 0.75·(−1)
    np.testing.assert_allclose(out.geometry.coord.point,
                               [[0, 0, -0.5], [1, 0, -0.5], [1, 1, -0.5], [0, 1, -0.5]], atol=1e-7)
    assert out.geometry.coordIndex.tolist() == [0, 1, 2, 3, -1]
    assert out.decl.name == "Shape" and out.geometry.decl.name == "IndexedFaceSet"


@needs_bt
def test_morph_anim_geometry_colour_material_and_clamping():
    m = pyafx.load(BT / "morph_anim.bt").find("FACE")
    out = morph.evaluate(m, [0.5, 0.5])
    np.testing.assert_allclose(out.geometry.coord.point,
                               [[0, 0, 0], [1.5, 0, 0], [1.5, 1.5, 0], [0, 1.5, 0]], atol=1e-6)
    np.testing.assert_allclose(out.geometry.color.color, [[0.5, 0.5, 0.5]] * 4, atol=1e-6)
    np.testing.assert_allclose(out.appearance.material.diffuseColor, [0.2, 0.5, 0.5], atol=1e-6)
    # weight 2: colour (1,0,0) + 2·((0,0,1) − (1,0,0)) = (−1, 0, 2) → clamped to (0, 0, 1)
    out = morph.evaluate(m, [2, 0])
    np.testing.assert_array_equal(out.geometry.color.color[0], [0, 0, 1])
    # (0.8, 0.2, 0.2) + 2·((0.2, 0.2, 0.8) − (0.8, 0.2, 0.2)) = (−0.4, 0.2, 1.4) → (0, 0.2, 1)
    np.testing.assert_allclose(out.appearance.material.diffuseColor, [0, 0.2, 1], atol=1e-6)
    # geometry is not clamped: z = 2, negative and >1 weights allowed
    np.testing.assert_allclose(out.geometry.coord.point[:, 2], 2)
    out = morph.evaluate(m, [-1, 0])
    np.testing.assert_allclose(out.geometry.coord.point[:, 2], -1)


@needs_bt
def test_evaluate_never_mutates_the_scene():
    s = pyafx.load(BT / "morph_anim.bt")
    m = s.find("FACE")
    before = pyafx.dumps(s, "bt")
    out = morph.evaluate(m, [1, 1])
    out.geometry.coord.point[:] = 7
    out.geometry.coordIndex[:] = 0
    assert pyafx.dumps(s, "bt") == before
    assert out.geometry is not m.baseShape.geometry


def test_empty_targets_give_the_base():
    base = ifs_shape([[0, 0, 0], [1, 0, 0], [0, 1, 0]])
    m = Node("MorphShape", baseShape=base)
    np.testing.assert_array_equal(morph.evaluate(m).geometry.coord.point, base.geometry.coord.point)


def test_left_out_component_contributes_zero_delta():
    base = ifs_shape([[0, 0, 0], [1, 0, 0], [0, 1, 0]], colors=[[1, 0, 0]] * 3)
    t1 = ifs_shape([[0, 0, 1], [1, 0, 1], [0, 1, 1]])                      # no Color node
    t2 = ifs_shape([[0, 0, 0], [1, 0, 0], [0, 1, 0]], colors=[[0, 1, 0]] * 3)
    m = Node("MorphShape", baseShape=base, targetShapes=[t1, t2], weights=[1, 0.5])
    out = morph.evaluate(m)
    np.testing.assert_allclose(out.geometry.color.color, [[0.5, 0.5, 0]] * 3)
    np.testing.assert_allclose(out.geometry.coord.point[:, 2], 1)


def test_unset_sf_field_of_a_present_target_node_reads_its_default():
    base = ifs_shape([[0, 0, 0], [1, 0, 0], [0, 1, 0]], material={"shininess": 0.6})
    target = ifs_shape([[0, 0, 0], [1, 0, 0], [0, 1, 0]], material={})  # shininess default 0.2
    m = Node("MorphShape", baseShape=base, targetShapes=[target], weights=[0.5])
    assert morph.evaluate(m).appearance.material.shininess == pytest.approx(0.4)


def test_primitives_and_texture_transform_are_morphed():
    base = Node("Shape", geometry=Node("Sphere", radius=1),
                appearance=Node("Appearance", textureTransform=Node("TextureTransform", rotation=0)))
    target = Node("Shape", geometry=Node("Sphere", radius=3),
                  appearance=Node("Appearance", textureTransform=Node("TextureTransform", rotation=1,
                                                                      scale=[2, 2])))
    m = Node("MorphShape", baseShape=base, targetShapes=[target], weights=[0.25])
    out = morph.evaluate(m)
    assert out.geometry.radius == pytest.approx(1.5)
    assert out.appearance.textureTransform.rotation == pytest.approx(0.25)
    np.testing.assert_allclose(out.appearance.textureTransform.scale, [1.25, 1.25])


def test_normals_stored_unnormalised_and_renormalised_for_lighting():
    pts = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]
    base = ifs_shape(pts, normals=[[0, 0, 1]] * 3)
    target = ifs_shape(pts, normals=[[1, 0, 0]] * 3)
    m = Node("MorphShape", baseShape=base, targetShapes=[target], weights=[0.5])
    stored = morph.evaluate(m).geometry.normal.vector
    np.testing.assert_allclose(stored, [[0.5, 0, 0.5]] * 3)
    lit = morph.evaluate(m, renormalize_normals=True).geometry.normal.vector
    np.testing.assert_allclose(lit, [[2 ** -0.5, 0, 2 ** -0.5]] * 3, rtol=1e-6)
    np.testing.assert_allclose(morph.renormalize(stored), lit)


def test_nested_morph_base_is_evaluated_first():
    pts0 = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32)
    inner = Node("MorphShape", baseShape=ifs_shape(pts0), targetShapes=[ifs_shape(pts0 + [0, 0, 2])],
                 weights=[0.5])
    inner_t = Node("MorphShape", baseShape=ifs_shape(pts0 + [1, 0, 0]),
                   targetShapes=[ifs_shape(pts0 + [1, 0, 4])], weights=[0.5])
    outer = Node("MorphShape", baseShape=inner, targetShapes=[inner_t], weights=[0.5])
    # inner → z = 1; inner_t → x + 1, z = 2; outer: halfway → x + 0.5, z = 1.5
    out = morph.evaluate(outer)
    np.testing.assert_allclose(out.geometry.coord.point, pts0 + [0.5, 0, 1.5])
    inner.weights = [1.0]  # the outer's cache sees the inner change
    np.testing.assert_allclose(morph.evaluate(outer).geometry.coord.point, pts0 + [0.5, 0, 2.0])


def test_self_nesting_is_refused():
    m = Node("MorphShape")
    m.baseShape = m
    with pytest.raises(ValidationError, match="nests itself"):
        morph.evaluate(m)


def test_base_used_elsewhere_stays_unmorphed():
    s = pyafx.loads("""Group { children [
      DEF M MorphShape { baseShape DEF B Shape { geometry PointSet { coord Coordinate { point [0 0 0] } } }
                         targetShapes [ Shape { geometry PointSet { coord Coordinate { point [0 0 4] } } } ]
                         weights [0.5] }
      Transform { children [ USE B ] } ] }""", "bt")
    out = morph.evaluate(s.find("M"))
    assert out.geometry.coord.point.tolist() == [[0, 0, 2]]
    assert s.find("B").geometry.coord.point.tolist() == [[0, 0, 0]]
    assert s.roots[0].children[1].children[0] is s.find("B")


# --------------------------------------------------- cache and invalidation
def test_cache_reused_and_invalidated_on_set_and_explicitly():
    pts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32)
    target = ifs_shape(pts + [0, 0, 1])
    m = Node("MorphShape", baseShape=ifs_shape(pts), targetShapes=[target], weights=[1])
    a = morph.compile_morph(m)
    assert morph.compile_morph(m) is a
    # a copy of the MorphShape with other weights (what scene_at makes) shares the model
    m2 = Node("MorphShape", baseShape=m.baseShape, targetShapes=m.targetShapes, weights=[0.5])
    assert morph.compile_morph(m2) is a
    assert morph.evaluate(m2).geometry.coord.point[0, 2] == pytest.approx(0.5)
    target.geometry.coord.point = pts + [0, 0, 3]          # replaced through the node API
    assert morph.compile_morph(m) is not a
    assert morph.evaluate(m).geometry.coord.point[0, 2] == pytest.approx(3)
    target.geometry.coord.point[:, 2] = 5                  # in place: needs invalidate()
    morph.invalidate(m)
    assert morph.evaluate(m).geometry.coord.point[0, 2] == pytest.approx(5)


# ------------------------------------------------ storage and fast vs slow
def test_sparse_storage_when_few_vertices_move():
    rng = np.random.default_rng(1)
    pts = rng.normal(size=(30, 3)).astype(np.float32)
    moved = pts.copy()
    moved[[3, 17]] += 1
    dense = pts + 0.5
    m = Node("MorphShape", baseShape=Node("Shape", geometry=Node("PointSet", coord=Node("Coordinate", point=pts))),
             targetShapes=[Node("Shape", geometry=Node("PointSet", coord=Node("Coordinate", point=p)))
                           for p in (moved, dense, pts)], weights=[1, 0, 0])
    model = morph.MorphModel(m)
    (ch,) = model.channels
    assert ch.dense_targets.tolist() == [1]
    assert ch.sp_rows.tolist() == [3, 17] and set(ch.sp_target.tolist()) == {0}
    # target 2 equals the base: stored nowhere
    for w in ([1, 0, 0], [0, 1, 0], [1, 1, 5], [0, 0, 0], [2, 0, 0], [0, 0.5, 0]):
        got = model.evaluate(w).geometry.coord.point
        np.testing.assert_allclose(got, formula(pts, [moved, dense, pts], w), atol=1e-6)


def test_dense_kernel_matches_twin():
    rng = np.random.default_rng(2)
    base = rng.normal(size=20000).astype(np.float32)
    deltas = rng.normal(size=(5, 20000)).astype(np.float32)
    w = np.array([0.3, 0, -1.2, 2.0, 0.01])
    out = np.empty_like(base)
    active = np.flatnonzero(w).astype(np.int32)
    morph._dense_kernel(base, deltas, active, w, out)
    np.testing.assert_allclose(out, dense_reference(base, deltas, w), atol=1e-5)


def test_sparse_kernel_matches_twin():
    rng = np.random.default_rng(3)
    base = rng.normal(size=(500, 3)).astype(np.float32)
    targets = []
    for _ in range(4):
        rows = np.sort(rng.choice(500, 40, replace=False))
        targets.append((rows, rng.normal(size=(40, 3)).astype(np.float32)))
    w = np.array([0.5, 0.0, -2.0, 1.0])
    rows = np.concatenate([r for r, _ in targets])
    tgt = np.concatenate([np.full(r.size, i) for i, (r, _) in enumerate(targets)]).astype(np.int32)
    vals = np.concatenate([v for _, v in targets])
    order = np.argsort(rows, kind="stable")
    rows, tgt, vals = rows[order], tgt[order], vals[order]
    urows, starts = np.unique(rows, return_index=True)
    ptr = np.append(starts, rows.size).astype(np.int64)
    out = base.copy()
    urows = urows.astype(np.int32)
    for per_item in (1, 7, 16384):       # work items of one row, a few rows, all rows
        morph._SPARSE_ROWS_PER_ITEM, saved = per_item, morph._SPARSE_ROWS_PER_ITEM
        try:
            erow, bounds = morph.sparse_layout(urows, ptr)
        finally:
            morph._SPARSE_ROWS_PER_ITEM = saved
        out = np.full_like(base, np.nan)     # unmoved rows are left alone, moved ones reset
        morph._sparse_kernel(urows, ptr, erow, tgt, np.ascontiguousarray(vals), w, base, out, False, bounds)
        want = sparse_reference(base, targets, w)
        np.testing.assert_allclose(out[urows], want[urows], atol=1e-5)
        assert np.isnan(np.delete(out, urows, axis=0)).all()
        out[...] = 1.0                       # add: on top of what is there
        morph._sparse_kernel(urows, ptr, erow, tgt, np.ascontiguousarray(vals), w, base, out, True, bounds)
        np.testing.assert_allclose(out, want - base + 1.0, atol=1e-5)


@settings(max_examples=40, deadline=None)
@given(st.integers(3, 40), st.integers(0, 5), st.integers(0, 2**31 - 1))
def test_fast_path_matches_reference_and_formula(n, n_targets, seed):
    rng = np.random.default_rng(seed)
    pts = rng.normal(size=(n, 3)).astype(np.float32)
    cols = rng.uniform(size=(n, 3)).astype(np.float32)
    idx = list(range(n)) + [-1]
    tpts, tcols, targets = [], [], []
    for _ in range(n_targets):
        p, c = pts.copy(), cols.copy()
        k = rng.integers(0, n + 1)
        rows = rng.choice(n, k, replace=False)
        p[rows] += rng.normal(size=(k, 3)).astype(np.float32)
        c[rows] = rng.uniform(size=(k, 3)).astype(np.float32)
        tpts.append(p), tcols.append(c)
        targets.append(ifs_shape(p, c, index=idx, material={"transparency": float(rng.uniform())}))
    m = Node("MorphShape", baseShape=ifs_shape(pts, cols, index=idx, material={}), targetShapes=targets)
    model = morph.MorphModel(m)
    for _ in range(3):  # successive evaluations exercise the buffer reuse
        w = rng.normal(size=n_targets) * (rng.uniform(size=n_targets) < 0.7)
        fast = model.evaluate(w)
        slow = morph.evaluate_reference(m, w)
        np.testing.assert_allclose(fast.geometry.coord.point, formula(pts, tpts, w), atol=2e-5)
        np.testing.assert_allclose(fast.geometry.coord.point, slow.geometry.coord.point, atol=2e-5)
        np.testing.assert_allclose(fast.geometry.color.color,
                                   np.clip(formula(cols, tcols, w), 0, 1), atol=2e-6)
        assert fast.appearance.material.transparency == pytest.approx(
            slow.appearance.material.transparency, abs=1e-6)


# --------------------------------------------------------------- bad input
BAD = {
    "weights count": ("weights [1]", "", "weights", "has 1 weight(s) for 2 target"),
    "mismatched length": ("weights [0 0]", "point [0 0 1, 1 0 1, 1 1 1]", "targetShapes",
                          "morphed arrays must have equal length"),
    "different coordIndex": ("weights [0 0]", "coordIndex [0 1 2 -1]", "targetShapes",
                             "must be equal in every target"),
}


def _bad_scene(weights: str, change: str) -> str:
    t1 = "coord Coordinate { point [0 0 1, 1 0 1, 1 1 1, 0 1 1] } coordIndex [0 1 2 3 -1]"
    if change.startswith("point"):
        t1 = f"coord Coordinate {{ {change} }} coordIndex [0 1 2 3 -1]"
    elif change.startswith("coordIndex"):
        t1 = f"coord Coordinate {{ point [0 0 1, 1 0 1, 1 1 1, 0 1 1] }} {change}"
    return f"""Group {{ children [
DEF FACE MorphShape {{
  baseShape Shape {{ geometry IndexedFaceSet {{
    coord Coordinate {{ point [0 0 0, 1 0 0, 1 1 0, 0 1 0] }} coordIndex [0 1 2 3 -1] }} }}
  targetShapes [
    Shape {{ geometry IndexedFaceSet {{ {t1} }} }}
    Shape {{ geometry IndexedFaceSet {{ coord Coordinate {{ point [0 0 2, 1 0 2, 1 1 2, 0 1 2] }}
                                     coordIndex [0 1 2 3 -1] }} }}
  ]
  {weights}
}} ] }}"""


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_morphs_are_validation_errors_naming_morph_and_field(case, tmp_path):
    weights, change, fname, rule = BAD[case]
    p = tmp_path / "bad.bt"
    p.write_text(_bad_scene(weights, change))
    s = pyafx.load(p)
    errs = check(s).errors
    assert errs and any(rule in e.message for e in errs), [str(e) for e in errs]
    e = next(e for e in errs if rule in e.message)
    assert "MorphShape 'FACE'" in str(e) and fname in str(e) and f"{p}:" in str(e)
    with pytest.raises((ValidationError, ValidationErrors)) as ei:
        morph.evaluate(s.find("FACE"))
    msg = str(ei.value)
    assert rule in msg and "MorphShape 'FACE'" in msg and f"{p}:" in msg


def test_nan_weight_is_refused(tmp_path):
    p = tmp_path / "nan.bt"
    p.write_text(_bad_scene("weights [0 0]", ""))
    m = pyafx.load(p).find("FACE")
    with pytest.raises(ValidationError, match=r"MorphShape 'FACE'\.weights: weight 1 is nan") as ei:
        morph.evaluate(m, [0.5, float("nan")])
    assert str(ei.value).startswith(f"{p}:")
    with pytest.raises(ValidationError, match="inf"):
        morph.evaluate(m, [np.inf, 0])
    m.weights = [0, np.nan]
    with pytest.raises(ValidationError, match="nan"):
        morph.evaluate(m)


def test_different_geometry_types_are_refused():
    base = Node("Shape", geometry=Node("PointSet", coord=Node("Coordinate", point=[[0, 0, 0]])))
    target = Node("Shape", geometry=Node("IndexedLineSet", coord=Node("Coordinate", point=[[0, 0, 1]])))
    m = Node("MorphShape", def_name="FACE", baseShape=base, targetShapes=[target], weights=[1])
    with pytest.raises(ValidationError, match=r"MorphShape 'FACE'.*IndexedLineSet.*PointSet.*same node types"):
        morph.evaluate(m)
