"""The scene at time t: timed BIFS commands, weight tracks and ROUTEd interpolators.

* :func:`scene_at` — the static state of a scene at ``t_s`` seconds:
  every command block with ``time_ms <= 1000 * t_s`` applied in order (step
  semantics: ``AT 1000`` holds for t ≥ 1 s), then the weight tracks attached to
  the scene, then one cascade of ROUTE events at t (TimeSensor → interpolator
  → field). The result shares every untouched node with the input (a
  copy-on-write view: treat it as read-only); modified nodes and their
  ancestors are new.
* :class:`WeightTrack` — keyframed weights with glTF 2.0's exact ``STEP``,
  ``LINEAR`` and ``CUBICSPLINE`` semantics.
* :func:`attach` / :func:`tracks` — weight tracks bound to MorphShapes of a
  scene (what the glTF importer produces for LINEAR / CUBICSPLINE channels).

ROUTEs: TimeSensor (VRML97 timing: startTime, stopTime, cycleInterval, loop,
enabled) drives Scalar/Position/Color/Coordinate/Normal/Orientation
interpolators whose values reach any field of matching type; exposedFields
forward their new value to further ROUTEs. No VRML97 interpolator outputs
MFFloat, and the parser rejects ROUTEs between different types, so
``MorphShape.weights`` is driven through MPEG-4's Valuator (:mod:`.valuator`):
TimeSensor → CoordinateInterpolator → Valuator ``inMFVec3f`` → ``outMFFloat`` →
weights, the form weight tracks take in BT and XMT-A; or animate weights with
commands or :class:`WeightTrack`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Iterable

import numpy as np
from pyafx.base.errors import ValidationError
from pyafx.scene.node import Node, out_of_place, walk
from pyafx.scene.od import od_ref, od_table, resolve_od_url
from pyafx.scene import xreplace
from pyafx.scene.scene import Command, Route, Scene
from pyafx.scene.valuator import valuator_outputs

INTERPOLATIONS = ("linear", "step", "cubicspline")


# ================================================================ tracks
class WeightTrack:
    """Keyframed weight vectors with glTF 2.0 animation-sampler semantics.

    Parameters
    ----------
    times_s : (K,) float
        Strictly increasing key times in seconds.
    values : array
        ``(K, n)`` weight vectors for ``'linear'`` and ``'step'``; for
        ``'cubicspline'`` either ``(K, 3, n)`` (in-tangent, value, out-tangent
        per key) or ``(3K, n)`` in glTF's flat order.
    interpolation : {'linear', 'step', 'cubicspline'}
        glTF names in any case are accepted.

    Notes
    -----
    Outside the key range the first / last value holds (clamped). STEP holds
    key k's value for t_k ≤ t < t_{k+1}. CUBICSPLINE is the cubic Hermite
    spline of the glTF specification (appendix C), with tangents scaled by the
    key interval: p = (2s³−3s²+1)v_k + (s³−2s²+s)Δ b_k + (−2s³+3s²)v_{k+1}
    + (s³−s²)Δ a_{k+1}.

    Examples
    --------
    >>> tr = WeightTrack([0, 1], [[0, 1], [1, 0]])
    >>> tr(0.25).tolist(), tr(-1).tolist(), tr(5).tolist()
    ([0.25, 0.75], [0.0, 1.0], [1.0, 0.0])
    >>> WeightTrack([0, 1], [[0], [1]], "step")(0.99).tolist()
    [0.0]
    """

    def __init__(self, times_s, values, interpolation: str = "linear"):
        interp = str(interpolation).lower()
        if interp not in INTERPOLATIONS:
            raise ValidationError(f"unknown interpolation {interpolation!r} (linear, step, cubicspline)")
        t = np.asarray(times_s, np.float64).reshape(-1)
        if t.size == 0:
            raise ValidationError("a weight track needs at least one key")
        if not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
            raise ValidationError("key times must be finite and strictly increasing")
        v = np.asarray(values, np.float64)
        if interp == "cubicspline":
            if v.ndim == 2 and v.shape[0] == 3 * t.size:
                v = v.reshape(t.size, 3, -1)
            if v.ndim != 3 or v.shape[:2] != (t.size, 3):
                raise ValidationError(f"cubicspline values must be (K, 3, n) or (3K, n) for K={t.size} "
                                      f"keys, got shape {np.shape(values)}")
        else:
            if v.ndim == 1:
                v = v.reshape(t.size, -1) if t.size and v.size % t.size == 0 else v
            if v.ndim != 2 or v.shape[0] != t.size:
                raise ValidationError(f"values must be (K, n) for K={t.size} keys, got shape "
                                      f"{np.shape(values)}")
        if not np.all(np.isfinite(v)):
            raise ValidationError("weight track values contain NaN or infinity")
        self.times_s = t
        self.values = v
        self.interpolation = interp

    @property
    def n_weights(self) -> int:
        return int(self.values.shape[-1])

    @property
    def duration_s(self) -> float:
        return float(self.times_s[-1])

    def key_values(self) -> np.ndarray:
        """``(K, n)`` the value at each key (tangents dropped)."""
        return self.values[:, 1] if self.interpolation == "cubicspline" else self.values

    def __call__(self, t_s: float) -> np.ndarray:
        """The weight vector at ``t_s`` seconds, ``(n,) float64``."""
        t = self.times_s
        kv = self.key_values()
        if t_s <= t[0]:
            return kv[0].copy()
        if t_s >= t[-1]:
            return kv[-1].copy()
        k = int(np.searchsorted(t, t_s, side="right")) - 1  # t[k] <= t_s < t[k+1]
        if self.interpolation == "step":
            return kv[k].copy()
        dt = t[k + 1] - t[k]
        s = (t_s - t[k]) / dt
        if self.interpolation == "linear":
            return kv[k] * (1 - s) + kv[k + 1] * s
        v0, b0 = self.values[k, 1], self.values[k, 2]
        v1, a1 = self.values[k + 1, 1], self.values[k + 1, 0]
        s2, s3 = s * s, s * s * s
        return ((2 * s3 - 3 * s2 + 1) * v0 + (s3 - 2 * s2 + s) * dt * b0
                + (-2 * s3 + 3 * s2) * v1 + (s3 - s2) * dt * a1)

    def __repr__(self) -> str:
        return (f"WeightTrack({self.times_s.size} keys, {self.n_weights} weights, "
                f"{self.interpolation}, {self.times_s[0]:g}..{self.times_s[-1]:g} s)")


@dataclass
class TrackBinding:
    """A :class:`WeightTrack` driving ``target.weights`` (a MorphShape) in ``animation``."""

    target: Node
    track: WeightTrack
    animation: str = "default"
    #: the file's ``(nodes, routes)`` that reading turned into this track (BT/VRML written
    #: by pyafx: TimeSensor → CoordinateInterpolator → Valuator); empty when none
    stored_as: tuple = field(default=((), ()), compare=False, repr=False)


def tracks(scene: Scene) -> list[TrackBinding]:
    """The weight tracks attached to ``scene`` (a list you may edit).

    Stored as the ``weight_tracks`` attribute of the Scene.

    Examples
    --------
    >>> tracks(Scene())
    []
    """
    lst = getattr(scene, "weight_tracks", None)
    if lst is None:
        lst = []
        scene.weight_tracks = lst
    return lst


def attach(scene: Scene, target: Node | str, track: WeightTrack, animation: str = "default") -> TrackBinding:
    """Bind ``track`` to a MorphShape (a node or its DEF name) of ``scene``.

    Examples
    --------
    >>> from pyafx.scene.node import Node
    >>> m = Node("MorphShape", def_name="M", targetShapes=[Node("Shape")], weights=[0])
    >>> s = Scene(roots=[m])
    >>> _ = attach(s, "M", WeightTrack([0, 2], [[0], [1]]))
    >>> scene_at(s, 1.0).roots[0].weights.tolist()
    [0.5]
    """
    node = scene.find(target) if isinstance(target, str) else target
    if node.decl.name != "MorphShape":
        raise ValidationError(f"{node.label()} is not a MorphShape; weight tracks drive MorphShape.weights",
                              node.location, node.label())
    n = len(node.get("targetShapes"))
    if track.n_weights != n:
        raise ValidationError(f"the track has {track.n_weights} weight(s) per key but the MorphShape has "
                              f"{n} target(s)", node.location, f"{node.label()}.weights")
    b = TrackBinding(node, track, animation)
    tracks(scene).append(b)
    return b


def animations(scene: Scene) -> list[str]:
    """Names of the animations among the scene's weight tracks, in first-seen order."""
    out: list[str] = []
    for b in tracks(scene):
        if b.animation not in out:
            out.append(b.animation)
    return out


