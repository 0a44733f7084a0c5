"""Property: for random valid scenes built from the node tables, loads(dumps(scene)) == scene,
in every text dialect."""

import warnings

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import pyafx
from pyafx.scene.node import NODE_TYPES, Node
from pyafx.scene.scene import Scene
from pyafx.formats.mpeg4_export import mpeg4_has

FLOAT32 = st.floats(width=32, allow_nan=False, allow_infinity=False)
# No trailing backslash: BT (GPAC's string rule) cannot hold one; the writer refuses
# it (tests/formats/test_language.py::test_bt_strings_follow_gpacs_rule).
STRINGS = st.text(alphabet=st.characters(blacklist_categories=("Cs", "Cc"),
                                         blacklist_characters="\ufffe\uffff"), max_size=12).filter(
    lambda s: not s.endswith("\\"))


def _value(ft, draw, depth, fd, mpeg4=False, exclude=frozenset()):
    if ft.kind == "node":
        kinds = [d for d in NODE_TYPES.values() if (fd.ndt is None or fd.ndt in d.ndts)
                 and (not mpeg4 or mpeg4_has(d.name)) and d.name not in exclude]
        if depth > 2 or not kinds:
            return [] if ft.multi else None
        if ft.multi:
            return [draw(_node(kinds, depth + 1, mpeg4, exclude)) for _ in range(draw(st.integers(0, 2)))]
        return draw(st.one_of(st.none(), _node(kinds, depth + 1, mpeg4, exclude)))
    if ft.name == "MFAttrRef":   # Storage.storageList: NODE.field references
        return draw(st.lists(st.from_regex(r"[A-Z][A-Za-z0-9_]{0,5}\.[a-z][A-Za-z]{0,5}", fullmatch=True), max_size=2))
    if ft.kind == "commands":
        return []   # command buffers: tests/formats/test_language.py
    if ft.kind == "string":
        return draw(st.lists(STRINGS, max_size=3)) if ft.multi else draw(STRINGS)
    if ft.kind == "image":
        h, w, c = draw(st.integers(0, 3)), draw(st.integers(0, 3)), draw(st.integers(1, 4))
        return np.array(draw(st.lists(st.integers(0, 255), min_size=h * w * c, max_size=h * w * c)),
                        np.uint8).reshape(h, w, c)
    n = draw(st.integers(0, 4)) if ft.multi else 1
    count = n * ft.width
    if ft.kind == "bool":
        vals = draw(st.lists(st.booleans(), min_size=count, max_size=count))
        return vals if ft.multi else vals[0]
    if ft.kind == "int":
        vals = draw(st.lists(st.integers(-2**31, 2**31 - 1), min_size=count, max_size=count))
        return vals if ft.multi else vals[0]
    elem = st.floats(allow_nan=False, allow_infinity=False) if ft.dtype == np.float64 else FLOAT32
    vals = draw(st.lists(elem, min_size=count, max_size=count))
    if not ft.multi and ft.width == 1:
        return vals[0]
    return np.array(vals, dtype=ft.dtype).reshape((-1, ft.width) if ft.multi and ft.width > 1 else (-1,))


@st.composite
def _node(draw, kinds, depth=0, mpeg4=False, exclude=frozenset()):
    """A random node of one of ``kinds`` (its node fields drawn likewise, never of a type
    in ``exclude``)."""
    decl = draw(st.sampled_from(kinds))
    node = Node(decl.name)
    for fd in decl.data_fields():
        if mpeg4 and not mpeg4_has(decl.name, fd.name):
            continue
        if draw(st.integers(0, 3)) == 0:   # set about a quarter of the fields
            node.set(fd.name, _value(fd.type, draw, depth, fd, mpeg4, exclude))
    return node


ROOTS = [d for d in NODE_TYPES.values() if "SF3DNode" in d.ndts]
#: MPEG-4 scenes (BT): only the nodes and fields of MPEG-4's node tables.
MPEG4_ROOTS = [d for d in ROOTS if mpeg4_has(d.name)]


@settings(max_examples=150, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow,
                                                                   HealthCheck.data_too_large])
@given(st.lists(_node(ROOTS), min_size=1, max_size=3), st.sampled_from(["wrl", "x3dv", "x3d"]))
def test_dumps_then_loads_gives_the_same_scene(roots, fmt):
    scene = Scene(roots=roots, format=fmt)
    text = pyafx.dumps(scene)
    assert pyafx.loads(text, fmt) == scene


@settings(max_examples=100, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow,
                                                                   HealthCheck.data_too_large])
@given(st.lists(_node(MPEG4_ROOTS, mpeg4=True), min_size=1, max_size=3), st.sampled_from(["bt", "xmt"]))
def test_bt_dumps_then_loads_gives_the_same_scene(roots, fmt):
    """BT and XMT-A hold MPEG-4 scenes (X3D-only parts: tests/formats/test_mpeg4_export.py);
    several roots are written in one top Group and read back as they were."""
    scene = Scene(roots=roots, format="bt")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # XMT: empty list fields (a GPAC limit, not ours)
        text = pyafx.dumps(scene, fmt)
    assert pyafx.loads(text, fmt) == scene


def test_shared_nodes_written_once_and_stay_shared():
    box = Node("Box", size=[1, 2, 3])
    scene = Scene(roots=[Node("Shape", geometry=box), Node("Shape", geometry=box)], format="wrl")
    text = pyafx.dumps(scene)
    assert text.count("Box {") == 1 and "USE N0" in text
    again = pyafx.loads(text)
    assert again.roots[0].geometry is again.roots[1].geometry
