"""BIFS v2 PROTO writing (ISO/IEC 14496-11 §8.6.3, §8.7.2): the inverse of the
decoder's PROTO reading (:mod:`pyafx.formats.bifs.decoder`, :mod:`.protos`).

A scene's PROTO and EXTERNPROTO declarations (kept as text in ``Scene.protos`` and in
``INSERTPROTO`` commands) are parsed into :class:`~pyafx.formats.vrml.ProtoStructure`
(interface, URLs or body with its IS bindings) and numbered as GPAC numbers them: the
scene's declarations and then the inserted ones from 1 in order, a body's sub-PROTOs
from 1 in their own graph. :class:`ProtoCoding` (a part of
:class:`~pyafx.formats.bifs.encoder.BifsEncoder`) writes the PROTO lists, the instances
by their PROTO id through the node tables' version-2 PROTO code, IS bindings in the
bodies, and commands and ROUTEs on an instance's own fields.

Which nodes are instances: the root of an expanded instance (``node.proto``) of a
declared PROTO, a node of an EXTERNPROTO that could not be loaded (its declared
interface) and a built-in node an EXTERNPROTO's ``urn:`` names (``node.proto_name``).

Examples
--------
>>> import pyafx
>>> s = pyafx.loads("PROTO P [ exposedField SFFloat r 1 ] { Sphere { radius IS r } } "
...                 "Group { children [ Shape { geometry P { r 2 } } ] }")
>>> plan = plan_protos(s)
>>> [(p.pid, p.name, [f.name for f in p.rows]) for p in plan.top], plan.id_bits
([(1, 'P', ['r'])], 1)
"""

from __future__ import annotations

from dataclasses import dataclass, field

from pyafx.base.errors import FormatError
from pyafx.scene.fields import values_equal, zero_value
from pyafx.scene.node import Node
from pyafx.scene.nodes import mpeg4_generated as gen
from pyafx.scene.scene import Command, Route, Scene
from pyafx.formats.bifs.protos import PROTO_ACCESS, ProtoField, field_code, mode_fields
from pyafx.formats.bifs.tables import bit_size, coding, ndt_bits


class ProtoEncodeError(FormatError):
    """A PROTO the BIFS writer cannot code: the message names the place and the reason."""


@dataclass
class EncProto:
    """A declaration as coded: its id, interface rows, sub-PROTOs and body ids."""

    pid: int
    st: object                      # ProtoStructure
    rows: list[ProtoField]
    subs: list["EncProto"] = field(default_factory=list)
    ids: dict[int, int] = field(default_factory=dict)       # id(body node) → node id
    names: dict[int, str] = field(default_factory=dict)
    is_rev: dict[tuple[int, str], int] = field(default_factory=dict)   # (id(node), field) → row
    routes: list[Route] = field(default_factory=list)
    route_ids: dict[str, int] = field(default_factory=dict)      # the body's named ROUTEs
    visible: dict[str, "EncProto"] = field(default_factory=dict)     # names instances may use

    @property
    def name(self) -> str:
        return self.st.name

    @property
    def extern(self) -> bool:
        return self.st.urls is not None


@dataclass
class ProtoPlan:
    top: list[EncProto] = field(default_factory=list)
    inserts: dict[int, list[EncProto]] = field(default_factory=dict)   # id(INSERTPROTO command) → PROTOs
    id_bits: int = 0
    node_bits: int = 0          # what the bodies' node ids need
    route_bits: int = 0         # ... and their ROUTE ids
    names: dict[str, EncProto] = field(default_factory=dict)   # every top-level PROTO by name


def _rows(st, where: str) -> list[ProtoField]:
    rows = []
    for name, fd in st.interface.items():
        try:
            rows.append(ProtoField(fd.access, field_code(fd), name, fd.default))
        except ValueError as e:
            raise ProtoEncodeError(f"{where}: PROTO {st.name}.{name}: {e}") from None
    return rows


def instance_values(node: Node, visible: dict[str, EncProto]) -> tuple[EncProto, dict] | None:
    """``(PROTO, field values)`` when ``node`` is coded as an instance of a visible PROTO."""
    if node.proto is not None:
        p = visible.get(node.proto.name)
        if p is not None:
            return p, node.proto.values
    if node.decl.family == "externproto":
        p = visible.get(node.decl.name)
        if p is not None:
            return p, node.values
    if node.proto_name is not None and node.proto is None:
        p = visible.get(node.proto_name)
        if p is not None and p.extern:
            return p, node.values
    return None