def duration_s(scene: Scene, animation: str | None = None) -> float:
    """When the last command or key of the (chosen) animation happens, in seconds."""
    ends = [b.time_ms / 1000 for b in scene.commands]
    ends += [b.track.duration_s for b in tracks(scene) if animation is None or b.animation == animation]
    return max(ends, default=0.0)


# ============================================================ copy on write
class _Overlay:
    """Copy-on-write edits of a scene graph; ``resolve`` builds the new graph."""

    def __init__(self, roots: list[Node]):
        self.clones: dict[int, Node] = {}
        self.replaced: dict[int, Node | None] = {}   # id(node) -> replacement (None: deleted)
        self.roots = list(roots)
        self.routes_added: list[Route] = []
        self._built: dict[int, Node | None] = {}
        self._own: set[int] = set()

    def current(self, node: Node) -> Node:
        while id(node) in self.replaced and self.replaced[id(node)] is not None:
            node = self.replaced[id(node)]
        return self.clones.get(id(node), node)

    def writable(self, node: Node) -> Node:
        """The overlay's own copy of ``node`` (made on first write)."""
        node = self.current(node)
        if id(node) in self._own:
            return node
        clone = _shallow(node)
        self.clones[id(node)] = clone
        self._own.add(id(clone))
        return clone

    def resolve(self, node: Node | None) -> Node | None:
        """The node as the new graph has it: replaced, deleted, or rebuilt with new children."""
        if node is None:
            return None
        key = id(node)
        if key in self._built:
            return self._built[key]
        if key in self.replaced:
            rep = self.replaced[key]
            out = None if rep is None else self.resolve(rep)
            self._built[key] = out
            return out
        cur = self.clones.get(key, node)
        self._built[key] = cur  # breaks cycles (PROTO graphs); refined below
        changed = cur is not node
        new_values = {}
        for fname, fd in cur.decl.fields.items():
            if fd.type.kind != "node" or fname not in cur.values:
                continue
            v = cur.values[fname]
            if fd.type.multi:
                nv = [self.resolve(c) for c in v]
                nv = [c for c in nv if c is not None]
                if len(nv) != len(v) or any(a is not b for a, b in zip(nv, v)):
                    new_values[fname] = nv
            else:
                nv = self.resolve(v)
                if nv is not v:
                    new_values[fname] = nv
        if new_values:
            if not changed:
                cur = _shallow(cur)
            cur.values.update(new_values)
        self._built[key] = cur
        return cur


