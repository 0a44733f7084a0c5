"""The BIFS command encoder (ISO/IEC 14496-11 §8.6–8.8): commands → access units.

The inverse of :class:`~pyafx.formats.bifs.decoder.BifsDecoder`, bit for bit: the
same field tables (:func:`~pyafx.formats.bifs.tables.coding`), node codes per NDT and
version (:mod:`pyafx.scene.nodes.node_codes`; a node first listed in version *v* is
written as *v − 1* escapes, then its code), and the same QuantizationParameter state
(the decoder's rules, followed step by step: a QP in a node list applies to its
following siblings, ``isLocal`` to the next one only; ``GLOBALQP``; the coordinate
count that sizes category-14 indices).

Choices where the syntax leaves one (each the shorter):

- a node's fields as a mask (one bit per DEF field) or a list (index per field set);
- MF values and node lists as a counted vector or a terminated list;
- ROUTE lists counted or terminated.

Fields equal to their default are not written (the decoder gives the default).
PROTO instances are written as their expansion (the scene graph's form; the
decoder reads an equal graph back). A Script's interface (its declared fields, with
their defaults) and its code are written in its ``url`` (SFScript,
:mod:`~pyafx.formats.bifs.script_write`). Script text the coding cannot express, any
node a field's NDT does not allow, a value outside its quantiser's range and an id
space overflow are each a clear :class:`EncodeError` naming the node path.

Examples
--------
>>> from pyafx.scene.node import Node
>>> from pyafx.scene.scene import Command
>>> from pyafx.formats.bifs.descriptors import BifsConfig
>>> from pyafx.formats.bifs.decoder import BifsDecoder
>>> scene = Node("Group", children=[Node("Shape", geometry=Node("Box", size=[1, 2, 3]))])
>>> au = BifsEncoder(BifsConfig(), {}, {}).encode([Command("replace_scene", value=[scene])], [])
>>> len(au), BifsDecoder(BifsConfig(), "demo").decode(au, 0.0, "AU 0")[0].value[0].children[0].geometry.size
(18, array([1., 2., 3.], dtype=float32))
"""

from __future__ import annotations

import math
import struct
from functools import lru_cache

import numpy as np

from pyafx.base.errors import FormatError
from pyafx.scene.fields import values_equal, zero_value
from pyafx.scene.node import Node
from pyafx.scene.nodes import mpeg4_generated as gen
from pyafx.scene.nodes.node_codes import node_code
from pyafx.scene.od import od_ref
from pyafx.scene.scene import Command, Route
from pyafx.formats.bifs import xreplace_coding
from pyafx.formats.bifs.bitwriter import BitWriter
from pyafx.formats.bifs.descriptors import BifsConfig
from pyafx.formats.bifs.proto_encode import (ProtoCoding, ProtoPlan, command_target, route_ends)
from pyafx.formats.bifs.protos import FIELD_TYPE_CODES, SCRIPT_ACCESS, ProtoField, field_code
from pyafx.formats.bifs.qp_state import QpState
from pyafx.formats.bifs.script_write import ScriptSyntaxError, script_bits
from pyafx.formats.bifs.tables import (LAST_VERSION, QP_FIELDS, bit_size, coding, ndt_bits,
                                       quantize_linear, unit_sphere_codes)

_F32 = np.float32
_F32_DTYPE = np.dtype(np.float32)     # (the native one: an ``is`` test, other byte orders go the long way)
_FLOAT_WIDTH = {"SFFloat": 1, "SFVec2f": 2, "SFVec3f": 3, "SFVec4f": 4, "SFColor": 3, "SFRotation": 4}
_QUANT_TYPES = {"SFInt32", "SFFloat", "SFRotation", "SFVec2f", "SFVec3f", "SFColor"}


class EncodeError(FormatError):
    """A scene part BIFS cannot code: the message names the node path and the rule."""


@lru_cache(maxsize=None)
@lru_cache(maxsize=None)
def node_version_code(ndt: str, name: str) -> tuple[int, int] | None:
    """``(version, code)`` of node ``name`` in the first version of ``ndt``'s table that
    lists it (None: the NDT does not allow it).

    >>> node_version_code("SFGeometryNode", "Box"), node_version_code("SFGeometryNode", "Group")
    ((1, 2), None)
    """
    for v in range(1, LAST_VERSION + 1):
        if name in gen.NDT_NODES.get((ndt, v), ()):
            return v, node_code(ndt, v, name)
    return None


@lru_cache(maxsize=None)
def node_prefix(ndt: str, name: str) -> tuple[int, int, int] | None:
    """``(version, code, bits)``: node ``name`` in ``ndt`` is written as its code in
    ``bits`` bits, the version escapes (code 0 in each earlier table) included; None
    where the NDT does not allow it.

    >>> node_prefix("SFGeometryNode", "Box"), node_prefix("SFDepthImageNode", "DepthImageV2")
    ((1, 2, 5), (7, 1, 3))
    """
    vc = node_version_code(ndt, name)
    if vc is None:
        return None
    version, code = vc
    return version, code, sum(ndt_bits(ndt, v) for v in range(1, version + 1))