def coded_children(node: Node, visible: dict[str, EncProto]) -> list[Node]:
    """The nodes coded inside ``node``: an instance's field values, else its children."""
    inst = instance_values(node, visible)
    if inst is None:
        return [c for _, _, c in node.children_nodes()]
    out: list[Node] = []
    for v in inst[1].values():
        if isinstance(v, Node):
            out.append(v)
        elif isinstance(v, list):
            out.extend(x for x in v if isinstance(x, Node))
    return out


def route_ends(r: Route, visible: dict[str, EncProto]) -> tuple[tuple[Node, str], tuple[Node, str]]:
    """A ROUTE's ends as coded: an instance's own field where the ROUTE named one (also where
    the reader took it to the root's own field IS'd to it, the root being the instance)."""
    return (_end(r.from_node, r.from_field, r.from_alias, visible),
            _end(r.to_node, r.to_field, r.to_alias, visible))


def _end(node: Node, fname: str, alias, visible) -> tuple[Node, str]:
    if alias and instance_values(alias[0], visible):
        return alias
    inst = instance_values(node, visible) if isinstance(node, Node) else None
    if inst is not None and node.proto is not None and all(f.name != fname for f in inst[0].rows):
        for pname, binds in node.proto.is_map.items():
            if any(n is node and f == fname for n, f in binds):
                return node, pname
    return node, fname


def command_target(c: Command, visible: dict[str, EncProto]) -> tuple[Node | None, str | None]:
    """A command's target as coded: the instance and its field where the command named one."""
    if c.target_alias and instance_values(c.target_alias[0], visible):
        return c.target_alias
    return c.target, c.field


def _field_name(node: Node, fname: str, visible) -> str:
    """``set_x`` / ``x_changed`` → ``x`` where the node's table has ``x`` (IS binds the field)."""
    if instance_values(node, visible) is not None or node.type_name not in gen.NODES:
        return fname
    names = {f.name for f in coding(node.type_name).fields}
    for cand in (fname, fname[4:] if fname.startswith("set_") else None,
                 fname[:-8] if fname.endswith("_changed") else None):
        if cand in names:
            return cand
    return fname


def _body(p: EncProto, outer: dict[str, EncProto], where: str) -> int:
    """Number the body's sub-PROTOs and nodes; returns the largest node id (−1: none)."""
    st = p.st
    p.visible = dict(outer)
    top = -1
    for i, sub in enumerate(st.protos):
        sp = EncProto(i + 1, sub, _rows(sub, where))
        p.subs.append(sp)
        p.visible[sub.name] = sp
    for sp in p.subs:
        if not sp.extern:
            top = max(top, _body(sp, p.visible, f"{where}/PROTO {sp.name}"))
    if st.urls is not None:
        return top
    if not st.body:
        raise ProtoEncodeError(f"{where}: PROTO {st.name} has an empty body")
    seen: set[int] = set()
    order: list[Node] = []
    need: set[int] = set()
    stack = list(reversed(st.body))
    while stack:
        n = stack.pop()
        if id(n) in seen:
            need.add(id(n))
            continue
        seen.add(id(n))
        order.append(n)
        if n.def_name:
            need.add(id(n))
        stack.extend(reversed(coded_children(n, p.visible)))
    for r in st.routes:
        (a, fa), (b, fb) = route_ends(r, p.visible)
        for end in (a, b):
            if id(end) not in seen:
                raise ProtoEncodeError(f"{where}: PROTO {st.name}: a ROUTE of its body ends at "
                                       f"{end.label()}, which is not a node of the body")
            need.add(id(end))
        p.routes.append(Route(a, fa, b, fb, name=r.name))
        if r.name and r.name not in p.route_ids:
            p.route_ids[r.name] = len(p.route_ids)
    for i, n in enumerate(x for x in order if id(x) in need):
        p.ids[id(n)] = i
        if n.def_name:
            p.names[id(n)] = n.def_name
        top = max(top, i)
    index = {r.name: k for k, r in enumerate(p.rows)}
    for pname, binds in st.is_map.items():
        k = index.get(pname)
        if k is None:
            continue
        for node, fname in binds:
            p.is_rev[(id(node), _field_name(node, fname, p.visible))] = k
    return top