def _shallow(node: Node) -> Node:
    new = Node(node.decl, node.def_name)   # the decl itself: a Script's or EXTERNPROTO's own
    new.values.update(node.values)
    new.location, new.field_locations, new.proto_name = node.location, dict(node.field_locations), node.proto_name
    return new


def _edit_mf(old, index: int | None, value=None, *, insert: bool = False, delete: bool = False):
    """A new MF value with one element replaced / inserted / deleted (index -1 = end)."""
    if isinstance(old, np.ndarray):
        lst = list(old)
        rebuild = lambda l: np.array(l, dtype=old.dtype).reshape((-1,) + old.shape[1:])  # noqa: E731
    else:
        lst = list(old)
        rebuild = list
    n = len(lst)
    i = n if (index is None or index == -1) and insert else (n - 1 if index in (None, -1) else index)
    if insert:
        if not 0 <= i <= n:
            raise IndexError(i)
        lst.insert(i, value)
    else:
        if not 0 <= i < n:
            raise IndexError(i)
        if delete:
            del lst[i]
        else:
            lst[i] = value
    return rebuild(lst)


def _apply(ov: _Overlay, c: Command, scene: Scene, warnings: list[str], seeds: list) -> None:
    where = f"{c.location}: " if c.location else ""
    try:
        if c.kind == "replace_field":
            ov.writable(c.target).values[c.field] = c.value
            seeds.append((c.target, c.field, c.value))
        elif c.kind in ("replace_indexed", "insert", "delete_indexed"):
            w = ov.writable(c.target)
            old = w.get(c.field)
            if c.kind == "replace_indexed":
                w.values[c.field] = _edit_mf(old, c.index, c.value)
            elif c.kind == "insert":
                if not c.target.decl.fields[c.field].type.multi:
                    w.values[c.field] = c.value
                else:
                    w.values[c.field] = _edit_mf(old, c.index, c.value, insert=True)
            else:
                w.values[c.field] = _edit_mf(old, c.index, delete=True)
        elif c.kind == "xreplace":
            _xreplace(ov, c, seeds)
        elif c.kind == "replace_node":
            ov.replaced[id(ov.current(c.target))] = c.value
            ov.replaced.setdefault(id(c.target), c.value)
        elif c.kind == "delete":
            ov.replaced[id(ov.current(c.target))] = None
            ov.replaced[id(c.target)] = None
        elif c.kind == "replace_scene":
            ov.roots = list(c.value)
        elif c.kind == "insert_route":
            ov.routes_added.append(c.value)
        else:
            warnings.append(f"{where}{c.kind} commands are not applied by scene_at")
    except IndexError:
        warnings.append(f"{where}{c.kind} {c.target.label() if c.target else ''}.{c.field}"
                        f"[{c.index}] is out of range; ignored")