class _NodePlan:
    """What writing a node asks of its type, worked out once per node declaration:
    the DEF field rows (index, coding row, name, declaration, how "is it the default"
    is told), the DEF field names, the mask's length and a list entry's index bits.

    ``rows`` kinds: 0 an SF node (skipped when NULL), 1 an MF node (skipped when
    empty), 2 another MF field (written when not empty), 3 a scalar or string (``==``
    its default), 4 a float or int vector (its numbers against the default's),
    5 anything else (:func:`_is_default`).
    """

    __slots__ = ("name", "mpeg4", "rows", "def_names", "n_def", "def_bits")

    def __init__(self, decl):
        self.name = decl.name
        self.mpeg4 = decl.name in gen.NODES and gen.NODES[decl.name] is not None
        self.rows: list[tuple] = []
        self.def_names: frozenset[str] = frozenset()
        self.n_def = self.def_bits = 0
        if not self.mpeg4:
            return
        c = coding(decl.name)
        self.def_names = frozenset(_field_index(decl.name, "def"))
        self.n_def, self.def_bits = len(c.def_fields), c.def_bits
        for i, f in enumerate(c.def_fields):
            fd = decl.fields.get(f.name)
            if fd is None:
                continue
            ft, default = fd.type, None
            if f.is_node:
                kind = 1 if f.multi else 0
            elif f.multi:
                kind = 2
            elif ft.kind == "string" or (ft.numeric and ft.width == 1 and not ft.multi):
                kind, default = 3, fd.default
            elif ft.numeric and ft.kind in ("float", "int") and isinstance(fd.default, np.ndarray):
                kind, default = 4, (fd.default.shape, fd.default.tolist())
            else:
                kind = 5
            self.rows.append((i, f, f.name, fd, kind, default))

    def todo(self, values: dict) -> list[tuple]:
        """``(index, coding row, value)`` of the DEF fields ``values`` sets to something
        to write (the rule of the decoder: a default is not written)."""
        out = []
        for i, f, fname, fd, kind, default in self.rows:
            v = values.get(fname, _MISSING)
            if v is _MISSING:
                continue
            if kind == 0:
                if v is None:
                    continue
            elif kind == 1:
                if len(v) == 0:
                    continue
            elif kind == 2:
                # a set MF value is written even when it is the table's default: GPAC's
                # nodes start some MF fields empty where the table has a default (Viewport.alignment)
                if not len(v) and _is_default(fd, v):
                    continue
            elif kind == 3:
                if v == default:
                    continue
            elif kind == 4 and type(v) is np.ndarray:
                # (what np.array_equal says of the two arrays, without its call overhead)
                if v.shape == default[0] and v.tolist() == default[1]:
                    continue
            elif _is_default(fd, v):
                continue
            out.append((i, f, v))
        return out


@lru_cache(maxsize=None)
def _field_index(type_name: str, mode: str) -> dict[str, int]:
    c = coding(type_name)
    rows = {"def": c.def_fields, "in": c.in_fields, "out": c.out_fields}[mode]
    return {f.name: i for i, f in enumerate(rows)}


def _where(where) -> str:
    """A node path from ``(parent where, node label, field, index)`` tuples, formatted on error."""
    if isinstance(where, str):
        return where
    parent, label, fname, index = where
    head = _where(parent) if parent is not None else ""
    here = f"{label}.{fname}" + (f"[{index}]" if index is not None else "")
    return f"{head}/{here}" if head else here


def efficient_float_bits(x: float) -> list[tuple[int, int]]:
    """The ``useEfficientCoding`` code of a float (§8.8.3.3): ``(value, bits)`` pieces.

    The code keeps 14 mantissa bits and an exponent within ±127 of the bias; the
    mantissa is rounded to them (the decoder's inverse reads it back).

    >>> efficient_float_bits(0.0), efficient_float_bits(1.0)
    ([(0, 4)], [(1, 4), (0, 3), (0, 1), (0, 0)])
    """
    word = struct.unpack(">I", struct.pack(">f", float(x)))[0]
    sign, exp, frac = word >> 31, (word >> 23) & 0xFF, word & 0x7FFFFF
    if exp == 0:
        return [(0, 4)]     # zero (and denormals, below the code's range)
    m = (frac + (1 << 8)) >> 9
    if m >> 14:             # the rounding carried into the exponent
        m, exp = 0, exp + 1
    mant_len = bit_size(m) + 1
    out = [(mant_len, 4)]
    d = exp - 127
    exp_len = bit_size(abs(d))
    out.append((exp_len, 3))
    out.append((sign, 1))
    out.append((m, mant_len - 1))
    if exp_len:
        out.append((1 if d < 0 else 0, 1))
        out.append((abs(d) - (1 << (exp_len - 1)), exp_len - 1))
    return out


