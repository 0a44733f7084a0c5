"""The scene at time t: BIFS commands (step), glTF weight tracks, ROUTEs."""

from __future__ import annotations


from pathlib import Path

import numpy as np
import pytest

import pyafx
from pyafx import morph
from pyafx.base.errors import ValidationError
from pyafx.scene.node import Node
from pyafx.scene.scene import Scene
from pyafx.morph import morph_at
from pyafx.scene.timeline import WeightTrack, attach, scene_at, weights_at

from .conftest import TESTDATA, needs_testdata

BT = TESTDATA / "gpac-bt"
needs_bt = needs_testdata


# ------------------------------------------------------------- WeightTrack
def hermite(p0, m0, p1, m1, s):
    """Cubic Hermite in matrix form (an independent spelling of glTF appendix C)."""
    H = np.array([[2, -2, 1, 1], [-3, 3, -2, -1], [0, 0, 1, 0], [1, 0, 0, 0]], np.float64)
    S = np.array([s ** 3, s ** 2, s, 1.0])
    return S @ H @ np.stack([p0, p1, m0, m1])


def test_linear_track_known_answers_and_clamping():
    tr = WeightTrack([1.0, 3.0], [[0.0, 2.0], [1.0, 0.0]])
    assert tr(2.0).tolist() == [0.5, 1.0]
    assert tr(0.0).tolist() == [0.0, 2.0] and tr(9.0).tolist() == [1.0, 0.0]
    assert tr(1.0).tolist() == [0.0, 2.0] and tr(3.0).tolist() == [1.0, 0.0]


def test_step_track_holds_each_key_until_the_next():
    tr = WeightTrack([0, 1, 2], [[0], [1], [2]], "STEP")
    assert [float(tr(t)[0]) for t in (-1, 0, 0.5, 0.999, 1, 1.5, 2, 5)] == [0, 0, 0, 0, 1, 1, 2, 2]


def test_cubicspline_track_matches_hermite_with_scaled_tangents():
    rng = np.random.default_rng(0)
    times = np.array([0.0, 0.5, 2.0, 2.25])
    vals = rng.normal(size=(4, 3, 2))  # (in-tangent, value, out-tangent) × 2 weights
    tr = WeightTrack(times, vals.reshape(12, 2), "cubicspline")  # glTF flat order
    for t in np.linspace(0, 2.25, 37):
        k = min(int(np.searchsorted(times, t, side="right")) - 1, 2)
        dt = times[k + 1] - times[k]
        s = (t - times[k]) / dt
        want = hermite(vals[k, 1], dt * vals[k, 2], vals[k + 1, 1], dt * vals[k + 1, 0], s)
        np.testing.assert_allclose(tr(t), want, atol=1e-12)
    np.testing.assert_allclose(tr(-3), vals[0, 1])
    np.testing.assert_allclose(tr(10), vals[-1, 1])
    for k, t in enumerate(times):
        np.testing.assert_allclose(tr(t), vals[k, 1], atol=1e-12)


@pytest.mark.parametrize("times, values, interp, msg", [
    ([0, 0], [[0], [1]], "linear", "strictly increasing"),
    ([1, 0], [[0], [1]], "linear", "strictly increasing"),
    ([0, 1], [[0], [1], [2]], "linear", "values must be"),
    ([0, 1], [[0], [1]], "cubicspline", "cubicspline values"),
    ([0, 1], [[0], [np.nan]], "step", "NaN"),
    ([0, 1], [[0], [1]], "bezier", "unknown interpolation"),
])
def test_bad_tracks(times, values, interp, msg):
    with pytest.raises(ValidationError, match=msg):
        WeightTrack(times, values, interp)