def plan_protos(scene: Scene) -> ProtoPlan | None:
    """The scene's PROTO declarations as coded (None: the scene has none)."""
    from pyafx.formats.vrml import proto_structures

    inserts = [c for b in sorted(scene.commands, key=lambda b: b.time_ms) for c in b.commands
               if c.kind == "insert_proto"]
    if not scene.protos and not scene.proto_structures and not inserts:
        return None
    if scene.is_x3d:
        # X3D bodies may hold X3D-only nodes: the MPEG-4 conversion rewrites them in the
        # instances' expansions, which are written instead (as before PROTOs were coded)
        return None
    where = str(scene.path.name) if scene.path is not None else "scene"
    texts = [c.value for c in inserts if isinstance(c.value, str)]
    for c in inserts:
        if not isinstance(c.value, str) and getattr(c.value, "structures", None) is None:
            raise ProtoEncodeError(f"{where}: INSERTPROTO {', '.join(map(str, c.value or []))}: its "
                                   "declarations are not known (only their names), so they cannot be coded")
    if scene.protos or texts:
        # (the BT reader also lists an INSERTPROTO's declarations among the scene's)
        top_texts = [t for t in scene.protos if not any(t in x for x in texts)]
        try:
            parsed = iter(proto_structures(["\n".join(top_texts)] + texts,
                                           str(scene.path) if scene.path is not None else None,
                                           allow_outside=True))
        except FormatError as e:
            raise ProtoEncodeError(f"{where}: the PROTO declarations cannot be read back for coding: "
                                   f"{e.message}") from None
        chunks = [next(parsed)]
        chunks += [next(parsed) if isinstance(c.value, str) else list(c.value.structures) for c in inserts]
    else:       # decoded from a binary scene
        chunks = [list(scene.proto_structures)] + [list(c.value.structures) for c in inserts]
    plan = ProtoPlan()
    pid = 0
    top_node = -1
    for ci, chunk in enumerate(chunks):
        group: list[EncProto] = []
        for st in chunk:
            pid += 1
            p = EncProto(pid, st, _rows(st, where))
            group.append(p)
            plan.names[st.name] = p
        for p in group:
            top_node = max(top_node, _body(p, plan.names, f"{where}: PROTO {p.name}"))
        if ci == 0:
            plan.top = group
        else:
            plan.inserts[id(inserts[ci - 1])] = group
    # DELETEPROTO by number: the ids must fit too
    nums = [int(v) for b in scene.commands for c in b.commands if c.kind == "delete_proto"
            for v in (c.value or []) if str(v).isdigit()]
    biggest = max([pid] + nums + [0])
    sub_ids = _sub_ids(plan.top + [p for g in plan.inserts.values() for p in g])
    plan.id_bits = max(bit_size(biggest), bit_size(sub_ids), 1)
    plan.node_bits = bit_size(top_node + 1) if top_node >= 0 else 0
    plan.route_bits = bit_size(max([len(p.route_ids) - 1 for p in _all(plan)] + [0]))
    return plan


def _all(plan: ProtoPlan) -> list[EncProto]:
    out, stack = [], plan.top + [p for g in plan.inserts.values() for p in g]
    while stack:
        p = stack.pop()
        out.append(p)
        stack.extend(p.subs)
    return out


def _sub_ids(protos: list[EncProto]) -> int:
    return max([len(p.subs) for p in protos] + [_sub_ids(p.subs) for p in protos if p.subs] + [0])