class BifsEncoder(ProtoCoding, QpState):
    """Encodes the access units of one BIFS stream.

    Parameters
    ----------
    config : BifsConfig
        Node/route id bits, version.
    ids : dict
        ``id(node)`` → node id, for every node that is DEFined (named, shared, or named
        by a command or ROUTE).
    names : dict
        ``id(node)`` → DEF name written when ``use_names``.
    route_ids : dict
        ROUTE name → route id.
    use_names : bool
        Code DEF and ROUTE names (the SceneReplace's ``useNames``).
    protos : ProtoPlan, optional
        The scene's PROTO declarations (:func:`~pyafx.formats.bifs.proto_encode.plan_protos`).
    """

    def __init__(self, config: BifsConfig, ids: dict[int, int], names: dict[int, str],
                 route_ids: dict[str, int] | None = None, use_names: bool = False, name: str = "BIFS",
                 protos: ProtoPlan | None = None):
        self.cfg = config
        self.ids = ids
        self.names = names
        self.route_ids = route_ids or {}
        self.use_names = use_names
        self.name = name
        self.w = BitWriter()
        self.defined: set[int] = set()
        self.main_nodes: set[int] | None = None     # nodes of the AU outside command buffers (lazy)
        self._au: list[Command] = []
        self.in_buffer = 0
        self.qp: Node | None = None
        self.global_qp: Node | None = None
        self.qp_stack: list[Node] = []
        self.storing_coord = False
        self.coord_stored = False
        self.num_coord = 0
        self.warnings: list[str] = []
        self.max_version = 1        # the highest node table version used (BIFSConfig v2 if > 1)
        #: DEF name → node, for SFAttrRef values
        self.defs: dict[str, Node] = {}
        #: In a field replacement, a Script's url carries no field declarations (GPAC's rule)
        self.script_fields_off = False
        self.proto_plan = protos
        # the PROTOs instances may name: the scene's (INSERTPROTO adds), then each body's
        self.graphs: list[dict] = [dict((p.name, p) for p in protos.top)] if protos is not None else []
        self.cur_proto = None
        #: id(node declaration) → its _NodePlan (the declarations live as long as the scene)
        self._plans: dict[int, _NodePlan] = {}

    def error(self, where, message: str) -> EncodeError:
        return EncodeError(f"{self.name}: {_where(where)}: {message}")

    # ----------------------------------------------------------------- AUs
    def encode(self, commands: list[Command], routes: list[Route], au_name: str = "AU") -> bytes:
        """One access unit: ``commands`` as a command frame (``routes`` go with a
        ``replace_scene`` command, the scene's ROUTEs)."""
        self.w = BitWriter()
        self.qp = self.global_qp
        self.qp_stack = []
        self.main_nodes = None
        self._au = commands
        self._frame(commands, routes, au_name)
        return self.w.getvalue()

    def _frame(self, commands: list[Command], routes: list[Route], where: str) -> None:
        w = self.w
        if not commands:
            raise self.error(where, "an access unit needs at least one command")
        groups = self._groups(commands)
        for gi, (i, group) in enumerate(groups):
            c = group[0]
            if len(group) > 1:
                self._multiple_replace(group, f"{where} commands {i}–{i + len(group) - 1} (multiple replace)")
            else:
                self._command(c, routes, f"{where} command {i} ({c.kind})")
            w.bit(gi + 1 < len(groups))

    def _groups(self, commands: list[Command]) -> list[tuple[int, list[Command]]]:
        """Runs of field replacements on one node, fields in its DEF order, that are shorter as
        one multiple replacement (extended update 4: the decoder gives the same commands back)."""
        out: list[tuple[int, list[Command]]] = []
        i = 0
        while i < len(commands):
            c = commands[i]
            j = i + 1
            if c.kind == "replace_field" and c.target is not None and c.target_alias is None and \
                    c.target.type_name in gen.NODES and self._instance(c.target) is None:
                idx = _field_index(c.target.type_name, "def")
                last = idx.get(c.field, -1)
                while last >= 0 and j < len(commands):
                    d = commands[j]
                    k = idx.get(d.field, -1) if d.kind == "replace_field" and d.target is c.target \
                        and d.target_alias is None else -1
                    if k <= last:
                        break
                    last = k
                    j += 1
                if j - i > 1:
                    co = coding(c.target.type_name)
                    n = j - i
                    apart = n * (4 + self.cfg.node_id_bits + co.in_bits + 1)
                    together = 12 + self.cfg.node_id_bits + 1 + min(len(co.def_fields), n * (1 + co.def_bits) + 1) + 1
                    if together >= apart:
                        j = i + 1
            out.append((i, commands[i:j]))
            i = j
        return out

    def _multiple_replace(self, group: list[Command], where: str) -> None:
        w = self.w
        target = group[0].target
        co = coding(target.type_name)
        idx = _field_index(target.type_name, "def")
        w.write(0, 2)
        w.write(1, 2)
        w.write(4, 8)
        self._node_id(target, where)
        by_index = {idx[c.field]: c for c in group}
        use_mask = len(co.def_fields) < len(group) * (1 + co.def_bits) + 1
        w.bit(use_mask)
        for i, f in enumerate(co.def_fields):
            c = by_index.get(i)
            if use_mask:
                w.bit(c is not None)
            elif c is not None:
                w.bit(0)
                w.write(i, co.def_bits)
            if c is not None:
                self._field(target, f, c.value, (where, target.label(), f.name, None))
        if not use_mask:
            w.bit(1)

    def _command(self, c: Command, routes: list[Route], where: str) -> None:
        w = self.w
        k = c.kind
        if c.target_alias and self.graphs:
            target, fname = command_target(c, self.visible)
            if target is c.target_alias[0] and fname == c.target_alias[1]:   # an instance's own field
                c = Command(c.kind, target, fname, c.index, c.value, c.location, c.route_name)
        if k in ("insert_proto", "delete_proto"):
            self._proto_command(c, where)
            return
        if k == "replace_scene":
            w.write(3, 2)
            self._scene_replace(c.value or [], routes, where)
        elif k == "insert":
            w.write(0, 2)
            target = c.target
            cf = coding(target.type_name).child_field() if c.field == "children" else None
            if cf is not None and (isinstance(c.value, Node) or c.value is None):
                w.write(0, 2)
                self._node_id(target, where)
                self._position(c.index, False, where)
                self._node(c.value, cf.ndt, (where, target.label(), "children", c.index))
            else:
                w.write(2, 2)
                self._node_id(target, where)
                f = self._field_ref(target, c.field, "in", where)
                self._position(c.index, True, where)
                self._sf_value(target, f, c.value, (where, target.label(), c.field, c.index))
        elif k == "insert_route":
            w.write(0, 2)
            w.write(3, 2)
            self._route(c.value, where)
        elif k == "delete":
            w.write(1, 2)
            w.write(0, 2)
            self._node_id(c.target, where)
        elif k == "delete_indexed":
            w.write(1, 2)
            w.write(2, 2)
            self._node_id(c.target, where)
            self._field_ref(c.target, c.field, "in", where)
            self._position(c.index, True, where)
        elif k == "delete_route":
            w.write(1, 2)
            w.write(3, 2)
            w.write(self._route_id(c.route_name, where), self.cfg.route_id_bits)
        elif k == "replace_node":
            w.write(2, 2)
            w.write(0, 2)
            self._node_id(c.target, where)
            self._node(c.value, "SFWorldNode", (where, c.target.label(), "(node)", None))
        elif k == "replace_field":
            w.write(2, 2)
            w.write(1, 2)
            self._node_id(c.target, where)
            f = self._field_ref(c.target, c.field, "in", where)
            self.script_fields_off = f.sf == "SFScript"
            try:
                self._field(c.target, f, c.value, (where, c.target.label(), c.field, None))
            finally:
                self.script_fields_off = False
        elif k == "replace_indexed":
            w.write(2, 2)
            w.write(2, 2)
            self._node_id(c.target, where)
            f = self._field_ref(c.target, c.field, "in", where)
            self._position(c.index, True, where)
            self._sf_value(c.target, f, c.value, (where, c.target.label(), c.field, c.index))
        elif k == "replace_route":
            w.write(2, 2)
            w.write(3, 2)
            w.write(self._route_id(c.route_name, where), self.cfg.route_id_bits)
            self._route_ends(c.value, where)
        elif k == "global_qp":
            w.write(0, 2)
            w.write(1, 2)
            w.write(5, 8)
            qp = c.value
            if qp is not None and qp.type_name != "QuantizationParameter":
                raise self.error(where, f"a global quantizer must be a QuantizationParameter, not {qp.type_name}")
            self._node(qp, "SFWorldNode", (where, "GLOBALQP", "node", None))
            self.global_qp = self.qp = qp
            self.qp_stack = []
        elif k == "delete_ex":
            w.write(0, 2)
            w.write(1, 2)
            w.write(6, 8)
            self._node_id(c.target, where)
        elif k == "xreplace":
            w.write(0, 2)
            w.write(1, 2)
            w.write(xreplace_coding.XREPLACE_TYPE, 8)
            if c.target_alias is not None:
                raise self.error(where, "XREPLACE of a PROTO instance's field is not coded by pyafx")
            xreplace_coding.code(_XReplaceWriter(self, where), c)
        else:
            raise self.error(where, f"command {k!r} cannot be coded in BIFS by pyafx")

    def _scene_replace(self, roots: list[Node], routes: list[Route], where: str) -> None:
        w = self.w
        w.write(0, 6)
        w.bit(self.use_names)
        self.defined = set()
        if self.proto_plan is not None:
            self.graphs[0] = {p.name: p for p in self.proto_plan.top}
            self._proto_list(self.proto_plan.top, "scene")
        else:
            w.bit(0)                # no PROTO declarations
        if len(roots) > 1:
            raise self.error(where, f"a BIFS scene has one top node, this one has {len(roots)} roots "
                             "(pyafx's writers wrap them in a Group first)")
        self._node(roots[0] if roots else None, "SFTopNode", (None, "scene", "root", None))
        w.bit(bool(routes))
        if routes:
            self._route_list(routes, where)

    def _list_or_count(self, n: int, len_bits: int, tie_lists: bool = True) -> bool:
        """Code ``n`` entries as a list (a flag per entry) or counted (``len_bits`` for the
        count's width, then the count), whichever is shorter; writes the choice and the count.
        ``tie_lists``: a list when both cost the same (GPAC's choice, but for MF values)."""
        list_bits, count_bits = n + 1, len_bits + bit_size(n)
        listed = list_bits <= count_bits if tie_lists else list_bits < count_bits
        self.w.bit(listed)
        if not listed:
            self.w.write(bit_size(n), len_bits)
            self.w.write(n, bit_size(n))
        return listed

    def _route_list(self, routes: list[Route], where: str) -> None:
        """ROUTEs, terminated or counted (whichever is shorter)."""
        w = self.w
        n = len(routes)
        listed = self._list_or_count(n, 5)
        for i, r in enumerate(routes):
            self._route(r, f"{where} ROUTE {i}")
            if listed:
                w.bit(i + 1 < n)

    # -------------------------------------------------------------- parts
    def _node_id(self, node: Node, where) -> None:
        nid = self.ids.get(id(node))
        if nid is None:
            raise self.error(where, f"{node.label()} has no node id (a command names a node that is "
                             "not DEFined in the stream)")
        self.w.write(nid, self.cfg.node_id_bits)

    def _position(self, index: int | None, wide: bool, where) -> None:
        w = self.w
        if index == 0:
            w.write(2, 2)
        elif index is None or index < 0:
            w.write(3, 2)
        else:
            top = (1 << (16 if wide else 8)) - 1
            if index > top:
                raise self.error(where, f"position {index} does not fit the {16 if wide else 8}-bit field")
            w.write(0, 2)
            w.write(index, 16 if wide else 8)

    def _field_ref(self, node: Node, fname: str, mode: str, where):
        inst = self._instance(node)
        if inst is not None:
            return self._instance_field_ref(node, inst, fname, mode, where)
        c = coding(node.type_name)
        idx = _field_index(node.type_name, mode)
        declared = _script_rows(node) if node.type_name == "Script" else []
        if declared:        # a Script: its own rows, then the declared ones of the mode (as the decoder)
            kind = {"in": "eventIn", "out": "eventOut", "def": "field"}[mode]
            rows = list({"def": c.def_fields, "in": c.in_fields, "out": c.out_fields}[mode])
            rows += [f for f in declared if f.kind == kind]
            names = [f.name for f in rows]
            for cand in (fname, fname[4:] if fname.startswith("set_") else None,
                         fname[:-8] if fname.endswith("_changed") else None):
                if cand in names:
                    i = names.index(cand)
                    self.w.write(i, bit_size(len(rows) - 1))
                    return rows[i]
            raise self.error(where, f"{node.label()} has no {mode.upper()} field {fname!r} (Script rows: "
                             f"{', '.join(names)})")
        for cand in (fname, fname[4:] if fname.startswith("set_") else None,
                     fname[:-8] if fname.endswith("_changed") else None):
            if cand in idx:
                i = idx[cand]
                self.w.write(i, {"def": c.def_bits, "in": c.in_bits, "out": c.out_bits}[mode])
                return {"def": c.def_fields, "in": c.in_fields, "out": c.out_fields}[mode][i]
        raise self.error(where, f"{node.label()} has no {mode.upper()} field {fname!r} in its BIFS table")

    def _route_id(self, name: str | None, where) -> int:
        rid = self.route_ids.get(name) if name is not None else None
        if rid is None:
            raise self.error(where, f"ROUTE {name!r} has no route id (it is not a named ROUTE)")
        return rid

    def _route(self, r: Route, where) -> None:
        w = self.w
        rid = self.route_ids.get(r.name) if r.name is not None else None
        w.bit(rid is not None)
        if rid is not None:
            w.write(rid, self.cfg.route_id_bits)
            if self.use_names:
                self._cstring(r.name)
        self._route_ends(r, where)

    def _route_ends(self, r: Route, where) -> None:
        if not isinstance(r.from_node, Node) or not isinstance(r.to_node, Node):
            raise self.error(where, "a ROUTE end names no node")
        (a, fa), (b, fb) = route_ends(r, self.visible) if self.graphs else ((r.from_node, r.from_field),
                                                                             (r.to_node, r.to_field))
        self._node_id(a, where)
        self._field_ref(a, fa, "out", where)
        self._node_id(b, where)
        self._field_ref(b, fb, "in", where)

    def _cstring(self, s: str) -> None:
        b = s.encode("utf-8")
        if b"\0" in b:
            raise EncodeError(f"{self.name}: name {s!r} holds a NUL character")
        self.w.raw_bytes(b + b"\0")

    # --------------------------------------------------------------- nodes
    def _is_defined(self, key: int) -> bool:
        if key in self.defined:
            return True
        if not self.in_buffer:
            return False
        # Command buffers are decoded after their access unit: the AU's nodes are known there.
        if self.main_nodes is None:
            self.main_nodes = _main_nodes(self._au)
        return key in self.main_nodes and key in self.ids

    def _node(self, node: Node | None, ndt: str, where) -> None:
        w = self.w
        bits = self.cfg.node_id_bits
        if node is None:
            w.bit(1)
            w.write((1 << bits) - 1, bits)
            return
        key = id(node)
        if key in self.defined or (self.in_buffer and self._is_defined(key)):
            w.bit(1)
            w.write(self.ids[key], bits)
            if node.type_name in ("Coordinate", "Coordinate2D") and self.qp is not None:
                self._qp14_enter(True)
                self._qp14_length(len(node.get("point")))
                self._qp14_enter(False)
            return
        inst = self._instance(node)
        if inst is not None:
            w.bit(0)
            self._write_instance(node, inst, ndt, where)
            return
        plan = self._plans.get(id(node.decl))
        if plan is None:
            plan = self._plans[id(node.decl)] = _NodePlan(node.decl)
        name = plan.name
        if not plan.mpeg4:
            raise self.error(where, f"{node.label()} is not an MPEG-4 node: BIFS has no code for it")
        vc = node_prefix(ndt, name)
        if vc is None:
            raise self.error(where, f"{node.label()} is not allowed here: the field takes {ndt} nodes "
                             f"(BIFS versions 1–{LAST_VERSION} list none called {name})")
        version, code, code_bits = vc
        if version > self.max_version:
            self.max_version = version
        # one write: the 0 (not a USE), the version escapes and the code, the DEF flag (and id)
        nid = self.ids.get(key)
        if nid is None:
            w.write(code << 1, code_bits + 2)
        else:
            w.write((((code << 1) | 1) << bits) | (nid & ((1 << bits) - 1)), code_bits + 2 + bits)
            if self.use_names:
                self._cstring(self.names.get(key) or f"N{nid}")
            # a USE from inside it (a Script's field holding an ancestor) refers to it
            self.defined.add(key)
        values = node.values
        todo = plan.todo(values)
        declared = _script_rows(node) if name == "Script" else []
        if declared and not values.get("url"):
            raise self.error(where, f"{node.label()}: a Script's interface is coded in its url's script, "
                             "and its url is empty")
        if not plan.def_names.issuperset(values):
            decl = node.decl.fields
            own = {f.name for f in declared}
            for fname, v in values.items():
                if fname not in plan.def_names and fname not in own:
                    fd = decl.get(fname)
                    if fd is not None and not fd.is_event and not _is_default(fd, v):
                        raise self.error(where, f"{node.label()}.{fname} is not a BIFS field of {name}")
        reset_qp14 = not self.coord_stored
        if name in ("Coordinate", "Coordinate2D"):
            self._qp14_enter(True)
        if self.cur_proto is not None:
            self._body_fields(node, coding(name), todo, where)
        else:
            self._node_fields(node, plan, todo, where)
        if self.coord_stored and reset_qp14:
            self._qp14_reset()
        if name in ("Coordinate", "Coordinate2D"):
            self._qp14_enter(False)

    def _node_fields(self, node: Node, plan: "_NodePlan", todo: list, where) -> None:
        """A node's fields, as a mask over the DEF fields or a list of DEF indices."""
        w = self.w
        label = node.label()
        use_mask = plan.n_def < len(todo) * (1 + plan.def_bits) + 1
        w.bit(use_mask)
        field, sf_value = self._field, self._sf_value     # (an SF value skips _field's test)
        if use_mask:
            last = -1
            for i, f, v in todo:
                w.write(1, i - last)     # the mask bits of the fields before it (0), its own (1)
                (field if f.multi else sf_value)(node, f, v, (where, label, f.name, None))
                last = i
            w.write(0, plan.n_def - 1 - last)
        else:
            entry = plan.def_bits + 1
            for i, f, v in todo:
                w.write(i, entry)        # 0 (not the end), the field's index
                (field if f.multi else sf_value)(node, f, v, (where, label, f.name, None))
            w.bit(1)

    def _body_fields(self, node: Node, c, todo: list, where) -> None:
        """A PROTO body node's fields (§8.7.2): the mask runs over every field (ALL mode),
        the list names IS fields by their ALL index; each IS field names its interface row."""
        w = self.w
        proto = self.cur_proto
        key = id(node)
        values = {f.name: v for _, f, v in todo}
        def_index = {f.name: i for i, f in enumerate(c.def_fields)}
        entries = []        # (ALL index, field, interface row or None, value)
        for i, f in enumerate(c.fields):
            k = proto.is_rev.get((key, f.name))
            if k is not None:
                entries.append((i, f, k, None))
            elif f.name in values:
                entries.append((i, f, None, values[f.name]))
        pb = bit_size(len(proto.rows) - 1)
        ab = bit_size(len(c.fields) - 1)
        mask_cost = len(c.fields) + len(entries)
        list_cost = sum(2 + (ab if k is not None else c.def_bits) for _, _, k, _ in entries) + 1
        use_mask = mask_cost < list_cost
        w.bit(use_mask)
        if use_mask:
            by = {i: (k, v) for i, _, k, v in entries}
            for i, f in enumerate(c.fields):
                e = by.get(i)
                w.bit(e is not None)
                if e is None:
                    continue
                w.bit(e[0] is not None)
                if e[0] is not None:
                    w.write(e[0], pb)
                else:
                    self._field(node, f, e[1], (where, node.label(), f.name, None))
        else:
            for i, f, k, v in entries:
                w.bit(0)
                w.bit(k is not None)
                if k is not None:
                    w.write(i, ab)
                    w.write(k, pb)
                else:
                    w.write(def_index[f.name], c.def_bits)
                    self._field(node, f, v, (where, node.label(), f.name, None))
            w.bit(1)

    # -------------------------------------------------------------- fields
    def _field(self, node: Node, f, value, where) -> None:
        if not f.multi:
            self._sf_value(node, f, value, where)
            return
        w = self.w
        if self.cfg.use_predictive_mf:
            w.bit(0)
        w.bit(0)        # the MF "reserved" bit: a value follows
        if f.is_node:
            self._mf_nodes(node, f, list(value), where)
            return
        rows = _rows(f.sf, value, True)
        n = len(rows)
        if self._list_or_count(n, 5, tie_lists=False):
            for i in range(n):
                w.bit(0)
                self._values(node, f, rows[i:i + 1], where)
            w.bit(1)
            self._qp14_length(n)
        else:
            if self.qp is not None:
                self._qp14_length(n)
            self._values(node, f, rows, where)

    def _sf_value(self, node: Node, f, value, where) -> None:
        if f.is_node:
            self._node(value, f.ndt, where)
            return
        if self.qp is None and type(value) is np.ndarray and value.dtype is _F32_DTYPE and value.ndim == 1 \
                and 1 < len(value) == _FLOAT_WIDTH.get(f.sf, 0):
            # an unquantised float vector (most of a scene of small nodes): its float32 words,
            # as :meth:`_values` writes them
            self.w.write(int.from_bytes(value.astype(">f4").tobytes(), "big"), 32 * len(value))
            return
        self._values(node, f, _rows(f.sf, value, False), where)

    def _mf_nodes(self, node: Node, f, nodes: list, where) -> None:
        w = self.w
        n = len(nodes)
        entry_qp = self.qp is not None
        qp_on = False
        qp_local = 0
        listed = self._list_or_count(n, 5)
        if not listed and self.qp is not None:
            self._qp14_length(n)
        for i, child in enumerate(nodes):
            if child is None:
                raise self.error((where, node.label(), f.name, i), "NULL node in a node list")
            if listed:
                w.bit(0)
            self._node(child, f.ndt, (where[0], where[1], where[2], i) if isinstance(where, tuple) else where)
            if child.decl.name == "QuantizationParameter":
                qp_local = 2 if child.get("isLocal") else 0
                if qp_on:
                    self._qp_remove(False)
                self._qp_set(child)
                qp_on = True
            if qp_on and qp_local:
                if qp_local == 2:
                    qp_local = 1
                else:
                    self._qp_remove(entry_qp)
                    qp_local = 0
                    qp_on = False
        if listed:
            w.bit(1)
        if qp_on:
            self._qp_remove(entry_qp if listed else True)
        if listed:
            self._qp14_length(n)


    def _quant(self, f, sf: str, where):
        """How ``f`` is coded under the active QP (the decoder's rule): None (plain) or
        ``(category, nbits, lo, hi)``."""
        qp = self.qp
        if qp is None or not f.quant or sf not in _QUANT_TYPES:
            return None
        cat = f.quant
        b = f.bounds
        lo = b.lo if b is not None else -np.inf
        hi = b.hi if b is not None else np.inf
        if cat == 13:
            return (13, f.quant_bits, lo, hi)
        if cat == 14:
            nbits = math.ceil(math.log2(self.num_coord + 1)) if self.coord_stored else 0
            if not nbits:
                raise self.error(where, "index quantisation needs the coordinates first")
            return (14, nbits, lo, hi)
        if cat == 15:
            raise self.error(where, "quantisation category 15 is reserved")
        on, mn, mx, nb = QP_FIELDS[cat]
        if not qp.get(on):
            return None
        nbits = int(qp.get(nb))
        if not 0 <= nbits <= 31:
            raise self.error(where, f"QuantizationParameter.{nb} {nbits} is outside [0, 31]")
        if cat in (9, 10):
            return (cat, nbits, 0.0, 1.0)
        qmin = np.asarray(qp.get(mn), np.float64)
        qmax = np.asarray(qp.get(mx), np.float64)
        if cat not in (1, 2, 8):
            qmin, qmax = qmin.reshape(-1)[:1], qmax.reshape(-1)[:1]
        return (cat, nbits, np.maximum(lo, qmin).astype(_F32), np.minimum(hi, qmax).astype(_F32))

    # ------------------------------------------------------------- values
    def _values(self, node: Node, f, rows, where) -> None:
        """The values of ``rows`` (an array ``(n,)``/``(n, k)`` or a list) in ``f``'s SF type."""
        w = self.w
        sf = f.sf
        n = len(rows)
        if sf == "SFURL":
            for u in rows:
                ref = od_ref(u) if isinstance(u, str) else None
                if ref is not None and not ref[1]:
                    # od:N, or a bare number (BT's other spelling of an OD id, as MP4Box reads it)
                    w.bit(1)
                    od = ref[0]
                    if od >= 1 << 10:
                        raise self.error(where, f"OD id {od} does not fit 10 bits")
                    w.write(od, 10)
                else:
                    w.bit(0)
                    self._string(str(u))
            return
        if sf == "SFString":
            for s in rows:
                self._string(str(s))
            return
        if sf == "SFBool":
            w.run(np.asarray(rows, bool).astype(np.uint64), 1)
            return
        if sf == "SFTime":
            for t in np.asarray(rows, np.float64).reshape(-1).tolist():
                w.float64(t)
            return
        if sf == "SFImage":
            for img in rows:
                self._image(np.asarray(img, np.uint8), where)
            return
        if sf == "SFCommandBuffer":
            for cmds in rows:
                self._buffer(cmds or [], where)
            return
        if sf == "SFScript":
            if node.type_name != "Script":
                raise self.error(where, f"script code outside a Script node ({node.label()})")
            for i, text in enumerate(rows):
                self._script(node, str(text), (*where[:3], i) if isinstance(where, tuple) else where)
            return
        if sf == "SFAttrRef":
            for ref in rows:
                self._attr_ref(str(ref), where)
            return
        q = self._quant(f, sf, where)
        if sf == "SFInt32":
            v = np.asarray(rows, np.int64).reshape(-1)
            if q is not None:
                if q[0] not in (13, 14):
                    raise self.error(where, f"SFInt32 in quantisation category {q[0]}")
                codes = v - int(q[2])
                if n and (codes.min() < 0 or codes.max() >= 1 << q[1]):
                    bad = v[(codes < 0) | (codes >= 1 << q[1])][0]
                    raise self.error(where, f"value {bad} is outside its quantiser's range "
                                     f"[{int(q[2])}, {int(q[2]) + (1 << q[1]) - 1}] ({q[1]} bits, category {q[0]})")
                w.run(codes.astype(np.uint64), q[1])
                return
            w.run(v.astype(np.int32).view(np.uint32), 32)
            return
        k = _FLOAT_WIDTH.get(sf)
        if k is None:
            raise self.error(where, f"field type {f.type} cannot be encoded")
        a = np.asarray(rows, _F32).reshape(n, k)
        if q is not None:
            cat, nbits = q[0], q[1]
            if cat == 9:
                if sf != "SFVec3f":
                    raise self.error(where, f"normal quantisation of a {sf}")
                self._sphere(a, nbits, 2)
                return
            if cat == 10:
                if sf != "SFRotation":
                    raise self.error(where, f"rotation quantisation of a {sf}")
                self._sphere(_quaternions(a), nbits, 3)
                return
            if cat in (13, 14) or sf == "SFRotation":
                raise self.error(where, f"{sf} in quantisation category {cat}")
            lo = np.broadcast_to(q[2], (k,)) if q[2].size in (1, k) else q[2][:k]
            hi = np.broadcast_to(q[3], (k,)) if q[3].size in (1, k) else q[3][:k]
            codes, bad = quantize_linear(a, lo[:k], hi[:k], nbits)
            if bad is not None:
                raise self.error(where, f"value {a.reshape(-1)[bad]:g} is outside its quantiser's range "
                                 f"[{lo.min():g}, {hi.max():g}] ({nbits} bits, category {cat})")
            w.run(codes.reshape(-1), nbits)
            return
        if self.qp is not None and self.qp.get("useEfficientCoding"):
            for x in a.reshape(-1).tolist():
                for val, nb in efficient_float_bits(x):
                    w.write(val, nb)
            return
        w.run(a.reshape(-1).view(np.uint32), 32)

    def _script(self, node: Node, text: str, where) -> None:
        """One SFScript: the Script's field declarations (kind, type, name, default), then
        its functions (the field names are the code's first identifiers)."""
        w = self.w
        rows = [] if self.script_fields_off else _script_rows(node)
        listed = self._list_or_count(len(rows), 4)
        for pf in rows:
            if listed:
                w.bit(0)
            w.write(SCRIPT_ACCESS.index(pf.kind), 2)
            w.write(FIELD_TYPE_CODES[pf.type], 6)
            self._cstring(pf.name)
            if self.cur_proto is not None:      # in a PROTO body each row may be IS bound
                k = self.cur_proto.is_rev.get((id(node), pf.name))
                w.bit(k is not None)
                if k is not None:
                    w.write(k, bit_size(len(self.cur_proto.rows) - 1))
                    continue
            if pf.kind == "field":
                w.bit(1)        # the initial value (GPAC always codes one)
                fd = node.decl.fields[pf.name]
                v = node.values.get(pf.name, fd.default)
                self._field(node, pf, zero_value(fd.type) if v is None and not pf.is_node else v,
                            (where, node.label(), pf.name, None))
        if listed:
            w.bit(1)
        try:
            script_bits(w, text, [pf.name for pf in rows])
        except ScriptSyntaxError as e:
            raise self.error(where, str(e)) from None

    def _attr_ref(self, ref: str, where) -> None:
        """SFAttrRef (``'DEFNAME.field'``): the node's id and the field's DEF index."""
        def_name, _, fname = ref.rpartition(".")
        target = self.defs.get(def_name)
        if target is None:
            raise self.error(where, f"{ref!r} names no DEFined node")
        self._node_id(target, where)
        self._field_ref(target, fname, "def", where)

    def _sphere(self, a: np.ndarray, nbits: int, ncomp: int) -> None:
        w = self.w
        for direction, orient, codes in unit_sphere_codes(a, nbits, ncomp):
            if ncomp == 2:
                w.bit(direction < 0)
            w.write(orient, 2)
            for cval in codes:
                w.write(cval, nbits)

    def _string(self, s: str) -> None:
        b = s.encode("utf-8")
        self.w.write(bit_size(len(b)), 5)
        self.w.write(len(b), bit_size(len(b)))
        self.w.raw_bytes(b)

    def _image(self, img: np.ndarray, where) -> None:
        w = self.w
        if img.ndim != 3 or not 1 <= img.shape[2] <= 4:
            raise self.error(where, "SFImage must be an (H, W, C) array")
        h, wd, c = img.shape
        if wd >= 1 << 12 or h >= 1 << 12:
            raise self.error(where, f"SFImage {wd}×{h} does not fit the 12-bit sizes")
        w.write(wd, 12)
        w.write(h, 12)
        w.write(c - 1, 2)
        w.raw_bytes(np.ascontiguousarray(img).tobytes())

    def _buffer(self, cmds: list[Command], where) -> None:
        outer, saved_qp = self.w, (self.qp, list(self.qp_stack))
        self.w = BitWriter()
        self.in_buffer += 1
        if self.in_buffer == 1:     # (a buffer inside a node: decoded after the AU, under the global QP)
            self.qp, self.qp_stack = self.global_qp, []
        try:
            if cmds:
                self._frame(cmds, [], f"{_where(where)} (command buffer)")
            data = self.w.getvalue()
        finally:
            self.in_buffer -= 1
            self.w = outer
            self.qp, self.qp_stack = saved_qp
        self.w.write(bit_size(len(data)), 5)
        self.w.write(len(data), bit_size(len(data)))
        self.w.raw_bytes(data)