def _xreplace(ov: _Overlay, c: Command, seeds: list) -> None:
    """GPAC's extended replace as ``gf_sg_command_apply`` runs it: the index and the value
    read now (from the nodes as the earlier commands left them); a child field replaces
    that field of the child; an index past the end (or -1) is the last value, and a value
    into an empty list is its first."""
    cur = ov.current
    node, fname = c.target, c.field
    pos = xreplace.position(c, cur) if node.decl.fields[fname].type.multi else None
    if c.value_from is not None:
        value = cur(c.value_from[0]).get(c.value_from[1])
        value = value.copy() if isinstance(value, np.ndarray) else value
    else:
        value = c.value
    if c.child_field is not None and pos is not None:
        kid = xreplace.child(c, cur)
        if kid is None:
            raise IndexError(pos)
        node, fname, pos = kid, c.child_field, None
    w = ov.writable(node)
    if pos is None:
        w.values[fname] = value
        seeds.append((node, fname, value))
        return
    old = w.get(fname)
    n = len(old)
    if n == 0:
        w.values[fname] = _edit_mf(old, -1, value, insert=True)
    else:
        w.values[fname] = _edit_mf(old, pos if 0 <= pos < n else n - 1, value)


# ================================================================ routes
def _time_sensor_fraction(ts: Node, t_s: float) -> float | None:
    """VRML97 TimeSensor fraction_changed at t (None while it sends nothing)."""
    if not ts.get("enabled"):
        return None
    start, stop, cyc = ts.get("startTime"), ts.get("stopTime"), ts.get("cycleInterval")
    loop = ts.get("loop")
    if t_s < start or cyc <= 0:
        return None
    end = np.inf if loop else start + cyc
    if stop > start:
        end = min(end, stop)
    if t_s >= end:
        return 1.0 if not loop and end == start + cyc else ((end - start) % cyc) / cyc
    f = ((t_s - start) % cyc) / cyc
    return 1.0 if f == 0 and t_s > start else f