# ------------------------------------------------------------ BIFS commands
@needs_bt
def test_bt_commands_apply_with_step_semantics():
    s = pyafx.load(BT / "morph_anim.bt")
    want = {0: [0, 0], 0.999: [0, 0], 1.0: [1, 0], 1.5: [1, 0], 2.0: [0.5, 0.5], 2.999: [0.5, 0.5],
            3.0: [0, 1], 100: [0, 1]}
    for t, w in want.items():
        assert weights_at(s, "FACE", t).tolist() == w, t
    assert s.find("FACE").weights.tolist() == [0, 0]  # never modified
    # the morph at t: z of point 1 = w0·1 + w1·(−1); x of point 1 = 1 + w1·1
    for t, (w0, w1) in want.items():
        p = morph_at(s, "FACE", t).geometry.coord.point
        np.testing.assert_allclose(p[1], [1 + w1, 0, w0 - w1], atol=1e-6)


@needs_bt
def test_scene_at_shares_untouched_nodes_and_reuses_the_compiled_morph():
    s = pyafx.load(BT / "morph_anim.bt")
    st = scene_at(s, 1.5)
    m0, m1 = s.find("FACE"), st.find("FACE")
    assert m1 is not m0 and st.roots[0] is not s.roots[0]
    assert m1.baseShape is m0.baseShape and m1.targetShapes[0] is m0.targetShapes[0]
    assert morph.compile_morph(m1) is morph.compile_morph(m0)
    assert st.commands == []


def test_indexed_insert_delete_commands():
    s = pyafx.loads("""Group { children [
      DEF T Transform { children [ DEF S Shape { geometry PointSet { coord DEF C Coordinate {
          point [0 0 0, 1 1 1] } } } ] }
      DEF G Group {} ] }
    AT 500 { REPLACE C.point[1] BY 5 5 5 }
    AT 600 { INSERT AT C.point[0] 9 9 9 }
    AT 700 { APPEND TO G.children DEF X Shape {} }
    AT 800 { DELETE S }
    """, "bt")
    assert scene_at(s, 0.4).find("C").point.tolist() == [[0, 0, 0], [1, 1, 1]]
    assert scene_at(s, 0.5).find("C").point.tolist() == [[0, 0, 0], [5, 5, 5]]
    assert scene_at(s, 0.6).find("C").point.tolist() == [[9, 9, 9], [0, 0, 0], [5, 5, 5]]
    assert [c.decl.name for c in scene_at(s, 0.7).find("G").children] == ["Shape"]
    at8 = scene_at(s, 0.8)
    assert at8.find("T").children == [] and "S" not in at8.defs()
    assert s.find("C").point.tolist() == [[0, 0, 0], [1, 1, 1]] and len(s.find("T").children) == 1


# ----------------------------------------------------------- tracks + ROUTE
def _morph_scene():
    pts = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]
    mk = lambda dz: Node("Shape", geometry=Node("IndexedFaceSet", coordIndex=[0, 1, 2, -1],  # noqa: E731
                                                coord=Node("Coordinate", point=np.add(pts, [0, 0, dz]))))
    m = Node("MorphShape", def_name="M", baseShape=mk(0), targetShapes=[mk(1), mk(-2)], weights=[0, 0])
    return Scene(roots=[Node("Group", children=[m])]), m


def test_attached_track_drives_weights_and_morph():
    s, m = _morph_scene()
    attach(s, "M", WeightTrack([0, 2], [[0, 0], [1, 0.5]]), animation="a")
    attach(s, m, WeightTrack([0, 1], [[0, 1], [0, 0]], "step"), animation="b")
    np.testing.assert_allclose(weights_at(s, "M", 1.0), [0.5, 0.25])
    np.testing.assert_allclose(weights_at(s, "M", 1.0, animation="b"), [0, 0])
    np.testing.assert_allclose(weights_at(s, "M", 0.5, animation="b"), [0, 1])
    z = morph_at(s, "M", 1.0).geometry.coord.point[:, 2]
    np.testing.assert_allclose(z, 0.5 * 1 + 0.25 * -2)
    with pytest.raises(ValidationError, match="2 target"):
        attach(s, "M", WeightTrack([0, 1], [[0], [1]]))
    with pytest.raises(ValidationError, match="no animation named"):
        scene_at(s, 0, animation="zzz")