_MISSING = object()


def _script_rows(node: Node) -> list[ProtoField]:
    """A Script's declared fields as interface rows (kind, type code, name), in order."""
    rows: list[ProtoField] = []
    if node.decl.base is None:      # the registered Script type: nothing declared
        return rows
    for fd in node.decl.declared_fields():
        if fd.access not in SCRIPT_ACCESS:
            raise EncodeError(f"{node.label()}.{fd.name}: a Script field is a field, eventIn or eventOut "
                              f"in BIFS, not an {fd.access}")
        try:
            code = field_code(fd)
        except ValueError as e:
            raise EncodeError(f"{node.label()}.{fd.name}: {e}") from None
        rows.append(ProtoField(fd.access, code, fd.name))
    return rows


def _is_default(fd, v) -> bool:
    try:
        return values_equal(fd.type, v, fd.default)
    except Exception:
        return False


def _rows(sf: str, value, multi: bool):
    """A field value as rows of SF values (a list for strings, URLs, images and buffers)."""
    if sf in ("SFString", "SFURL", "SFImage", "SFScript", "SFAttrRef"):
        if multi:
            return list(value)
        return [value]
    if sf == "SFCommandBuffer":
        return [value]
    if multi:
        return np.asarray(value)
    return np.asarray(value)[None]


