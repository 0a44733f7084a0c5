"""Scenes as MPEG-4 BIFS text (BT, XMT-A) accepts them: the steps between the scene
model and the writers, and their inverse on reading.

:func:`prepare` (run by the BT and XMT writers) returns a copy of a scene that
GPAC's MP4Box encodes:

1. **X3D-only nodes and fields become MPEG-4 ones** where an equivalent exists
   (:data:`CONVERSIONS` in words; ``docs/mpeg4-export.md``): IndexedQuadSet →
   IndexedFaceSet (exact); ColorRGBA → Color (alpha lost, warned);
   MultiTextureTransform / MultiTextureCoordinate → their one entry when all
   entries agree, else the first (warned); ``Appearance.alphaMode`` → MultiTexture
   ``transparent`` where it decides blending, else dropped (warned). Anything else
   without an MPEG-4 form (a node type or a set field missing from the MPEG-4 node
   tables) raises :class:`ConversionError` listing every case, unless
   ``lossy=True`` drops them with a warning each.
2. **Weight tracks become nodes**: a LINEAR track is a TimeSensor driving a
   CoordinateInterpolator whose key values hold one point (wᵢ, 0, 0) per weight,
   ROUTEd through a Valuator (``inMFVec3f`` → ``outMFFloat``, x·Factor1 + Offset1)
   to ``MorphShape.weights``; CUBICSPLINE is first resampled to LINEAR keys with
   a weight error ≤ :data:`CUBIC_TOLERANCE` (warned). Only the first animation's
   TimeSensor is enabled (MPEG-4 runs every TimeSensor at once).
3. **One top node**: several roots (or one that is not a Group, OrderedGroup,
   Layer2D or Layer3D) are wrapped in ``DEF PYAFX_ROOTS Group``.
4. **DEF names survive**: ``useNames true`` in the BIFSConfig when any node is named.

:func:`restore` undoes 2 and 3 on reading, so a written scene reads back with the
same roots and weight tracks.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import re

import numpy as np

from pyafx.base.errors import PyafxError
from pyafx.scene import nodes as _nodes  # noqa: F401  (registers the node tables)
from pyafx.scene.fields import values_equal
from pyafx.scene.node import Node, nodes_equal
from pyafx.scene.nodes import mpeg4_generated as _mpeg4
from pyafx.scene.scene import Descriptor, Route, Scene
from pyafx.scene.timeline import TrackBinding, WeightTrack

#: DEF name of the Group that holds several roots in one top node.
ROOTS_DEF = "PYAFX_ROOTS"
#: DEF name prefix of the TimeSensor / CoordinateInterpolator / Valuator of a weight track.
TRACK_PREFIX = "PYAFX_W"
#: Top nodes MPEG-4 BT/XMT allow.
TOP_NODES = ("Group", "OrderedGroup", "Layer2D", "Layer3D")
#: Largest weight error allowed when CUBICSPLINE tracks are resampled to LINEAR.
CUBIC_TOLERANCE = 1e-4

#: Every conversion, in words (the docs list the same).
CONVERSIONS = {
    "IndexedQuadSet": "IndexedFaceSet with coordIndex = each quad's four indices then -1 (exact)",
    "QuadSet": "IndexedFaceSet with coordIndex 0 1 2 3 -1 4 5 6 7 -1 ... (exact)",
    "ColorRGBA": "Color with the RGB part (alpha lost: warning)",
    "MultiTextureTransform": "its TextureTransform when all entries are equal, else the first (warning)",
    "MultiTextureCoordinate": "its TextureCoordinate when all entries are equal, else the first (warning)",
    "Appearance.alphaMode": "BLEND → MultiTexture transparent TRUE, OPAQUE → transparent FALSE "
                            "(when the texture is a MultiTexture); else dropped (warning)",
}


#: The InitialObjectDescriptor written for BT files that have none (as GPAC's examples).
DEFAULT_IOD = Descriptor("InitialObjectDescriptor", [
    ("objectDescriptorID", "1"),
    ("ODProfileLevelIndication", "0xFF"),
    ("sceneProfileLevelIndication", "0xFE"),
    ("audioProfileLevelIndication", "0xFF"),
    ("visualProfileLevelIndication", "0xFF"),
    ("graphicsProfileLevelIndication", "0xFE"),
    ("esdescr", [Descriptor("ES_Descriptor", [
        ("es_id", "1"),
        ("decConfigDescr", Descriptor("DecoderConfigDescriptor", [
            ("streamType", "3"),
            ("decSpecificInfo", Descriptor("BIFSConfig", [
                ("isCommandStream", "true"),
                ("pixelMetric", "false"),
                ("pixelWidth", "400"),
                ("pixelHeight", "400"),
            ])),
        ])),
    ])]),
])


class ConversionError(PyafxError):
    """The scene has parts with no MPEG-4 form; ``.problems`` lists them."""

    def __init__(self, problems: list[str], fmt: str = "BT"):
        self.problems = list(problems)
        head = (f"{len(problems)} part(s) of the scene have no MPEG-4 {fmt} form (pass --lossy / "
                f"lossy=True to drop them): ")
        super().__init__(head + "; ".join(problems))


def mpeg4_has(type_name: str, field_name: str | None = None) -> bool:
    """Do MPEG-4's node tables have this node (and field)?

    Examples
    --------
    >>> mpeg4_has("Box", "size"), mpeg4_has("Box", "solid"), mpeg4_has("IndexedQuadSet")
    (True, False, False)
    """
    t = _mpeg4.NODES.get(type_name)
    if t is None:
        return False
    if field_name is None:
        return True
    return any(f.name == field_name for f in t.fields)


# ======================================================================= prepare
def prepare(scene: Scene, *, lossy: bool = False, fmt: str = "BT") -> tuple[Scene, list[str]]:
    """A copy of ``scene`` in the MPEG-4 form BT / XMT-A writers emit, and the warnings.

    Raises
    ------
    ConversionError
        When parts have no MPEG-4 form and ``lossy`` is False.

    Examples
    --------
    >>> s = Scene(roots=[Node("Shape"), Node("Shape")])
    >>> out, warns = prepare(s)
    >>> [r.type_name for r in out.roots], out.roots[0].def_name, len(out.roots[0].children), warns
    (['Group'], 'PYAFX_ROOTS', 2, [])
    """
    # node types are shared, never copied (equality compares them by identity)
    scene = copy.deepcopy(scene)   # registered node types are not copied (NodeDecl.__deepcopy__)
    warnings: list[str] = []
    problems: list[str] = []
    _Converter(scene, warnings, problems, lossy).run()
    if problems and not lossy:
        raise ConversionError(problems, fmt)
    warnings.extend(problems)
    odd = [b.time_ms for b in scene.commands if not float(b.time_ms).is_integer()]
    if odd:
        warnings.append(f"{len(odd)} command time(s) are not whole milliseconds (first: AT {odd[0]!r}); "
                        f"the BIFS stream of the default descriptor counts whole milliseconds "
                        f"(timeStampResolution 1000), so MP4Box truncates them")
    _tracks_to_nodes(scene, warnings)
    if (len(scene.roots) != 1 or scene.roots[0].type_name not in TOP_NODES) and all(
            "SF3DNode" in r.decl.ndts for r in scene.roots):
        # (roots that are no 3D node cannot be a Group's children: such a fragment stays as it is)
        scene.roots = [Node("Group", ROOTS_DEF, children=scene.roots)]
    if any(n.def_name for n in scene.nodes()):
        scene.iod = _with_use_names(scene.iod)
    return scene, warnings


class _Converter:
    """Rewrites X3D-only nodes and fields, keeping shared nodes shared."""

    def __init__(self, scene: Scene, warnings: list[str], problems: list[str], lossy: bool):
        self.scene = scene
        self.warnings = warnings
        self.problems = problems
        self.lossy = lossy
        self.done: dict[int, Node | None] = {}

    def run(self) -> None:
        s = self.scene
        s.roots = [r for r in (self.node(n, n.label()) for n in s.roots) if r is not None]
        empty = {id(b) for b in s.commands if not b.commands}
        for block in s.commands:
            kept_commands = []
            for c in block.commands:
                if isinstance(c.value, Node):
                    c.value = self.node(c.value, f"AT {block.time_ms:g}/{c.value.label()}")
                elif isinstance(c.value, list) and c.value and isinstance(c.value[0], Node):
                    c.value = [v for v in (self.node(n, n.label()) for n in c.value) if v is not None]
                if c.target is not None:
                    target = self.done.get(id(c.target), c.target)
                    if target is None or (c.field and not _has_field(target, c.field)):
                        self._loss(f"AT {block.time_ms:g}: {c.kind} {c.target.label()}"
                                   f"{'.' + c.field if c.field else ''}", "its target has no MPEG-4 form")
                        continue
                    c.target = target
                for ref in ("index_from", "value_from"):     # XREPLACE's other nodes
                    r = getattr(c, ref)
                    if r is not None and self.done.get(id(r[0]), r[0]) is not None:
                        setattr(c, ref, (self.done.get(id(r[0]), r[0]), r[1]))
                kept_commands.append(c)
            block.commands = kept_commands
        # drop the blocks that lost every command here; an empty block as written stays
        s.commands = [b for b in s.commands if b.commands or id(b) in empty]
        kept = []
        for r in s.routes:
            a, b = self.done.get(id(r.from_node), r.from_node), self.done.get(id(r.to_node), r.to_node)
            if a is None or b is None or not (_has_event(a, r.from_field) and _has_event(b, r.to_field)):
                self._loss(f"ROUTE {r.from_node.label()}.{r.from_field} TO {r.to_node.label()}."
                           f"{r.to_field}", "an end has no MPEG-4 form")
                continue
            # (name and PROTO-instance ends as written are kept: the BT writer writes them)
            kept.append(dataclasses.replace(r, from_node=a, to_node=b))
        s.routes = kept
        for b in s.weight_tracks:
            b.target = self.done.get(id(b.target), b.target)

    def _loss(self, where: str, what: str) -> None:
        msg = f"{where}: {what}"
        (self.warnings if self.lossy else self.problems).append(msg if not self.lossy else msg + "; dropped")

    def node(self, node: Node, path: str) -> Node | None:
        if id(node) in self.done:
            return self.done[id(node)]
        new = self._convert(node, path)
        self.done[id(node)] = new
        if new is None:
            return None
        for fd in list(new.decl.data_fields()):
            if fd.type.kind != "node" or fd.name not in new.values:
                continue
            v = new.values[fd.name]
            if fd.type.multi:
                new.values[fd.name] = [c for c in (self.node(x, f"{path}.{fd.name}[{i}]/{x.label()}")
                                                   for i, x in enumerate(v)) if c is not None]
            elif v is not None:
                new.values[fd.name] = self.node(v, f"{path}.{fd.name}/{v.label()}")
        self._check_fields(new, path)
        return new

    def _check_fields(self, node: Node, path: str) -> None:
        t = node.type_name
        for fd in list(node.decl.data_fields()):
            if fd.name in node.values and not _has_field(node, fd.name):
                if values_equal(fd.type, node.values[fd.name], fd.default):
                    del node.values[fd.name]
                    continue
                self._loss(f"{path}.{fd.name}", f"{t}.{fd.name} has no MPEG-4 field")
                del node.values[fd.name]

    def _convert(self, node: Node, path: str) -> Node | None:
        t = node.type_name
        if t in ("IndexedQuadSet", "QuadSet"):
            return self._quads(node)
        if t == "ColorRGBA":
            col = np.asarray(node.get("color"), np.float32).reshape(-1, 4)
            self.warnings.append(f"{path}: X3D ColorRGBA written as MPEG-4 Color; alpha dropped")
            return _like(node, "Color", color=col[:, :3])
        if t in ("MultiTextureTransform", "MultiTextureCoordinate"):
            fname = "textureTransform" if t == "MultiTextureTransform" else "texCoord"
            items = node.get(fname)
            if not items:
                self.warnings.append(f"{path}: empty X3D {t} dropped")
                return None
            if not all(nodes_equal(items[0], x) for x in items[1:]):
                self.warnings.append(f"{path}: X3D {t} with {len(items)} different entries written as "
                                     f"its first {items[0].type_name} (MPEG-4 has one per shape)")
            return items[0]
        if t == "Appearance" and node.is_set("alphaMode"):
            self._alpha_mode(node, path)
        if not mpeg4_has(t) and not node.decl.dynamic:   # (an EXTERNPROTO instance is BT's own)
            self._loss(path, f"X3D node {t} has no MPEG-4 form")
            return None
        return node

    @staticmethod
    def _quads(node: Node) -> Node:
        if node.type_name == "IndexedQuadSet":
            idx = np.asarray(node.get("index"), np.int64)
        else:
            coord = node.get("coord")
            n = len(coord.get("point")) if coord is not None else 0
            idx = np.arange(n, dtype=np.int64)
        q = idx[: len(idx) // 4 * 4].reshape(-1, 4)  # X3D ignores a trailing partial quad
        ci = np.concatenate([q, -np.ones((len(q), 1), np.int64)], axis=1).reshape(-1)
        new = _like(node, "IndexedFaceSet", coordIndex=ci)
        for f in ("coord", "color", "normal", "texCoord", "ccw", "colorPerVertex", "normalPerVertex", "solid"):
            if node.is_set(f):
                new.set(f, node.get(f))
        return new

    def _alpha_mode(self, app: Node, path: str) -> None:
        mode = app.get("alphaMode")
        tex = app.get("texture")
        mat = app.get("material")
        opaque_ok = mat is None or mat.get("transparency") == 0
        if tex is not None and tex.type_name == "MultiTexture" and (mode == "BLEND" or (mode == "OPAQUE" and opaque_ok)):
            tex.set("transparent", mode == "BLEND")
        elif mode != "AUTO":
            self.warnings.append(f"{path}.alphaMode: X3D alphaMode {mode!r} has no MPEG-4 form here; dropped")
        del app.values["alphaMode"]
        if app.is_set("alphaCutoff"):
            if app.get("alphaCutoff") != app.field_decl("alphaCutoff").default:
                self.warnings.append(f"{path}.alphaCutoff: X3D alphaCutoff has no MPEG-4 form; dropped")
            del app.values["alphaCutoff"]


def _like(old: Node, type_name: str, **fields) -> Node:
    new = Node(type_name, old.def_name, **fields)
    new.location = old.location
    return new


def _has_field(node: Node, fname: str) -> bool:
    """MPEG-4 has this field of this node, or the file declared it (a Script's interface,
    an EXTERNPROTO's)."""
    d = node.decl
    f = d.fields.get(fname)
    # told apart by identity: a file's row may reuse a name the table has ('field')
    declared = f is not None and d.dynamic and (d.base is None or d.base.fields.get(fname) is not f)
    return declared or mpeg4_has(node.type_name, fname)


def _has_event(node: Node, fname: str) -> bool:
    return _has_field(node, fname) or (
        fname.startswith("set_") and _has_field(node, fname[4:])) or (
        fname.endswith("_changed") and _has_field(node, fname[:-8]))


def _with_use_names(iod: Descriptor | None) -> Descriptor:
    iod = copy.deepcopy(iod or DEFAULT_IOD)
    stack = [iod]
    while stack:
        d = stack.pop()
        if d.type_name == "BIFSConfig":
            d.items = [(k, v) for k, v in d.items if k.lower() != "usenames"] + [("useNames", "true")]
        for _, v in d.items:
            stack.extend(x for x in (v if isinstance(v, list) else [v]) if isinstance(x, Descriptor))
    return iod


# ================================================================ weight tracks
def linear_keys(track: WeightTrack, tolerance: float = CUBIC_TOLERANCE) -> tuple[np.ndarray, np.ndarray]:
    """``(times_s (K,), values (K, n))`` of a LINEAR track equal to ``track``
    (CUBICSPLINE: resampled so that no weight is off by more than ``tolerance``).

    On each key interval the Hermite cubic's second derivative is linear in t,
    so its largest magnitude M sits at an end; linear interpolation over steps of
    h is off by at most h²M/8, which gives the number of steps.

    Examples
    --------
    >>> tr = WeightTrack([0, 1], [[[0], [0], [3]], [[3], [1], [0]]], "cubicspline")
    >>> t, v = linear_keys(tr)
    >>> s = np.linspace(0, 1, 1001)
    >>> float(np.max(np.abs(np.interp(s, t, v[:, 0]) - [tr(x)[0] for x in s]))) <= 1e-4
    True
    """
    if track.interpolation != "cubicspline":
        return track.times_s.copy(), track.key_values().astype(np.float64)
    t = track.times_s
    ts, vs = [t[:1]], [track(t[0])[None]]
    budget = tolerance * 0.9  # room for float32 storage of keys and values
    for k in range(len(t) - 1):
        dt = t[k + 1] - t[k]
        v0, b0 = track.values[k, 1], track.values[k, 2] * dt
        v1, a1 = track.values[k + 1, 1], track.values[k + 1, 0] * dt
        # p(s) = h00 v0 + h10 b0 + h01 v1 + h11 a1; p''(s) at s = 0 and 1, per unit s²
        d0 = -6 * v0 - 4 * b0 + 6 * v1 - 2 * a1
        d1 = 6 * v0 + 2 * b0 - 6 * v1 + 4 * a1
        m = float(max(np.max(np.abs(d0)), np.max(np.abs(d1)), 0.0))
        steps = max(1, math.ceil(math.sqrt(m / (8 * budget)))) if m > 0 else 1
        inner = t[k] + dt * np.arange(1, steps + 1) / steps
        inner[-1] = t[k + 1]
        ts.append(inner)
        vs.append(np.array([track(x) for x in inner]))
    return np.concatenate(ts), np.concatenate(vs)


def _cycle_interval(times: np.ndarray) -> float:
    """The track's duration when every key time / duration is exact in float32 (the
    CoordinateInterpolator's key is MFFloat), else the next power of two, for which
    dividing is exact: reading back then gives the very same key times."""
    dur = float(times[-1]) if times[-1] > 0 else 1.0
    keys = (times / dur).astype(np.float32)
    if np.array_equal(keys.astype(np.float64) * dur, times):
        return dur
    return float(2.0 ** math.ceil(math.log2(dur)))


def _name_part(text: str) -> str:
    """An animation name as DEF-name characters (reversible: ``_XX`` hex escapes)."""
    return "".join(c if c.isascii() and c.isalnum() else
                   (f"_{ord(c):02X}" if ord(c) < 256 else f"_u{ord(c):04X}") for c in text)


def _unname_part(text: str) -> str:
    return re.sub(r"_u([0-9A-F]{4})|_([0-9A-F]{2})", lambda m: chr(int(m.group(1) or m.group(2), 16)), text)


def _tracks_to_nodes(scene: Scene, warnings: list[str]) -> None:
    bindings = list(scene.weight_tracks)
    scene.weight_tracks = []
    if not bindings:
        return
    names = []
    for b in bindings:
        if b.animation not in names:
            names.append(b.animation)
    extra: list[Node] = []
    used = {n.def_name for n in scene.nodes() if n.def_name}
    for i, b in enumerate(bindings):
        if b.track.interpolation == "cubicspline":
            warnings.append(f"CUBICSPLINE weight track of {b.target.label()} resampled to LINEAR keys "
                            f"(weights within {CUBIC_TOLERANCE:g})")
        times, vals = linear_keys(b.track)
        if not b.target.def_name:
            k = 0
            while f"{TRACK_PREFIX}M{k}" in used:
                k += 1
            b.target.def_name = f"{TRACK_PREFIX}M{k}"
            used.add(b.target.def_name)
        cyc = _cycle_interval(times)
        stem = f"{TRACK_PREFIX}{i}_{names.index(b.animation)}_{_name_part(b.animation)}"
        n = vals.shape[1]
        kv = np.zeros((len(times), n, 3), np.float32)
        kv[:, :, 0] = vals
        ts = Node("TimeSensor", f"{stem}_T", cycleInterval=cyc, enabled=b.animation == names[0])
        ci = Node("CoordinateInterpolator", f"{stem}_C", key=(times / cyc).astype(np.float32),
                  keyValue=kv.reshape(-1, 3))
        va = Node("Valuator", f"{stem}_V")
        extra += [ts, ci, va]
        scene.routes += [Route(ts, "fraction_changed", ci, "set_fraction"),
                         Route(ci, "value_changed", va, "inMFVec3f"),
                         Route(va, "outMFFloat", b.target, "weights")]
    scene.roots = scene.roots + extra


# ======================================================================= restore
def restore(scene: Scene) -> Scene:
    """Undo :func:`prepare`'s wrapping and weight-track nodes in a scene just read
    (in place; returns it)."""
    if len(scene.roots) == 1 and scene.roots[0].type_name == "Group" and scene.roots[0].def_name == ROOTS_DEF:
        scene.roots = list(scene.roots[0].get("children"))
    _nodes_to_tracks(scene)
    return scene


_TRACK_RX = re.compile(re.escape(TRACK_PREFIX) + r"(\d+)_(\d+)_(\w*)_T$")


def _nodes_to_tracks(scene: Scene) -> None:
    by_from: dict[tuple[int, str], list[Route]] = {}
    for r in scene.routes:
        by_from.setdefault((id(r.from_node), r.from_field), []).append(r)
    found = []
    for ts in list(scene.roots):
        m = _TRACK_RX.match(ts.def_name or "") if ts.type_name == "TimeSensor" else None
        if not m:
            continue
        r1 = by_from.get((id(ts), "fraction_changed"), [])
        if len(r1) != 1 or r1[0].to_node.type_name != "CoordinateInterpolator":
            continue
        ci = r1[0].to_node
        r2 = by_from.get((id(ci), "value_changed"), [])
        if len(r2) != 1 or r2[0].to_node.type_name != "Valuator" or r2[0].to_field != "inMFVec3f":
            continue
        va = r2[0].to_node
        r3 = by_from.get((id(va), "outMFFloat"), [])
        if len(r3) != 1 or r3[0].to_node.type_name != "MorphShape" or r3[0].to_field != "weights":
            continue
        if any(va.is_set(f) and not values_equal(va.field_decl(f).type, va.get(f), va.field_decl(f).default)
               for f in ("Factor1", "Offset1", "Sum")) or ts.get("startTime") != 0 or ts.get("loop"):
            continue
        key = np.asarray(ci.get("key"), np.float64)
        kv = np.asarray(ci.get("keyValue"), np.float64)
        target = r3[0].to_node
        n = len(target.get("targetShapes"))
        if key.size == 0 or kv.shape[0] != key.size * n or np.any(kv[:, 1:] != 0):
            continue
        track = WeightTrack(key * ts.get("cycleInterval"), kv[:, 0].reshape(key.size, n), "linear")
        found.append((int(m.group(1)), _unname_part(m.group(3)), target, track, (ts, ci, va), r1 + r2 + r3))
    if not found:
        return
    drop_nodes = {id(x) for f in found for x in f[4]}
    drop_routes = {id(r) for f in found for r in f[5]}
    scene.roots = [r for r in scene.roots if id(r) not in drop_nodes]
    scene.routes = [r for r in scene.routes if id(r) not in drop_routes]
    for _, anim, target, track, chain, routes in sorted(found, key=lambda f: f[0]):
        if target.def_name and target.def_name.startswith(TRACK_PREFIX + "M"):
            target.def_name = None
        scene.weight_tracks.append(TrackBinding(target, track, anim, stored_as=(chain, tuple(routes))))


__all__ = ["prepare", "restore", "ConversionError", "CONVERSIONS", "ROOTS_DEF", "TRACK_PREFIX",
           "CUBIC_TOLERANCE", "linear_keys", "mpeg4_has", "TOP_NODES"]