def _interpolate(node: Node, frac: float):
    """VRML97 interpolator value at ``frac`` (piecewise linear, clamped)."""
    key = np.asarray(node.get("key"), np.float64)
    kv = np.asarray(node.get("keyValue"), np.float64)
    if key.size == 0 or kv.size == 0:
        return None
    name = node.decl.name
    per = max(1, len(kv) // key.size) if name in ("CoordinateInterpolator", "NormalInterpolator") else 1
    vals = kv[: key.size * per].reshape((key.size, per) + kv.shape[1:])
    if frac <= key[0]:
        v = vals[0]
    elif frac >= key[-1]:
        v = vals[-1]
    else:
        k = int(np.searchsorted(key, frac, side="right")) - 1
        s = (frac - key[k]) / (key[k + 1] - key[k])
        if name == "OrientationInterpolator":
            v = _slerp_axis_angle(vals[k][0], vals[k + 1][0], s)[None]
        else:
            v = vals[k] * (1 - s) + vals[k + 1] * s
        if name == "NormalInterpolator":
            n = np.linalg.norm(v, axis=-1, keepdims=True)
            v = np.where(n > 0, v / np.where(n > 0, n, 1), v)
    if per == 1 and name not in ("CoordinateInterpolator", "NormalInterpolator"):
        v = v[0]
        return float(v) if np.ndim(v) == 0 else v
    return v


def _quat(r):
    ax = np.asarray(r[:3], np.float64)
    n = np.linalg.norm(ax)
    ax = ax / n if n > 0 else np.array([0, 0, 1.0])
    return np.concatenate([ax * np.sin(r[3] / 2), [np.cos(r[3] / 2)]])


def _slerp_axis_angle(r0, r1, s: float) -> np.ndarray:
    q0, q1 = _quat(r0), _quat(r1)
    d = float(np.dot(q0, q1))
    if d < 0:
        q1, d = -q1, -d
    if d > 0.9995:
        q = q0 + s * (q1 - q0)
    else:
        th = np.arccos(d)
        q = (np.sin((1 - s) * th) * q0 + np.sin(s * th) * q1) / np.sin(th)
    q /= np.linalg.norm(q)
    ang = 2 * np.arccos(np.clip(q[3], -1, 1))
    sn = np.sqrt(max(1 - q[3] ** 2, 0))
    ax = q[:3] / sn if sn > 1e-12 else np.array([0, 0, 1.0])
    return np.concatenate([ax, [ang]])


_INTERPOLATORS = {"ScalarInterpolator", "PositionInterpolator", "ColorInterpolator",
                  "CoordinateInterpolator", "NormalInterpolator", "OrientationInterpolator"}


def _cascade(ov: _Overlay, routes: list[Route], t_s: float, warnings: list[str],
             seeds: list[tuple[Node, str, object]]) -> None:
    """One timestamp of VRML event propagation: each (node, field) fires at most once.

    ``seeds`` are the fields commands and tracks changed; their ROUTEs fire too
    (a command's event happened at its own time, and the value it forwarded
    persists, so forwarding it now gives the same state)."""
    by_src: dict[tuple[int, str], list[Route]] = {}
    for r in routes:
        by_src.setdefault((id(r.from_node), r.from_field), []).append(r)
    queue: list[tuple[Node, str, object]] = list(seeds)
    for r in routes:
        n = r.from_node
        if n.decl.name == "TimeSensor" and r.from_field == "fraction_changed":
            f = _time_sensor_fraction(ov.current(n), t_s)
            if f is not None:
                queue.append((n, "fraction_changed", f))
    fired: set[tuple[int, str]] = set()
    while queue:
        node, fname, value = queue.pop(0)
        if (id(node), fname) in fired:
            continue
        fired.add((id(node), fname))
        for r in by_src.get((id(node), fname), []):
            dst = r.to_node
            fd = dst.decl.fields[r.to_field]
            if dst.decl.name == "Valuator" and fd.is_event:
                for out_field, out in valuator_outputs(ov.current(dst), r.to_field, value).items():
                    queue.append((dst, out_field, out))
                continue
            if dst.decl.name in _INTERPOLATORS and r.to_field == "set_fraction":
                v = _interpolate(ov.current(dst), float(value))
                if v is not None:
                    queue.append((dst, "value_changed", v))
                continue
            if fd.is_event:
                warnings.append(f"ROUTE to {dst.label()}.{r.to_field} is not evaluated by scene_at")
                continue
            try:
                from pyafx.scene.fields import coerce

                ov.writable(dst).values[r.to_field] = coerce(fd.type, value)
            except (TypeError, ValueError) as e:
                warnings.append(f"ROUTE {node.label()}.{fname} TO {dst.label()}.{r.to_field}: {e}")
                continue
            queue.append((dst, r.to_field, ov.writable(dst).values[r.to_field]))


# ================================================================ scene_at
def scene_at(scene: Scene, time_s: float | None = None, *, animation: str | None = None,
             routes: bool = True) -> Scene:
    """The scene's state at ``time_s`` seconds (commands, weight tracks, ROUTEs applied).

    Parameters
    ----------
    scene : Scene
    time_s : float
        Scene time in seconds (command ``AT <ms>`` blocks apply when ms ≤ 1000·time_s);
        the old keyword ``t_s=`` is deprecated.
    animation : str, optional
        Which of the attached weight-track animations plays (default: the first).
    routes : bool
        Evaluate TimeSensor → interpolator ROUTE cascades at t.

    Returns
    -------
    Scene
        No commands, no weight tracks; untouched nodes are shared with
        ``scene`` (do not modify them), changed nodes and their ancestors are
        new. ``scene`` itself is never modified.

    Examples
    --------
    >>> import pyafx, pyafx.examples
    >>> s = pyafx.load(pyafx.examples.EXAMPLES_DIR / "morph_anim.bt")
    >>> scene_at(s, 1.5).find("FACE").weights.tolist()
    [1.0, 0.0]
    """
    time_s = time_s
    if time_s is None:
        raise TypeError("scene_at() missing the scene time time_s (seconds)")
    if not np.isfinite(time_s):
        raise ValidationError(f"time {time_s} is not a finite number of seconds")
    ov = _Overlay(scene.roots)
    warnings: list[str] = []
    seeds: list[tuple[Node, str, object]] = []
    for block in scene.commands:  # in file order; equal times keep file order
        if block.time_ms <= 1000.0 * time_s:
            for c in block.commands:
                _apply(ov, c, scene, warnings, seeds)
    names = animations(scene)
    play = animation if animation is not None else (names[0] if names else None)
    if animation is not None and animation not in names:
        raise ValidationError(f"no animation named {animation!r} (known: {', '.join(names) or 'none'})")
    for b in tracks(scene):
        if b.animation == play:
            w = b.track(time_s).astype(np.float32)
            ov.writable(b.target).values["weights"] = w
            seeds.append((b.target, "weights", w))
    all_routes = list(scene.routes) + ov.routes_added
    if routes and all_routes:
        # later seeds of the same field win: keep the last one of each
        last = {}
        for n, f, v in seeds:
            last[(id(n), f)] = (n, f, v)
        _cascade(ov, all_routes, time_s, warnings, list(last.values()))
    roots = [r for r in (ov.resolve(n) for n in ov.roots) if r is not None]
    # nodes of a type read liberally (kept as text), or of a type their field does not allow,
    # take no part in the scene at t: a known node's field that holds one reads as empty, so whatever evaluates or draws the scene
    # sees only nodes of known types (the file's scene keeps them, for writing back)
    pruned = _Overlay(roots)
    if _prune_unknown(pruned, roots):
        roots = [r for r in (pruned.resolve(n) for n in roots) if r is not None]
    roots = [r for r in roots if not r.decl.unknown]
    # od:N URLs name the files the OD commands up to t give (media kept beside the scene)
    ods = _Overlay(roots)
    if _resolve_od_urls(ods, roots, od_table(scene, time_s), warnings):
        roots = [r for r in (ods.resolve(n) for n in roots) if r is not None]

    def remap(n: Node) -> Node:
        n = ov.resolve(n) or n
        n = pruned.resolve(n) or n
        return ods.resolve(n) or n

    new_routes = [Route(remap(r.from_node), r.from_field, remap(r.to_node), r.to_field, r.location)
                  for r in all_routes]
    out = Scene(roots=roots, routes=new_routes, commands=[], format=scene.format, path=scene.path,
                x3d_version=scene.x3d_version, profile=scene.profile,
                components=list(scene.components), metas=list(scene.metas), iod=scene.iod,
                warnings=list(scene.warnings) + warnings)
    out.weight_tracks = []
    return out


def _prune_unknown(ov: _Overlay, roots: list[Node]) -> bool:
    """Empty every node field that holds an out-of-place node (of an unknown, liberally
    read type, or of a type the field does not allow); True when anything changed."""
    changed = False
    for n in walk(roots):
        if n.decl.unknown:
            continue
        for fname, v in list(n.values.items()):
            fd = n.decl.fields.get(fname)
            if fd is None or fd.type.kind != "node":
                continue
            if isinstance(v, Node) and out_of_place(fd, v):
                ov.writable(n).values[fname] = None
                changed = True
            elif isinstance(v, (list, tuple)) and any(isinstance(c, Node) and out_of_place(fd, c) for c in v):
                ov.writable(n).values[fname] = [c for c in v if not (isinstance(c, Node) and out_of_place(fd, c))]
                changed = True
    return changed


def _resolve_od_urls(ov: _Overlay, roots: list[Node], table: dict, warnings: list[str]) -> bool:
    """Rewrite every url field's ``od:N`` entries (and bare OD numbers the table knows)
    to the file the object descriptor names; True when anything changed."""
    from pyafx.media.embedded import embedded_stream

    changed = False
    for n in walk(roots):
        if embedded_stream(n) is not None:     # a track of its own MP4: od:N stays, decoded when drawn
            continue
        for fname, fd in n.decl.fields.items():
            if not (fd.url or fname == "url") or fname not in n.values:
                continue
            v = n.values[fname]
            many = isinstance(v, (list, tuple))
            urls = list(v) if many else [v]
            if not all(isinstance(u, str) for u in urls) or not any(od_ref(u) for u in urls):
                continue
            new = []
            for u in urls:
                f = resolve_od_url(u, table)
                if f is None and od_ref(u, bare_numbers=False) is not None:
                    warnings.append(f"{n.label()}.{fname} {u!r}: the scene's OD commands give object "
                                    f"descriptor {od_ref(u)[0]} no file (muxInfo fileName); kept as is")
                new.append(u if f is None else f)
            if new != urls:
                ov.writable(n).values[fname] = new if many else new[0]
                changed = True
    return changed


def weights_at(scene: Scene, morph: Node | str, time_s: float | None = None, **options) -> np.ndarray:
    """``(n,) float32`` weights of a MorphShape at ``time_s`` (after commands, tracks, ROUTEs).

    Examples
    --------
    >>> import pyafx, pyafx.examples
    >>> s = pyafx.load(pyafx.examples.EXAMPLES_DIR / "morph_anim.bt")
    >>> weights_at(s, "FACE", 2.0).tolist()
    [0.5, 0.5]
    """
    name = morph if isinstance(morph, str) else morph.def_name
    st = scene_at(scene, time_s, **options)
    if name:
        return st.find(name).get("weights")
    raise ValidationError("pass a MorphShape with a DEF name (or the name) to weights_at")


__all__ = ["WeightTrack", "TrackBinding", "tracks", "attach", "animations", "duration_s",
           "scene_at", "weights_at", "INTERPOLATIONS"]