def _quaternions(rot: np.ndarray) -> np.ndarray:
    """Axis–angle rows → unit quaternions ``(cos a/2, axis·sin a/2)``."""
    axis = rot[:, :3].astype(np.float64)
    norm = np.linalg.norm(axis, axis=1, keepdims=True)
    axis = np.where(norm > 0, axis / np.where(norm > 0, norm, 1), np.array([0, 0, 1.0]))
    half = rot[:, 3].astype(np.float64) / 2
    return np.concatenate([np.cos(half)[:, None], axis * np.sin(half)[:, None]], axis=1)


def _main_nodes(commands: list[Command]) -> set[int]:
    """``id`` of every node the commands hold outside command buffers."""
    out: set[int] = set()
    stack: list = []
    for c in commands:
        v = c.value
        if isinstance(v, Node):
            stack.append(v)
        elif isinstance(v, list):
            stack.extend(x for x in v if isinstance(x, Node))
    while stack:
        n = stack.pop()
        if id(n) in out:
            continue
        out.add(id(n))
        for _, _, ch in n.children_nodes():
            stack.append(ch)
    return out


__all__ = ["BifsEncoder", "EncodeError", "efficient_float_bits", "node_version_code"]


class _XReplaceWriter:
    """:class:`xreplace_coding.Coder` writing, through the encoder's own field writers."""

    def __init__(self, enc: BifsEncoder, where):
        self.e, self.where = enc, where

    def flag(self, what: str, value: bool) -> bool:
        self.e.w.bit(value)
        return value

    def node(self, what: str, node) -> Node:
        self.e._node_id(node, self.where)
        return node

    def field(self, node: Node, name, mode: str, what: str):
        return self.e._field_ref(node, name, mode, self.where)

    def position(self, index, what: str) -> int:
        self.e._position(index, True, self.where)
        return index

    def value(self, node: Node, row, value, whole: bool, what: str):
        where = (self.where, node.label(), row.name, None)
        if whole:
            self.e._field(node, row, value, where)
        else:
            self.e._sf_value(node, row, value, where)
        return value

    def error(self, message: str) -> Exception:
        return self.e.error(self.where, message)