def test_routes_timesensor_interpolators():
    s = pyafx.loads("""
    DEF TS TimeSensor { cycleInterval 2 loop TRUE }
    DEF PI PositionInterpolator { key [0 1] keyValue [0 0 0, 4 0 0] }
    DEF CI CoordinateInterpolator { key [0 1] keyValue [0 0 0, 0 0 0, 0 0 2, 0 0 2] }
    DEF T Transform { children [
      DEF M MorphShape {
        baseShape Shape { geometry PointSet { coord DEF C Coordinate { point [0 0 0, 1 0 0] } } }
        targetShapes [ Shape { geometry PointSet { coord Coordinate { point [0 1 0, 1 1 0] } } } ]
        weights [0.5] }
      DEF M2 MorphShape {
        baseShape Shape { geometry PointSet { coord Coordinate { point [0 0 0] } } }
        targetShapes [ Shape { geometry PointSet { coord Coordinate { point [0 0 1] } } } ]
        weights [0] } ] }
    ROUTE TS.fraction_changed TO PI.set_fraction
    ROUTE TS.fraction_changed TO CI.set_fraction
    ROUTE PI.value_changed TO T.set_translation
    ROUTE CI.value_changed TO C.set_point
    ROUTE M.weights_changed TO M2.set_weights
    """, "bt")
    st = scene_at(s, 0.5)  # fraction 0.25
    np.testing.assert_allclose(st.find("T").translation, [1, 0, 0])
    np.testing.assert_allclose(st.find("C").point, [[0, 0, 0.5], [0, 0, 0.5]])
    # the morph sees its animated base B = (0 0 .5, 0 0 .5): B + 0.5·(T − B)
    np.testing.assert_allclose(morph.evaluate(st.find("M")).geometry.coord.point,
                               [[0, 0.5, 0.25], [0.5, 0.5, 0.25]])
    assert st.find("M2").weights.tolist() == [0]  # M.weights did not change: no event
    np.testing.assert_allclose(scene_at(s, 3.0).find("T").translation, [2, 0, 0])  # looped: 0.5
    assert s.find("T").translation.tolist() == [0, 0, 0]


def test_routes_copy_weights_between_morphs():
    s = pyafx.loads("""
    DEF A MorphShape { baseShape Shape { geometry PointSet { coord Coordinate { point [0 0 0] } } }
      targetShapes [ Shape { geometry PointSet { coord Coordinate { point [0 0 1] } } } ] weights [0] }
    DEF B MorphShape { baseShape Shape { geometry PointSet { coord Coordinate { point [0 0 0] } } }
      targetShapes [ Shape { geometry PointSet { coord Coordinate { point [0 0 3] } } } ] weights [0] }
    ROUTE A.weights_changed TO B.set_weights
    AT 1000 { REPLACE A.weights BY [0.5] }
    """, "bt")
    # the command's event on A.weights is forwarded to B.weights and persists
    assert weights_at(s, "A", 1.0).tolist() == [0.5]
    assert weights_at(s, "B", 0.5).tolist() == [0] and weights_at(s, "B", 7).tolist() == [0.5]
    np.testing.assert_allclose(morph_at(s, "B", 2).geometry.coord.point, [[0, 0, 1.5]])


def test_non_finite_time_is_refused():
    s, _ = _morph_scene()
    with pytest.raises(ValidationError, match="finite"):
        scene_at(s, float("nan"))


def test_scene_equality_includes_weight_tracks():
    from pyafx.scene.node import Node
    from pyafx.scene.scene import Scene
    from pyafx.scene.timeline import WeightTrack, attach

    def scene(values):
        m = Node("MorphShape", def_name="M", targetShapes=[Node("Shape")], weights=[0])
        s = Scene(roots=[m])
        if values is not None:
            attach(s, "M", WeightTrack([0, 2], values))
        return s
    assert scene([[0], [1]]) == scene([[0], [1]])
    assert scene([[0], [1]]) != scene([[0], [0.5]])
    assert scene([[0], [1]]) != scene(None)
    # VRML cannot hold a glTF weight track: its round trip is (rightly) not equal
    import warnings
    s = pyafx.load(Path(pyafx.__file__).parent / "examples" / "morph_blob.glb")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        back = pyafx.loads(pyafx.dumps(s, format="vrml"), format="vrml")
    assert back != s