class ProtoCoding:
    """The PROTO part of the BIFS encoder (attributes set up by its ``__init__``:
    ``proto_plan``, ``graphs`` (visible PROTOs, innermost last), ``cur_proto``)."""

    # ------------------------------------------------------------ queries
    @property
    def visible(self) -> dict[str, EncProto]:
        return self.graphs[-1] if self.graphs else {}

    def _instance(self, node: Node):
        return instance_values(node, self.visible) if self.graphs else None

    # ------------------------------------------------------ declarations
    def _proto_list(self, protos: list[EncProto], where: str) -> None:
        """PROTO declarations, each after a 1 flag, the list closed by a 0 (§8.6.3)."""
        w = self.w
        for p in protos:
            w.bit(1)
            w.write(p.pid, self.cfg.proto_id_bits)
            if self.use_names:
                self._cstring(p.name)
            here = f"{where}/PROTO {p.name}"
            owner = Node("WorldInfo")      # (a stand-in owner: values name their place by ``where``)
            for f in p.rows:
                w.bit(1)
                w.write(PROTO_ACCESS.index(f.kind), 2)
                w.write(field_code(f.decl), 6)
                if self.use_names:
                    self._cstring(f.name)
                if not f.is_event:
                    self._proto_value(owner, f, f.decl.default, (here, "interface", f.name, None))
            w.bit(0)
            w.bit(p.extern)
            if p.extern:
                self._field(owner, ProtoField("field", 50, "url"), list(p.st.urls), (here, "EXTERNPROTO", "url", None))
            else:
                self._proto_body(p, here)
            w.bit(0)        # useQuant
            w.bit(0)        # useAnim
        w.bit(0)

    def _proto_value(self, owner: Node, f: ProtoField, value, where) -> None:
        """An interface row's default (an EXTERNPROTO's rows may have none: the type's zero)."""
        if value is None and not f.is_node:
            value = zero_value(f.decl.type)
        self._field(owner, f, value, where)

    def _proto_body(self, p: EncProto, where: str) -> None:
        """A body: sub-PROTOs, nodes (IS bindings coded), ROUTEs; in its own id space."""
        w = self.w
        saved = (self.ids, self.names, self.defined, self.cur_proto, self.qp, list(self.qp_stack),
                 self.route_ids, self.main_nodes)
        self.ids, self.names, self.defined = p.ids, p.names, set()
        self.route_ids = p.route_ids
        # a command buffer of the body is decoded after the body, in its id space: it may
        # name any body node
        self.main_nodes = set(p.ids)
        self.graphs.append(p.visible)
        try:
            self._proto_list(p.subs, where)
            self.cur_proto = p
            body = p.st.body
            for i, n in enumerate(body):
                self._node(n, "SFWorldNode", (where, "body", "node", i))
                w.bit(i + 1 < len(body))
            routes = p.routes
            w.bit(bool(routes))
            if routes:
                self._route_list(routes, where)
        finally:
            self.graphs.pop()
            (self.ids, self.names, self.defined, self.cur_proto, self.qp, self.qp_stack,
             self.route_ids, self.main_nodes) = saved

    # ---------------------------------------------------------- instances
    def _write_instance(self, node: Node, inst: tuple[EncProto, dict], ndt: str, where) -> None:
        """An instance: the PROTO code (version 2, code 1), its id, DEF, field values and
        (inside a body) IS bindings, as the decoder's ``_instance`` reads them."""
        w = self.w
        p, values = inst
        key = id(node)
        if ndt_bits(ndt, 2) < 1:
            raise self.error(where, f"{node.label()}: {ndt} has no PROTO code")
        w.write(0, ndt_bits(ndt, 1))
        w.write(1, ndt_bits(ndt, 2))
        self.max_version = max(self.max_version, 2)
        w.write(p.pid, self.cfg.proto_id_bits)
        nid = self.ids.get(key)
        w.bit(nid is not None)
        if nid is not None:
            w.write(nid, self.cfg.node_id_bits)
            if self.use_names:
                self._cstring(self.names.get(key) or f"N{nid}")
        outer = self.cur_proto
        rows = p.rows
        defs = mode_fields(rows, "def")
        def_index = {f.name: i for i, f in enumerate(defs)}
        label = f"{node.label()} ({p.name})" if node.proto is None else p.name + (
            f" '{node.def_name}'" if node.def_name else "")
        entries = []        # (row index, row, IS row of the enclosing PROTO or None, value)
        for i, f in enumerate(rows):
            k = outer.is_rev.get((key, f.name)) if outer is not None else None
            if k is not None:
                entries.append((i, f, k, None))
                continue
            if f.is_event or f.name not in values:
                continue
            v = values[f.name]
            if _same(f, v, f.decl.default):
                continue
            entries.append((i, f, None, v))
        for fname in values:
            if fname not in {f.name for f in rows}:
                raise self.error(where, f"{label}: {fname!r} is not a field of PROTO {p.name}")
        ob = bit_size(len(outer.rows) - 1) if outer is not None else 0
        if outer is None:
            mask_cost = len(defs)
            list_cost = sum(1 + bit_size(len(defs) - 1) for _ in entries) + 1
        else:
            mask_cost = len(rows) + len(entries)
            list_cost = sum(2 + (bit_size(len(rows) - 1) if k is not None else bit_size(len(defs) - 1))
                            for _, _, k, _ in entries) + 1
        use_mask = mask_cost < list_cost
        w.bit(use_mask)
        if use_mask:
            by_row = {i: (k, v) for i, _, k, v in entries}
            for i, f in enumerate(rows if outer is not None else defs):
                j = i if outer is not None else rows.index(f)
                e = by_row.get(j)
                w.bit(e is not None)
                if e is None:
                    continue
                if outer is not None:
                    w.bit(e[0] is not None)
                if e[0] is not None:
                    w.write(e[0], ob)
                else:
                    self._field(node, f, e[1], (where, label, f.name, None))
        else:
            for i, f, k, v in entries:
                w.bit(0)
                if outer is not None:
                    w.bit(k is not None)
                if k is not None:
                    w.write(i, bit_size(len(rows) - 1))
                    w.write(k, ob)
                else:
                    w.write(def_index[f.name], bit_size(len(defs) - 1))
                    self._field(node, f, v, (where, label, f.name, None))
            w.bit(1)
        if nid is not None:
            self.defined.add(key)

    def _instance_field_ref(self, node: Node, inst, fname: str, mode: str, where) -> ProtoField:
        """An instance's own field in a command or ROUTE: its row in the mode's rows."""
        p = inst[0]
        rows = mode_fields(p.rows, mode)
        for cand in (fname, fname[4:] if fname.startswith("set_") else None,
                     fname[:-8] if fname.endswith("_changed") else None):
            for i, f in enumerate(rows):
                if f.name == cand:
                    self.w.write(i, bit_size(len(rows) - 1))
                    return f
        raise self.error(where, f"{node.label()} (PROTO {p.name}) has no {mode.upper()} field {fname!r}")

    # ----------------------------------------------------------- commands
    def _proto_command(self, c: Command, where: str) -> None:
        w = self.w
        if c.kind == "insert_proto":
            protos = self.proto_plan.inserts.get(id(c)) if self.proto_plan is not None else None
            if protos is None:
                raise self.error(where, "INSERTPROTO: its declarations were not planned")
            w.write(0, 2)
            w.write(1, 2)
            w.write(0, 8)
            for p in protos:
                self.graphs[0][p.name] = p
            self._proto_list(protos, f"{where} INSERTPROTO")
            return
        # DELETEPROTO
        w.write(0, 2)
        w.write(1, 2)
        vals = [str(v) for v in (c.value or [])]
        if vals == ["ALL"]:
            w.write(2, 8)
            return
        w.write(1, 8)
        ids = []
        for v in vals:
            if v.isdigit():
                ids.append(int(v))
            elif self.graphs and v in self.graphs[0]:
                ids.append(self.graphs[0][v].pid)
            else:
                raise self.error(where, f"DELETEPROTO {v}: no PROTO of that name or id")
        bits = self.cfg.proto_id_bits
        for i in ids:
            if i >= 1 << bits:
                raise self.error(where, f"DELETEPROTO {i}: the id does not fit PROTOIDbits {bits}")
        n = len(ids)
        listed = 2 + n * (1 + bits) <= 1 + 5 + bit_size(n) + n * bits
        w.bit(listed)
        if listed:
            for i in ids:
                w.bit(1)
                w.write(i, bits)
            w.bit(0)
        else:
            w.write(bit_size(n), 5)
            w.write(n, bit_size(n))
            for i in ids:
                w.write(i, bits)


def _same(f: ProtoField, v, default) -> bool:
    """Is ``v`` the row's default (then it is left out: the decoder gives the default)?"""
    if f.is_node:
        return v is None if not f.multi else not v
    if default is None:
        return False
    try:
        return values_equal(f.decl.type, v, default)
    except (TypeError, ValueError):
        return False


__all__ = ["ProtoCoding", "ProtoPlan", "EncProto", "ProtoEncodeError", "plan_protos", "instance_values",
           "coded_children", "route_ends", "command_target"]
