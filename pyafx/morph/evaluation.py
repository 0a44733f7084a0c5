"""MorphShape evaluation (AFX Amd 1, 4.3.6): **M = B + Σᵢ (Tᵢ − B) · wᵢ**  (ADM1-1).

Pure numpy/numba, no rendering. A MorphShape is compiled once into a
:class:`MorphModel`: every morphable value of the base (every SF/MF float field
reachable from the base Shape, docs/standard.md §1) becomes a *channel*; each target's
difference ``Tᵢ − B`` for it is stored

* **dense** — a row of a ``(n_dense_targets, n_values)`` float32 matrix, or
* **sparse** — only the rows (vertices) that move, when fewer than a third do,
  merged over all sparse targets into one row-major (CSR) table so one
  parallel pass over the moved rows evaluates them without write conflicts,
* or not at all when the target equals the base there (or leaves the component
  out: zero delta).

Re-evaluating with new weights then costs O(values that differ), with zero
weights skipped. Results are written into per-channel buffers that
:meth:`MorphModel.evaluate_arrays` returns directly (fast path) and
:meth:`MorphModel.evaluate` copies into new nodes (never touching the scene).

Decisions (docs/decisions/morph.md): unset SF fields of a present target node
read as their declared default (VRML semantics, robust to writers that omit
defaults); an empty MF array or an absent node contributes zero delta; values
with a finite declared range (colours, Material, alphaCutoff) are clamped to it
after morphing; normals are stored unnormalised and :func:`renormalize` makes
them unit length for lighting; nested MorphShapes are evaluated (at their own
weights) before the outer morph.
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass, field
from typing import Iterable, Sequence

import numpy as np
from pyafx.base.numba_cache import njit, prange  # numba itself: on first call

from pyafx.base.errors import ValidationError
from pyafx.scene.node import Node, walk

#: A target moving at most this fraction of a channel's rows is stored sparsely.
SPARSE_FRACTION = 1.0 / 3.0
#: Values per work item of the dense kernel (fits L1/L2 with its float64 accumulator).
_CHUNK = 4096


# ============================================================ kernels + twins
@njit(parallel=True, cache=True, fastmath=True)
def _dense_kernel(base, deltas, active, w, out):  # pragma: no cover - compiled
    """out = base + Σ_a w[active[a]] · deltas[active[a]]; flat float32 arrays.

    Each worker owns a block of values and streams the active delta rows over
    it four at a time (one read-modify-write of the block per four targets),
    so the kernel runs at memory bandwidth like BLAS gemv. Sums are float32:
    the result is stored as float32 anyway, and the error stays within a few
    float32 ulps of the exact value."""
    m = base.shape[0]
    nch = (m + _CHUNK - 1) // _CHUNK
    na = active.shape[0]
    for c in prange(nch):
        s = c * _CHUNK
        e = min(s + _CHUNK, m)
        n = e - s
        o = out[s:e]
        o[:] = base[s:e]
        a = 0
        while a + 4 <= na:
            t0, t1, t2, t3 = active[a], active[a + 1], active[a + 2], active[a + 3]
            w0, w1 = np.float32(w[t0]), np.float32(w[t1])
            w2, w3 = np.float32(w[t2]), np.float32(w[t3])
            d0, d1, d2, d3 = deltas[t0, s:e], deltas[t1, s:e], deltas[t2, s:e], deltas[t3, s:e]
            for j in range(n):
                o[j] += (w0 * d0[j] + w1 * d1[j]) + (w2 * d2[j] + w3 * d3[j])
            a += 4
        while a < na:
            wt = np.float32(w[active[a]])
            d = deltas[active[a], s:e]
            for j in range(n):
                o[j] += wt * d[j]
            a += 1


@njit(parallel=True, cache=True)
def _sparse_kernel(rows, ptr, erow, tgt, vals, w, base, out, add, bounds):  # pragma: no cover - compiled
    """out[r] = (out[r] if add else base[r]) + Σ w[tgt[e]] · vals[e] over the entries e
    of each moved row r (rows ``rows[u]``, entries ``ptr[u]:ptr[u+1]``, ``erow[e]`` the
    row of entry e).

    Work item c owns the moved rows ``bounds[c]:bounds[c+1]`` and their entries, so the
    items run in parallel without conflicts. Each first resets its rows to the base,
    then streams its entries in one flat loop: no per-row inner loop whose varying
    trip count mispredicts a branch per row (that loop made the kernel 2.4x slower,
    issue 25). Sums in float32, like the dense kernel."""
    k = base.shape[1]
    for c in prange(bounds.shape[0] - 1):
        # unsigned loop bounds: numba then drops the negative-index wrap-around test
        # on every access (1.3x, issue 25)
        u0, u1 = np.uint64(bounds[c]), np.uint64(bounds[c + 1])
        e0, e1 = np.uint64(ptr[u0]), np.uint64(ptr[u1])
        if not add and k == 3:
            for u in range(u0, u1):
                r = rows[u]
                out[r, 0] = base[r, 0]
                out[r, 1] = base[r, 1]
                out[r, 2] = base[r, 2]
        elif not add:
            for u in range(u0, u1):
                r = rows[u]
                for j in range(k):
                    out[r, j] = base[r, j]
        if k == 3:       # positions, normals, colours: unrolled (loops over k cost 2x)
            for e in range(e0, e1):
                r = erow[e]
                wt = np.float32(w[tgt[e]])
                out[r, 0] += wt * vals[e, 0]
                out[r, 1] += wt * vals[e, 1]
                out[r, 2] += wt * vals[e, 2]
        else:
            for e in range(e0, e1):
                r = erow[e]
                wt = np.float32(w[tgt[e]])
                for j in range(k):
                    out[r, j] += wt * vals[e, j]


#: Moved rows per work item of the sparse kernel (a few per thread balance the load).
_SPARSE_ROWS_PER_ITEM = 16384


def sparse_layout(rows: np.ndarray, ptr: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(erow, bounds)`` for :func:`_sparse_kernel`: the row of each entry, and the
    work items' boundaries in ``rows`` (CSR ``rows``/``ptr`` as :class:`Channel` has them).

    Examples
    --------
    >>> erow, bounds = sparse_layout(np.array([3, 7], np.int32), np.array([0, 2, 3]))
    >>> erow.tolist(), bounds.tolist()
    ([3, 3, 7], [0, 2])
    """
    erow = np.repeat(np.asarray(rows, np.int32), np.diff(ptr))
    n_items = max(1, -(-len(rows) // _SPARSE_ROWS_PER_ITEM))
    bounds = np.linspace(0, len(rows), n_items + 1).astype(np.int64)
    return erow, bounds


# ==================================================================== model
@dataclass
class Channel:
    """One morphed field of one base node.

    Attributes
    ----------
    node_index : int
        Index of the node in :attr:`MorphModel.base_nodes`.
    field : str
        Field name (``'point'``, ``'diffuseColor'`` …).
    scalar : bool
        SFFloat (stored as one row of width 1).
    multi : bool
        MF field (else SF).
    base : (n, k) float32
        Base values, one row per value.
    dense_targets : (Td,) int64
        Targets with a dense delta, indices into the weight vector.
    dense : (Td, n*k) float32
        Their deltas ``Tᵢ − B`` (row-major flattened values).
    sp_rows, sp_ptr, sp_target, sp_vals :
        Sparse deltas of all other targets, by moved row (CSR): rows
        ``(U,) int32``, ``(U+1,) int64`` offsets into ``(nnz,) int32`` target
        indices and ``(nnz, k) float32`` values.
    clamp : (lo, hi) or None
        Legal range applied after morphing.
    """

    node_index: int
    field: str
    scalar: bool
    multi: bool
    base: np.ndarray
    dense_targets: np.ndarray
    dense: np.ndarray
    sp_rows: np.ndarray
    sp_ptr: np.ndarray
    sp_target: np.ndarray
    sp_vals: np.ndarray
    clamp: tuple[float, float] | None
    sp_erow: np.ndarray = field(repr=False, default=None)
    sp_bounds: np.ndarray = field(repr=False, default=None)
    out: np.ndarray = field(repr=False, default=None)
    _had_dense: bool = field(repr=False, default=True)

    @property
    def delta_nbytes(self) -> int:
        """Bytes of delta data (dense values + sparse values, rows and target ids)."""
        return int(self.dense.nbytes + self.sp_vals.nbytes + self.sp_target.nbytes
                   + self.sp_rows.nbytes + self.sp_ptr.nbytes)

    def value(self, arr: np.ndarray):
        """``arr`` (n, k) in the field's canonical form (scalar, (k,), (n,) or (n, k))."""
        if not self.multi:
            return float(arr[0, 0]) if self.scalar else arr[0].copy()
        return arr[:, 0].copy() if self.scalar else arr.copy()


def _as_rows(value, scalar: bool, multi: bool) -> np.ndarray:
    a = np.asarray(value, dtype=np.float64)
    if not multi:
        return a.reshape(1, -1)
    return a.reshape(-1, 1) if scalar else a.reshape(len(a), -1)


def _closed_range(fd) -> tuple[float, float] | None:
    """Clamp bounds: a declared range finite at both ends (colours, Material, alphaCutoff)."""
    r = fd.range
    if r is None or not (np.isfinite(r.lo) and np.isfinite(r.hi)):
        return None
    return float(r.lo), float(r.hi)


def _place(node: Node) -> tuple:
    return node.field_locations.get("weights") or node.location, f"{node.label()}.weights"


def check_weights(morph: Node, weights, n_targets: int) -> np.ndarray:
    """The weight vector as ``(n_targets,) float64``, or a ValidationError naming the morph.

    Examples
    --------
    >>> import pyafx
    >>> m = Node("MorphShape", def_name="FACE")
    >>> check_weights(m, [0.5], 0)
    Traceback (most recent call last):
    ...
    pyafx.base.errors.ValidationError: <string>: MorphShape 'FACE'.weights: has 1 weight(s) for 0 target shape(s); there must be one weight per target
    """
    loc, path = _place(morph)
    loc = loc if loc is not None else _empty_location()
    w = np.asarray(weights, dtype=np.float64).reshape(-1)
    if w.shape[0] != n_targets:
        raise ValidationError(f"has {w.shape[0]} weight(s) for {n_targets} target shape(s); there "
                              f"must be one weight per target", loc, path)
    if not np.all(np.isfinite(w)):
        k = int(np.argmin(np.isfinite(w)))
        raise ValidationError(f"weight {k} is {w[k]}; weights must be finite numbers", loc, path)
    return w


def _empty_location():
    from pyafx.base.errors import Location

    return Location()


class MorphModel:
    """A compiled MorphShape: base values plus per-target deltas (dense or sparse).

    Parameters
    ----------
    morph : Node
        A ``MorphShape``. It is validated (same tools, equal lengths, equal
        non-morphable fields) and nested MorphShapes are evaluated first.

    Attributes
    ----------
    morph : Node
    n_targets : int
    base_shape : Node
        The (resolved) base Shape.
    base_nodes : list of Node
        Nodes of the base, depth first; channels refer to them by index.
    channels : list of Channel
        Only fields some target changes.

    Examples
    --------
    >>> import pyafx
    >>> s = pyafx.loads('''DEF M MorphShape {
    ...   baseShape Shape { geometry PointSet { coord Coordinate { point [0 0 0, 1 0 0] } } }
    ...   targetShapes [ Shape { geometry PointSet { coord Coordinate { point [0 0 2, 1 0 0] } } } ]
    ...   weights [0.5] }''')
    >>> model = MorphModel(s.find("M"))
    >>> model.evaluate([0.25]).geometry.coord.point.tolist()
    [[0.0, 0.0, 0.5], [1.0, 0.0, 0.0]]
    """

    def __init__(self, morph: Node, *, _stack: tuple = ()):
        if morph.decl.name != "MorphShape":
            raise ValidationError(f"{morph.label()} is not a MorphShape", morph.location, morph.label())
        self.morph = morph
        base = morph.get("baseShape")
        targets = morph.get("targetShapes")
        if base is None:
            raise ValidationError("baseShape is NULL: there is nothing to morph", morph.location,
                                  f"{morph.label()}.baseShape")
        stack = _stack + (id(morph),)
        base = _resolve(base, stack)
        targets = [_resolve(t, stack) for t in targets]
        _validate_structure(morph, base, targets)
        self.n_targets = len(targets)
        self.base_shape = base
        self.base_nodes: list[Node] = []
        index: dict[int, int] = {}
        for n in walk([base]):
            index[id(n)] = len(self.base_nodes)
            self.base_nodes.append(n)
        # (node index, field) -> list of (target, target rows (n, k) float64)
        per_field: dict[tuple[int, str], list[tuple[int, np.ndarray]]] = {}
        for ti, t in enumerate(targets):
            for b_node, t_node in _pairs(base, t):
                ib = index[id(b_node)]
                for fname, fd in b_node.decl.fields.items():
                    if fd.is_event or fd.type.kind != "float":
                        continue
                    tv = t_node.get(fname)
                    if fd.type.multi and len(tv) == 0:
                        continue  # left out: zero delta
                    per_field.setdefault((ib, fname), []).append(
                        (ti, _as_rows(tv, fd.type.width == 1, fd.type.multi)))
        self.channels: list[Channel] = []
        for (ib, fname), items in per_field.items():
            ch = _build_channel(self.base_nodes[ib], ib, fname, items)
            if ch is not None:
                self.channels.append(ch)
        self._last_w: np.ndarray | None = None

    # ------------------------------------------------------------ figures
    @property
    def delta_nbytes(self) -> int:
        """Total bytes of stored delta data."""
        return sum(c.delta_nbytes for c in self.channels)

    # --------------------------------------------------------- evaluation
    def evaluate_arrays(self, weights=None) -> list[tuple[Channel, np.ndarray]]:
        """Morphed values of every channel: ``[(channel, (n, k) float32 array), ...]``.

        The arrays are the model's own buffers, valid until the next call (copy
        them to keep them). Cost: O(delta values of targets with non-zero
        weight) — rows no target moves are not touched after the first call.

        Examples
        --------
        >>> import pyafx
        >>> s = pyafx.loads('''DEF M MorphShape {
        ...   baseShape Shape { appearance Appearance { material Material { transparency 0.5 } } }
        ...   targetShapes [ Shape { appearance Appearance { material Material { transparency 1 } } } ]
        ...   weights [0] }''')
        >>> [(c.field, a.tolist()) for c, a in MorphModel(s.find("M")).evaluate_arrays([2])]
        [('transparency', [[1.0]])]
        """
        w = check_weights(self.morph, self.morph.get("weights") if weights is None else weights,
                          self.n_targets)
        return [(ch, _eval_channel(ch, w)) for ch in self.channels]

    def evaluate(self, weights=None, *, renormalize_normals: bool = False) -> Node:
        """The morphed Shape as new nodes (the scene is never modified).

        Parameters
        ----------
        weights : sequence of float, optional
            One per target; default the MorphShape's ``weights`` field.
        renormalize_normals : bool
            Make ``Normal.vector`` unit length (what lighting needs). docs/standard.md §1
            keeps the stored result unnormalised, so the default is False.

        Returns
        -------
        Node
            A Shape with the same node types as the base.
        """
        results = self.evaluate_arrays(weights)
        memo: dict[int, Node] = {}
        shape = copy_tree(self.base_shape, memo)
        for ch, arr in results:
            node = memo[id(self.base_nodes[ch.node_index])]
            node.values[ch.field] = ch.value(arr)
        if renormalize_normals:
            for n in walk([shape]):
                if n.decl.name == "Normal" and n.is_set("vector"):
                    n.values["vector"] = renormalize(n.get("vector"))
        return shape


def _eval_channel(ch: Channel, w: np.ndarray) -> np.ndarray:
    n_rows, k = ch.base.shape
    if ch.out is None:
        ch.out = ch.base.copy()
        ch._had_dense = False
    out = ch.out
    active = ch.dense_targets[w[ch.dense_targets] != 0.0] if ch.dense_targets.size else ch.dense_targets
    has_dense = active.size > 0
    if has_dense:
        # Dense deltas are indexed by their row in ch.dense; map target ids to rows.
        rows_of = np.searchsorted(ch.dense_targets, active)
        wd = w[ch.dense_targets]
        _dense_kernel(ch.base.reshape(-1), ch.dense, rows_of.astype(np.int32), wd, out.reshape(-1))
    elif ch._had_dense:
        out[...] = ch.base  # the last call wrote dense contributions everywhere: undo them
    if ch.sp_rows.size:
        if ch.sp_erow is None:
            ch.sp_erow, ch.sp_bounds = sparse_layout(ch.sp_rows, ch.sp_ptr)
        _sparse_kernel(ch.sp_rows, ch.sp_ptr, ch.sp_erow, ch.sp_target, ch.sp_vals, w, ch.base, out,
                       has_dense, ch.sp_bounds)
    ch._had_dense = has_dense
    if ch.clamp is not None:
        lo, hi = ch.clamp
        if has_dense or not ch.sp_rows.size:
            np.clip(out, lo, hi, out=out)
        else:
            out[ch.sp_rows] = np.clip(out[ch.sp_rows], lo, hi)
    return out


def _build_channel(b_node: Node, ib: int, fname: str, items) -> Channel | None:
    fd = b_node.decl.fields[fname]
    scalar, multi = fd.type.width == 1, fd.type.multi
    base64 = _as_rows(b_node.get(fname), scalar, multi)
    base = base64.astype(np.float32)
    n_rows, k = base.shape
    dense_ids, dense_rows, sp = [], [], []
    for ti, tv in items:
        if tv.shape != base64.shape:
            raise ValidationError(f"a target's {fname} has {len(tv)} values, the base has {n_rows}; "
                                  f"morphed arrays must have equal length", b_node.location,
                                  f"{b_node.label()}.{fname}")
        # Differences in float64, rounded once to float32: closest float32 to Tᵢ − B.
        d = (tv - base64).astype(np.float32)
        moved = np.flatnonzero(np.any(d != 0, axis=1))
        if moved.size == 0:
            continue
        if n_rows > 1 and moved.size <= SPARSE_FRACTION * n_rows:
            sp.append((ti, moved, d[moved]))
        else:
            dense_ids.append(ti)
            dense_rows.append(d.reshape(-1))
    if not dense_ids and not sp:
        return None
    dense = np.ascontiguousarray(np.stack(dense_rows)) if dense_rows else np.zeros((0, n_rows * k), np.float32)
    if sp:
        rows = np.concatenate([r for _, r, _ in sp])
        tgt = np.concatenate([np.full(r.size, ti, np.int32) for ti, r, _ in sp])
        vals = np.concatenate([v for _, _, v in sp])
        order = np.argsort(rows, kind="stable")
        rows, tgt, vals = rows[order], tgt[order], np.ascontiguousarray(vals[order])
        urows, starts = np.unique(rows, return_index=True)
        ptr = np.append(starts, rows.size).astype(np.int64)
    else:
        urows, ptr = np.zeros(0, np.int32), np.zeros(1, np.int64)
        tgt, vals = np.zeros(0, np.int32), np.zeros((0, k), np.float32)
    # int32 rows and target ids: less index traffic than int64 (offsets stay int64)
    return Channel(ib, fname, scalar, multi, base, np.array(dense_ids, np.int64), dense,
                   urows.astype(np.int32), ptr, tgt, vals, _closed_range(fd))


def _pairs(b: Node, t: Node) -> Iterable[tuple[Node, Node]]:
    """(base node, target node) pairs of the same position; absent target parts are skipped."""
    yield b, t
    for fname, fd in b.decl.fields.items():
        if fd.is_event or fd.type.kind != "node":
            continue
        bv, tv = b.get(fname), t.get(fname)
        if fd.type.multi:
            for bc, tc in zip(bv, tv):
                yield from _pairs(bc, tc)
        elif bv is not None and tv is not None:
            yield from _pairs(bv, tv)


def _resolve(node: Node, stack: tuple) -> Node:
    """A nested MorphShape becomes its evaluated Shape (at its own weights)."""
    if node.decl.name != "MorphShape":
        return node
    if id(node) in stack:
        raise ValidationError("MorphShape nests itself (a MorphShape cannot be its own base or "
                              "target)", node.location, node.label())
    return _compile(node, stack).evaluate()


def _validate_structure(morph: Node, base: Node, targets: list[Node]) -> None:
    """Run the scene validator's MorphShape rules on the (resolved) morph."""
    from pyafx.base.errors import ValidationErrors
    from pyafx.scene.scene import Scene
    from pyafx.scene.validate import check

    probe = Node("MorphShape", def_name=morph.def_name)
    probe.values.update(morph.values)
    probe.values["baseShape"] = base
    probe.values["targetShapes"] = list(targets)
    probe.location, probe.field_locations = morph.location, dict(morph.field_locations)
    # Weights are checked at each evaluation (they change), not when compiling.
    probe.values["weights"] = np.zeros(len(targets), np.float32)
    errors = check(Scene(roots=[probe]), check_files=False).errors
    if errors:
        if len(errors) == 1:
            raise errors[0]
        raise ValidationErrors(errors)


# ===================================================================== cache
_CACHE: "OrderedDict[tuple, tuple[list, MorphModel]]" = OrderedDict()
#: How many compiled morphs are kept (each holds its base and delta arrays).
CACHE_SIZE = 32


def _fingerprint(morph: Node) -> list:
    """Every node and field value object under base and targets.

    Compared by identity (numbers by value): ``Node.set`` always stores a new
    object, so any change made through the node API is seen. Arrays edited in
    place are not: call :func:`invalidate` after such edits. The list holds
    strong references, so no id can be reused while the entry lives."""
    fp: list = []
    roots = [morph.get("baseShape")] + list(morph.get("targetShapes"))
    for n in walk(roots):
        fp.append(n)
        for name, v in n.values.items():
            if n is morph:
                continue
            fp.append(name)
            fp.append(v)
            if isinstance(v, list):
                fp.append(len(v))
    return fp


def _same(a: list, b: list) -> bool:
    if len(a) != len(b):
        return False
    for x, y in zip(a, b):
        if x is y:
            continue
        if isinstance(x, (bool, int, float, str)) and type(x) is type(y) and x == y:
            continue
        return False
    return True


def _compile(morph: Node, stack: tuple = ()) -> MorphModel:
    base = morph.get("baseShape")
    key = (id(base),) + tuple(id(t) for t in morph.get("targetShapes"))
    fp = _fingerprint(morph)
    hit = _CACHE.get(key)
    if hit is not None and _same(hit[0], fp):
        _CACHE.move_to_end(key)
        model = hit[1]
        model.morph = morph  # a copy (scene_at) may share base and targets
        return model
    model = MorphModel(morph, _stack=stack)
    _CACHE[key] = (fp, model)
    _CACHE.move_to_end(key)
    while len(_CACHE) > CACHE_SIZE:
        _CACHE.popitem(last=False)
    return model


def compile_morph(morph: Node) -> MorphModel:
    """The compiled model of ``morph``, built once and cached.

    The cache is keyed by the base and target nodes (so a copy of the
    MorphShape with other weights, as :func:`pyafx.scene.timeline.scene_at`
    makes, reuses it) and invalidated when any node or field value under them
    is replaced. After editing an array *in place*, call :func:`invalidate`.

    Examples
    --------
    >>> import pyafx, pyafx.examples
    >>> s = pyafx.load(pyafx.examples.EXAMPLES_DIR / "morph_anim.bt")
    >>> compile_morph(s.find("FACE")) is compile_morph(s.find("FACE"))
    True
    """
    return _compile(morph)


def invalidate(morph: Node | None = None) -> None:
    """Drop the cached model of ``morph`` (all cached models when None).

    Examples
    --------
    >>> invalidate()
    """
    if morph is None:
        _CACHE.clear()
        return
    key = (id(morph.get("baseShape")),) + tuple(id(t) for t in morph.get("targetShapes"))
    _CACHE.pop(key, None)


def evaluate(morph: Node, weights=None, *, renormalize_normals: bool = False) -> Node:
    """The Shape a MorphShape shows: new nodes holding M = B + Σᵢ (Tᵢ − B)·wᵢ.

    Parameters
    ----------
    morph : Node
        A MorphShape (refused with a :class:`~pyafx.base.errors.ValidationError`
        naming it and the field when invalid).
    weights : sequence of float, optional
        One finite weight per target (default: its ``weights`` field).
    renormalize_normals : bool
        Unit-length normals, for lighting (the stored M is not normalised).

    Returns
    -------
    Node
        A Shape with the base's node types; values with a finite legal range
        (colours, Material fields) clamped to it.

    Examples
    --------
    >>> import pyafx
    >>> s = pyafx.loads('''DEF M MorphShape {
    ...   baseShape Shape { geometry IndexedFaceSet {
    ...     coord Coordinate { point [0 0 0, 1 0 0, 0 1 0] } coordIndex [0 1 2] } }
    ...   targetShapes [ Shape { geometry IndexedFaceSet {
    ...     coord Coordinate { point [0 0 1, 1 0 1, 0 1 1] } coordIndex [0 1 2] } } ]
    ...   weights [0.5] }''')
    >>> evaluate(s.find("M")).geometry.coord.point[:, 2].tolist()
    [0.5, 0.5, 0.5]
    """
    return _compile(morph).evaluate(weights, renormalize_normals=renormalize_normals)


def evaluate_reference(morph: Node, weights=None) -> Node:
    """Slow, obvious twin of :func:`evaluate`: the formula applied field by field.

    No compilation, no sparsity, float64 arithmetic; nested MorphShapes are
    evaluated with this function too. For tests.

    Examples
    --------
    >>> import pyafx
    >>> s = pyafx.loads('''DEF M MorphShape {
    ...   baseShape Shape { geometry Sphere { radius 1 } }
    ...   targetShapes [ Shape { geometry Sphere { radius 3 } } ] weights [0.5] }''')
    >>> evaluate_reference(s.find("M")).geometry.radius
    2.0
    """
    def res(n):
        return evaluate_reference(n) if n.decl.name == "MorphShape" else n

    base, targets = res(morph.get("baseShape")), [res(t) for t in morph.get("targetShapes")]
    w = check_weights(morph, morph.get("weights") if weights is None else weights, len(targets))
    memo: dict[int, Node] = {}
    out = copy_tree(base, memo)
    for b in walk([base]):
        o = memo[id(b)]
        for fname, fd in b.decl.fields.items():
            if fd.is_event or fd.type.kind != "float":
                continue
            m = np.asarray(b.get(fname), np.float64)
            touched = False
            for wi, t in zip(w, targets):
                tn = _find_pair(base, t, b)
                if tn is None:
                    continue
                tv = np.asarray(tn.get(fname), np.float64)
                if fd.type.multi and len(tv) == 0:
                    continue
                touched = True
                m = m + (tv - np.asarray(b.get(fname), np.float64)) * wi
            if not touched:
                continue
            rng = _closed_range(fd)
            if rng is not None:
                m = np.clip(m, *rng)
            o.set(fname, m if (fd.type.multi or fd.type.width > 1) else float(m))
    return out


def _find_pair(base: Node, target: Node, b: Node) -> Node | None:
    for bn, tn in _pairs(base, target):
        if bn is b:
            return tn
    return None


def copy_tree(node: Node, memo: dict[int, Node] | None = None) -> Node:
    """A deep copy of a node graph (new nodes, copied arrays; sharing kept).

    Examples
    --------
    >>> a = Node("Coordinate", point=[[0, 0, 0]])
    >>> b = copy_tree(a); b.point[0, 0] = 5; float(a.point[0, 0])
    0.0
    """
    memo = {} if memo is None else memo
    hit = memo.get(id(node))
    if hit is not None:
        return hit
    new = Node(node.decl, node.def_name)   # the decl itself: a Script's or EXTERNPROTO's own
    memo[id(node)] = new
    new.location, new.field_locations, new.proto_name = node.location, dict(node.field_locations), node.proto_name
    for name, v in node.values.items():
        if isinstance(v, Node):
            v = copy_tree(v, memo)
        elif isinstance(v, list):
            v = [copy_tree(x, memo) if isinstance(x, Node) else x for x in v]
        elif isinstance(v, np.ndarray):
            v = v.copy()
        new.values[name] = v
    return new


def renormalize(vectors: np.ndarray) -> np.ndarray:
    """Unit-length copies of normal vectors, as lighting needs them (zero vectors stay zero).

    Parameters
    ----------
    vectors : (N, 3) float

    Returns
    -------
    (N, 3) float32

    Examples
    --------
    >>> renormalize(np.array([[0, 0, 2], [0, 0, 0]], np.float32)).tolist()
    [[0.0, 0.0, 1.0], [0.0, 0.0, 0.0]]
    """
    v = np.asarray(vectors, np.float64)
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.where(n > 0, v / np.where(n > 0, n, 1), 0).astype(np.float32)


def morph_at(scene, morph: Node | str, time_s: float | None = None, **options) -> Node:
    """The evaluated Shape of a MorphShape at ``time_s`` seconds of the scene's timeline.

    The scene at that time (:func:`pyafx.scene.timeline.scene_at`: timed commands,
    weight tracks, ROUTEs), then :func:`evaluate` of the MorphShape named ``morph``.
    (Formerly ``pyafx.scene.timeline.morph_at``.)

    Examples
    --------
    >>> import pyafx
    >>> s = pyafx.loads("DEF M MorphShape { baseShape Shape { geometry Sphere { radius 1 } } "
    ...                 "targetShapes [ Shape { geometry Sphere { radius 3 } } ] weights [0.5] }", "bt")
    >>> morph_at(s, "M", 0.0).geometry.radius
    2.0
    """
    from pyafx.scene.timeline import scene_at

    name = morph if isinstance(morph, str) else morph.def_name
    if not name:
        raise ValidationError("pass a MorphShape with a DEF name (or the name) to morph_at")
    return evaluate(scene_at(scene, time_s, **options).find(name))


__all__ = ["morph_at", "MorphModel", "Channel", "compile_morph", "evaluate", "evaluate_reference", "invalidate",
           "renormalize", "check_weights", "copy_tree",
           "SPARSE_FRACTION", "CACHE_SIZE"]
