"""The BIFS command decoder (ISO/IEC 14496-11 §8.6–8.8): access units → commands.

A BIFS access unit is a command frame: commands (insert, delete, replace, scene
replace), each followed by a continue bit. Nodes are coded against the node data
type (NDT) their field allows, fields by index in the DEF/IN/OUT modes of
:mod:`.tables`, values raw or quantised under the active QuantizationParameter.
MF arrays in vector mode decode as one run of fixed-width values
(:meth:`BitReader.run`), not a Python call per number.

Facts of the syntax were checked against GPAC's decoder (``src/bifs/``); the code is
our own. PROTO coding, Script, the predictive MF coding, 3D mesh coding, operand
replacement and the Conditional's command buffers are refused with a clear message.
"""

from __future__ import annotations

import dataclasses
import math
import struct

import numpy as np

from pyafx.base.errors import FormatError
from pyafx.scene.fields import coerce, zero_value
from pyafx.scene.node import NODE_TYPES, Node, NodeDecl, ProtoInstance, ProtoNames, ProtoStructure
from pyafx.scene import xreplace
from pyafx.scene.scene import Command, Route
from pyafx.formats.bifs import xreplace_coding
from pyafx.formats.bifs.bits import BitReader
from pyafx.formats.bifs.descriptors import BifsConfig
from pyafx.formats.bifs.node_tape import SLOW, fast_node
from pyafx.formats.bifs.protos import PROTO_ACCESS, SCRIPT_ACCESS, BifsProto, ProtoField, mode_fields
from pyafx.formats.bifs.script import script_text
from pyafx.formats.bifs.qp_state import QpState
from pyafx.formats.bifs.tables import LAST_VERSION, QP_FIELDS, bit_size, coding, ndt_bits, ndt_size, node_name

#: Deepest node nesting accepted (as the text reader's limit).
MAX_NESTING = 200

_F32 = np.float32
# SF type → numbers per value for the float kinds.
_FLOAT_WIDTH = {"SFFloat": 1, "SFVec2f": 2, "SFVec3f": 3, "SFVec4f": 4, "SFColor": 3, "SFRotation": 4}
_QUANT_TYPES = {"SFInt32", "SFFloat", "SFRotation", "SFVec2f", "SFVec3f", "SFColor"}
_UNSET = object()
#: Any node data type: an unresolved EXTERNPROTO's instances may stand anywhere.
_ANY_NDT = frozenset({"SFWorldNode", *(n for d in NODE_TYPES.values() for n in d.ndts)})


class _Owner:
    """Stands for the node a value belongs to where there is none (PROTO interface
    defaults, instance fields), for the field decoder's error messages."""

    __slots__ = ("type_name", "_label")

    def __init__(self, type_name: str, label: str):
        self.type_name, self._label = type_name, label

    def label(self) -> str:
        return self._label


def dequantize(q: np.ndarray, lo, hi, nbits: int) -> np.ndarray:
    """Linear inverse quantisation in float32: ``lo + (hi - lo)·q / (2^nbits − 1)``,
    with 0 → ``lo`` and the top code → ``hi`` exactly (14496-11 §8.8.3.4).

    ``q`` is ``(N, k)`` or ``(N,)``; ``lo``/``hi`` broadcast against it.

    Examples
    --------
    >>> dequantize(np.array([0, 1, 3], np.uint64), 0.0, 1.0, 2).tolist()
    [0.0, 0.3333333432674408, 1.0]
    """
    lo = np.asarray(lo, _F32)
    hi = np.asarray(hi, _F32)
    top = (1 << nbits) - 1
    if top == 0:
        return np.broadcast_to(lo, q.shape).astype(_F32)
    v = q.astype(_F32)
    out = lo + ((hi - lo) * v) / _F32(top)
    out = np.where(q == 0, lo, out)
    return np.where(q == top, hi, out).astype(_F32)


class BifsDecoder(QpState):
    """Decodes the access units of one BIFS stream, keeping the node and route ids
    that later commands refer to.

    Parameters
    ----------
    config : BifsConfig
    name : str
        The stream, for errors (``"scene.mp4: track 1"``).
    warnings : list of str
        Receives things decoded but dropped.
    """

    #: Decode node trees with the compiled walk of :mod:`.node_tape` where it can (False:
    #: the Python path only, the slow twin the tests compare with).
    fast_nodes = True

    def __init__(self, config: BifsConfig, name: str, warnings: list[str] | None = None):
        self.cfg = config
        self.name = name
        self.warnings = warnings if warnings is not None else []
        self.ids: dict[int, Node] = {}
        self.route_names: dict[int, str] = {}
        self.use_names = False
        self.qp: Node | None = None
        self.global_qp: Node | None = None
        self.qp_stack: list[Node] = []
        self.storing_coord = False
        self.coord_stored = False
        self.num_coord = 0
        self.depth = 0
        self.time_s = 0.0
        self.scene_routes: list[Route] = []
        self.saw_od_url = False
        self.buffers: list = []     # (node, field, bytes, bit offset) of command buffers to decode
        self.r: BitReader = BitReader(b"", name)
        # PROTOs: the scene's (by id), the graph being decoded (a PROTO body has its own),
        # the PROTO whose body is being decoded, the IS values of the instance being
        # expanded and the IS bindings it makes.
        self.protos: dict[int, BifsProto] = {}
        self.proto_graph: dict[int, BifsProto] = self.protos
        self.cur_proto: BifsProto | None = None
        self.env: dict | None = None
        self.is_map: dict | None = None
        self.instance_of: dict[int, BifsProto] = {}     # id(instance node) → its PROTO
        self.keep: list = []                           # keeps those nodes alive (ids stay unique)
        self.extern_decls: dict[str, NodeDecl] = {}
        self.graph_stack: list[dict[int, BifsProto]] = []
        self.script_fields: dict[int, list[ProtoField]] = {}   # id(Script node) → its declared fields
        self.scripts = 0
        self.scene_protos: list[BifsProto] = []
        self.tape: dict[str, np.ndarray] = {}     # node_tape's work arrays, kept between calls

    # ----------------------------------------------------------------- AUs
    def decode(self, data: bytes, time_s: float, au_name: str) -> list[Command]:
        """The commands of one access unit (a SceneReplace is ``'replace_scene'``).

        ``time_s`` is the AU's composition time (kept in :attr:`time_s`: coded SFTime
        values stay as authored, see docs/decisions.md); ``au_name`` names the AU in errors.
        """
        self.r = r = BitReader(data, au_name)
        self.time_s = time_s
        self.qp = self.global_qp
        self.qp_stack = []
        self.buffers = []
        out = self._command_frame()
        # Command buffers (Conditional.buffer) may name nodes DEFined later in the AU:
        # decode them once the AU is read, as GPAC does.
        self._decode_buffers(au_name)
        return out

    def _decode_buffers(self, au_name: str) -> None:
        while self.buffers:
            node, name, data, pos = self.buffers.pop(0)
            outer = self.r
            self.r = BitReader(data, f"{au_name}: {node.label()}.{name} (command buffer at bit {pos})")
            try:
                cmds = self._command_frame() if data else []
            finally:
                self.r = outer
            node.values[name] = cmds

    def _command_frame(self) -> list[Command]:
        """Commands, each followed by a continue bit (an AU, or a command buffer)."""
        r = self.r
        out: list[Command] = []
        while True:
            kind = r.read(2, "command code")
            got = (self._insert, self._delete, self._replace, self._scene_replace)[kind]()
            out.extend(got if isinstance(got, list) else [got])
            if not r.bit("continue flag"):
                break
        return [c for c in out if c is not None]

    def error(self, message: str, pos: int | None = None) -> FormatError:
        return self.r.error(message, pos)

    # ------------------------------------------------------------ commands
    def _node_id(self, what: str) -> Node:
        pos = self.r.pos
        nid = 1 + self.r.read(self.cfg.node_id_bits, what)
        node = self.ids.get(nid)
        if node is None:
            raise self.error(f"{what}: node id {nid - 1} is not defined (no DEF with that id)", pos)
        return node

    def _field_ref(self, node: Node, mode: str):
        proto = self.instance_of.get(id(node))
        if proto is not None:       # a PROTO instance: its interface rows in that mode
            rows = mode_fields(proto.fields, mode)
            pos = self.r.pos
            i = self.r.read(bit_size(len(rows) - 1) if rows else 0, f"{mode.upper()} field index")
            if i >= len(rows):
                raise self.error(f"{node.label()} (PROTO {proto.name}): {mode.upper()} field index {i} "
                                 f"out of range ({len(rows)} fields)", pos)
            return rows[i]
        c = coding(node.type_name)
        declared = self.script_fields.get(id(node))
        if declared:        # a Script: its own rows, then the declared ones of the mode
            rows = list({"in": c.in_fields, "out": c.out_fields, "def": c.def_fields}[mode])
            rows += [f for f in declared if f.kind in {"in": ("eventIn",), "out": ("eventOut",),
                                                        "def": ("field",)}[mode]]
            pos = self.r.pos
            i = self.r.read(bit_size(len(rows) - 1), f"{mode.upper()} field index")
            if i >= len(rows):
                raise self.error(f"{node.label()}: {mode.upper()} field index {i} out of range "
                                 f"({len(rows)} fields)", pos)
            return rows[i]
        fields, bits = {"in": (c.in_fields, c.in_bits), "out": (c.out_fields, c.out_bits),
                        "def": (c.def_fields, c.def_bits)}[mode]
        pos = self.r.pos
        i = self.r.read(bits, f"{mode.upper()} field index")
        if i >= len(fields):
            raise self.error(f"{node.label()}: {mode.upper()} field index {i} out of range "
                             f"({len(fields)} fields)", pos)
        return fields[i]

    def _position(self, wide: bool, last: str) -> int:
        """Insertion/deletion position: 0 → explicit (8 or 16 bits), 2 → first, 3 → last."""
        pos = self.r.pos
        t = self.r.read(2, "position type")
        if t == 0:
            return self.r.read(16 if wide else 8, "position")
        if t == 2:
            return 0
        if t == 3:
            return -1
        raise self.error(f"position type 1 is reserved ({last})", pos)

    def _insert(self) -> Command | None:
        r = self.r
        pos = r.pos
        t = r.read(2, "insertion type")
        if t == 0:      # node insertion into the target's children
            target = self._node_id("node insertion")
            cf = coding(target.type_name).child_field()
            if cf is None:
                raise self.error(f"node insertion into {target.label()}, which has no children field", pos)
            index = self._position(False, "node insertion")
            node = self._node(cf.ndt, f"{target.label()}.children")
            return Command("insert", target, "children", index, node)
        if t == 1:
            return self._extended(pos)
        if t == 2:      # indexed value insertion
            target = self._node_id("indexed value insertion")
            f = self._field_ref(target, "in")
            index = self._position(True, "indexed value insertion")
            self._check_mf(target, f, pos)
            value = self._sf_value(target, f)
            return Command("insert", target, f.name, index, value)
        route = self._route()
        return Command("insert_route", value=route)

    def _extended(self, pos: int):
        """Extended updates (14496-11 §8.6.17): BT's ``MULTIPLEREPLACE`` and
        ``MULTIPLEINDREPLACE`` become one command per value (as the BT reader makes them),
        ``XDELETE`` is ``'delete_ex'``, ``GLOBALQP`` ``'global_qp'``."""
        r = self.r
        t = r.read(8, "extended update type")
        if t == 3:      # several indexed values of one MF field
            target = self._node_id("multiple indexed replacement")
            f = self._field_ref(target, "in")
            self._check_mf(target, f, pos)
            len_pos = r.read(5, "position bits")
            count = r.read(r.read(5, "count bits"), "count")
            out = []
            for _ in range(count):
                index = r.read(len_pos, "position")
                out.append(Command("replace_indexed", target, f.name, index, self._sf_value(target, f)))
            return out
        if t == 4:      # several fields of one node, coded like a node's fields
            target = self._node_id("multiple replacement")
            c = coding(target.type_name)
            out = []
            if r.bit("MaskAccess"):
                for f in c.def_fields:
                    if r.bit(f"{target.label()}: mask bit of {f.name}"):
                        p = r.pos
                        out.append(Command("replace_field", target, f.name, None,
                                           self._canonical(target, f, self._field(target, f), p)))
                return out
            while not r.bit("end flag"):
                p = r.pos
                i = r.read(c.def_bits, "field index")
                if i >= len(c.def_fields):
                    raise self.error(f"{target.label()}: DEF field index {i} out of range", p)
                f = c.def_fields[i]
                out.append(Command("replace_field", target, f.name, None,
                                   self._canonical(target, f, self._field(target, f), p)))
            return out
        if t == 5:      # global QuantizationParameter: decoder state, no command of its own
            qp = self._node("SFWorldNode", "global QuantizationParameter")
            if qp is not None and qp.type_name != "QuantizationParameter":
                raise self.error(f"a global quantizer must be a QuantizationParameter, not {qp.type_name}", pos)
            self.global_qp = self.qp = qp
            self.qp_stack = []
            return Command("global_qp", value=qp)
        if t == 6:      # XDELETE: the node everywhere it is used
            return Command("delete_ex", target=self._node_id("node deletion"))
        if t == xreplace_coding.XREPLACE_TYPE:
            return self._xreplace(pos)
        if t == 0:      # PROTO insertion: more declarations in the scene's graph
            protos = self._proto_list()
            return Command("insert_proto", value=ProtoNames([p.name for p in protos], [p.structure for p in protos]))
        if t == 1:      # PROTO deletion, by id
            ids = []
            if r.bit("PROTO id list mode"):
                while r.bit("more PROTO ids"):
                    ids.append(r.read(self.cfg.proto_id_bits, "PROTO id"))
            else:
                n = r.read(r.read(5, "PROTO count bits"), "PROTO count")
                ids = [r.read(self.cfg.proto_id_bits, "PROTO id") for _ in range(n)]
            # The declarations stay known to the decoder: the command is for the player (GPAC's
            # decoder also goes on decoding later instances of a deleted PROTO).
            return Command("delete_proto", value=[str(i) for i in ids])   # by id, as MP4Box writes it
        if t == 2:      # every PROTO
            return Command("delete_proto", value=["ALL"])
        raise self.error(f"extended update type {t} is not supported by pyafx", pos)

    def _xreplace(self, pos: int) -> Command:
        """GPAC's extended replace (``XREPLACE``), read by :func:`xreplace_coding.code`."""
        c = xreplace_coding.code(_XReplaceReader(self), None)
        if c.value_from is None:
            ft = xreplace.value_type(c)
            if c.value is _UNSET:
                kid = xreplace.child(c) if c.child_field is not None else None
                c.value = (kid or c.target).decl.fields[c.child_field or c.field].default
            elif ft.kind != "node":
                c.value = coerce(ft, c.value)
        return c

    def _delete(self) -> Command | None:
        r = self.r
        pos = r.pos
        t = r.read(2, "deletion type")
        if t == 0:
            nid = 1 + r.read(self.cfg.node_id_bits, "node id")
            node = self.ids.get(nid)
            if node is None:
                raise self.error(f"node deletion: node id {nid - 1} is not defined", pos)
            return Command("delete", target=node)
        if t == 2:
            target = self._node_id("indexed value deletion")
            f = self._field_ref(target, "in")
            index = self._position(True, "indexed value deletion")
            self._check_mf(target, f, pos)
            return Command("delete_indexed", target, f.name, index)
        if t == 3:
            rid = 1 + r.read(self.cfg.route_id_bits, "route id")
            return Command("delete_route", route_name=self.route_names.get(rid, f"R{rid - 1}"))
        raise self.error("deletion type 1 is reserved", pos)

    def _replace(self) -> Command | None:
        r = self.r
        pos = r.pos
        t = r.read(2, "replacement type")
        if t == 0:
            target = self._node_id("node replacement")
            node = self._node("SFWorldNode", f"REPLACE {target.label()}")
            return Command("replace_node", target=target, value=node)
        if t == 1:
            target = self._node_id("field replacement")
            f = self._field_ref(target, "in")
            value = self._field(target, f)
            if isinstance(f, ProtoField) and id(target) in self.instance_of:
                # A PROTO instance's field: the command goes to the body field IS'd to it,
                # as the text readers take it (the instance's field kept as the alias).
                node, fname = self._through(target, f.name)
                v = coerce(f.decl.type, value) if value is not _UNSET else f.decl.default
                return Command("replace_field", node, fname, None, v, target_alias=(target, f.name))
            return Command("replace_field", target, f.name, None,
                           self._canonical(target, f, value, pos))
        if t == 2:
            target = self._node_id("indexed value replacement")
            f = self._field_ref(target, "in")
            self._check_mf(target, f, pos)
            index = self._position(True, "indexed value replacement")
            value = self._sf_value(target, f)
            return Command("replace_indexed", target, f.name, index, value)
        rid = 1 + r.read(self.cfg.route_id_bits, "route id")
        name = self.route_names.get(rid, f"R{rid - 1}")
        route = self._route_ends()
        return Command("replace_route", value=route, route_name=name)

    def _check_mf(self, node: Node, f, pos: int) -> None:
        if not f.multi:
            raise self.error(f"{node.label()}.{f.name} is single-valued: an indexed command needs "
                             "an MF field", pos)

    def _scene_replace(self) -> Command:
        r = self.r
        r.read(6, "reserved")
        self.use_names = r.bit("useNames")
        self.ids = {}
        self.route_names = {}
        self.protos = self.proto_graph = {}
        self.scene_protos = self._proto_list()
        root = self._node("SFTopNode", "scene")
        routes = []
        if r.bit("routes flag"):
            if r.bit("route list mode"):
                while True:
                    routes.append(self._route())
                    if not r.bit("more routes"):
                        break
            else:
                n = r.read(r.read(5, "route count bits"), "route count")
                for _ in range(n):
                    routes.append(self._route())
        # "Redundant routing is ignored" (VRML97 §4.10.2): a repeated ROUTE is kept once,
        # as GPAC's scene graph keeps it.
        unique, seen = [], set()
        for rt in routes:
            key = (id(rt.from_node), rt.from_field, id(rt.to_node), rt.to_field)
            if key not in seen:
                seen.add(key)
                unique.append(rt)
        if len(unique) < len(routes):
            self.warnings.append(f"{self.name}: {len(routes) - len(unique)} repeated ROUTE(s) ignored")
        self.scene_routes = unique
        return Command("replace_scene", value=[root] if root is not None else [])

    def _route(self) -> Route:
        r = self.r
        name = None
        if r.bit("route isUpdatable"):
            rid = 1 + r.read(self.cfg.route_id_bits, "route id")
            name = self._cstring("route name") if self.use_names else f"R{rid - 1}"
            self.route_names[rid] = name
        route = self._route_ends()
        route.name = name
        return route

    def _route_ends(self) -> Route:
        src = self._node_id("ROUTE source")
        fo = self._field_ref(src, "out")
        dst = self._node_id("ROUTE destination")
        fi = self._field_ref(dst, "in")
        # An end on a PROTO instance's own field goes to the body field IS'd to it, as
        # the text readers take it.
        (n1, f1), (n2, f2) = self._through(src, fo.name), self._through(dst, fi.name)
        route = Route(n1, f1, n2, f2)
        if n1 is not src:
            route.from_alias = (src, fo.name)
        if n2 is not dst:
            route.to_alias = (dst, fi.name)
        return route

    def _through(self, node: Node, fname: str) -> tuple[Node, str]:
        if node.proto is None or id(node) not in self.instance_of:
            return node, fname
        m = node.proto.is_map
        for cand in (fname, fname[4:] if fname.startswith("set_") else None,
                     fname[:-8] if fname.endswith("_changed") else None):
            if cand and m.get(cand):
                inner, f = m[cand][0]
                return self._through(inner, f) if inner is not node else (inner, f)
        return node, fname

    # ------------------------------------------------------------- PROTOs
    def _find_proto(self, pid: int) -> BifsProto | None:
        """The PROTO an instance names: the graph being decoded first, then the enclosing ones."""
        for graph in reversed(self.graph_stack):
            if pid in graph:
                return graph[pid]
        return self.protos.get(pid)

    def _proto_list(self) -> list[BifsProto]:
        """PROTO declarations (each after a flag), registered in the current graph
        (14496-11 §8.6.3: interface, EXTERNPROTO URLs or body, quantisation/animation info)."""
        r = self.r
        out: list[BifsProto] = []
        while r.bit("PROTO flag"):
            pos = r.pos
            if not self.cfg.proto_id_bits:
                raise self.error("a PROTO declaration in a stream with PROTOIDbits 0", pos)
            pid = r.read(self.cfg.proto_id_bits, "PROTO id")
            name = self._cstring("PROTO name") if self.use_names else f"Proto{len(self.proto_graph)}"
            proto = BifsProto(pid, name)
            owner = _Owner(name, f"PROTO {name}")
            outer_ids = self.ids
            self.ids = {}       # the interface and body have their own node ids
            try:
                while r.bit("more interface fields"):
                    fp = r.pos
                    access = PROTO_ACCESS[r.read(2, "event type")]
                    code = r.read(6, "field type")
                    fname = self._cstring("field name") if self.use_names else f"_field{len(proto.fields)}"
                    try:
                        pf = ProtoField(access, code, fname)
                    except ValueError as e:
                        raise self.error(f"PROTO {name}.{fname}: {e}", fp) from None
                    if not pf.is_event:
                        pf.decl = dataclasses.replace(pf.decl, default=self._proto_value(owner, pf, fp))
                    proto.fields.append(pf)
                self.proto_graph[pid] = proto     # registered before its body (GPAC does)
                if r.bit("externProto"):
                    urls = self._field(owner, ProtoField("field", 50, "url"))
                    proto.urls = [] if urls is _UNSET else list(urls)
                    proto.structure = ProtoStructure(name, proto.interface, list(proto.urls))
                else:
                    proto.data, proto.body_bit, proto.au_name = r.data, r.pos, r.name
                    proto.use_names = self.use_names
                    # the body is quantised as where it is declared (GPAC decodes it once, there)
                    proto.qp_state = (self.qp, list(self.qp_stack))
                    # decoded again for each instance; here with the defaults, for writers
                    env = {pf.name: pf.decl.default for pf in proto.fields}
                    proto.structure = ProtoStructure(name, proto.interface)
                    st = proto.structure
                    st.body, st.is_map, st.routes, st.protos = self._proto_body(proto, env, structure=True)
            finally:
                self.ids = outer_ids
            self._proto_coding_info(proto)
            out.append(proto)
        return out

    def _proto_value(self, owner, pf: ProtoField, pos: int):
        v = self._field(owner, pf)
        if v is _UNSET:
            return [] if pf.multi else None
        try:
            return coerce(pf.decl.type, v)
        except (TypeError, ValueError) as e:
            raise self.error(f"{owner.label()}.{pf.name}: {e}", pos) from None

    def _proto_coding_info(self, proto: BifsProto) -> None:
        """useQuant / useAnim: per-field quantisation and animation categories."""
        r = self.r
        use_quant, use_anim = r.bit("useQuant"), r.bit("useAnim")
        for pf in proto.fields:
            if use_quant and pf.kind in ("field", "exposedField"):
                pos = r.pos
                qtype = r.read(4, "PROTO field quantisation type")
                if qtype == 13:
                    r.read(5, "quantisation bits")
                if r.bit("hasMinMax"):
                    w = {"SFInt32": 32, "SFTime": 64}.get(pf.sf, 32)
                    r.read(w, "min")
                    r.read(w, "max")
                if qtype:
                    raise self.error(f"PROTO {proto.name}.{pf.name}: quantised PROTO fields (category "
                                     f"{qtype}) are not supported by pyafx", pos)
            if use_anim and pf.kind in ("eventIn", "exposedField"):
                if r.bit("has animation type"):
                    r.read(4, "animation type")

    def _proto_body(self, proto: BifsProto, env: dict | None, structure: bool = False):
        """Decode a PROTO body from the reader's position: sub-PROTOs, nodes, ROUTEs.
        ``env`` (interface field → value) gives the IS fields their values. Returns (nodes,
        IS bindings), and with ``structure`` also the ROUTEs and the sub-PROTOs' structures."""
        r = self.r
        saved = (self.ids, self.route_names, self.proto_graph, self.cur_proto, self.env, self.is_map,
                 self.use_names, self.qp, list(self.qp_stack))
        self.ids, self.route_names = {}, {}
        self.graph_stack.append({})
        self.proto_graph = self.graph_stack[-1]
        self.cur_proto, self.env = proto, env
        self.is_map = {} if env is not None else None
        self.use_names = proto.use_names
        outer_buffers, self.buffers = self.buffers, []
        routes: list[Route] = []
        try:
            subs = self._proto_list()
            body: list[Node] = []
            while True:
                node = self._node("SFWorldNode", f"PROTO {proto.name}")
                if node is not None:
                    body.append(node)
                if not r.bit("more body nodes"):
                    break
            if r.bit("body routes flag"):
                if r.bit("route list mode"):
                    while True:
                        routes.append(self._route())
                        if not r.bit("more routes"):
                            break
                else:
                    for _ in range(r.read(r.read(5, "route count bits"), "route count")):
                        routes.append(self._route())
            # Command buffers of the body name the body's nodes: decode them in its namespace.
            self._decode_buffers(r.name)
            is_map = self.is_map
        finally:
            self.buffers = outer_buffers
            self.graph_stack.pop()
            (self.ids, self.route_names, self.proto_graph, self.cur_proto, self.env, self.is_map,
             self.use_names, self.qp, self.qp_stack) = saved
        if structure:
            return body, is_map, routes, [p.structure for p in subs]
        return body, is_map

    def _node_is(self, node: Node, f, pos: int) -> None:
        """A body node's field IS bound to interface field ``k`` (read here)."""
        proto = self.cur_proto
        k = self.r.read(bit_size(len(proto.fields) - 1), "PROTO field index")
        if k >= len(proto.fields):
            raise self.error(f"{node.label()}.{f.name} IS field {k}: PROTO {proto.name} has "
                             f"{len(proto.fields)} fields", pos)
        pf = proto.fields[k]
        if self.is_map is not None:
            self.is_map.setdefault(pf.name, []).append((node, f.name))
        if self.env is None or f.kind in ("eventIn", "eventOut") or pf.is_event:
            return
        v = self.env.get(pf.name)
        if v is not None or f.is_node:
            self._set(node, f, v)

    def _instance(self, proto: BifsProto, nid: int, def_name: str | None, where, start: int) -> Node:
        """A PROTO instance: its field values, then the body decoded with them bound."""
        r = self.r
        owner = _Owner(proto.name, f"{_where(where)}/{proto.name}")
        values: dict = {}
        bound: list[tuple[str, str]] = []       # (enclosing PROTO field, this instance's event)
        outer = self.cur_proto

        def is_bound(pf: ProtoField, pos: int) -> None:
            k = r.read(bit_size(len(outer.fields) - 1), "PROTO field index")
            if k >= len(outer.fields):
                raise self.error(f"{owner.label()}.{pf.name} IS field {k}: PROTO {outer.name} has "
                                 f"{len(outer.fields)} fields", pos)
            opf = outer.fields[k]
            bound.append((opf.name, pf.name))       # (writers code the IS)
            if not pf.is_event and self.env is not None and self.env.get(opf.name) is not None:
                values[pf.name] = self.env[opf.name]

        if r.bit("MaskAccess"):
            for pf in (proto.fields if outer is not None else mode_fields(proto.fields, "def")):
                if r.bit("mask bit"):
                    p = r.pos
                    if outer is not None and r.bit("IS flag"):
                        is_bound(pf, p)
                    else:
                        values[pf.name] = self._proto_value(owner, pf, p)
        else:
            defs = mode_fields(proto.fields, "def")
            while not r.bit("end flag"):
                p = r.pos
                if outer is not None and r.bit("IS flag"):
                    i = r.read(bit_size(len(proto.fields) - 1), "field index")
                    if i >= len(proto.fields):
                        raise self.error(f"{owner.label()}: field index {i} out of range", p)
                    is_bound(proto.fields[i], p)
                    continue
                i = r.read(bit_size(len(defs) - 1), "field index")
                if i >= len(defs):
                    raise self.error(f"{owner.label()}: DEF field index {i} out of range ({len(defs)} fields)", p)
                values[defs[i].name] = self._proto_value(owner, defs[i], p)
        if proto.urls is not None:
            node = self._extern_instance(proto, values, def_name)
        else:
            env = {pf.name: values.get(pf.name, pf.decl.default) for pf in proto.fields}
            if self.depth >= MAX_NESTING:
                raise self.error(f"{_where(where)}: PROTO instances nested deeper than {MAX_NESTING} levels",
                                 start)
            outer_r, outer_qp = self.r, (self.qp, self.qp_stack)
            self.r = BitReader(proto.data, f"{proto.au_name}: body of PROTO {proto.name}")
            self.r.pos = proto.body_bit
            self.qp, self.qp_stack = proto.qp_state[0], list(proto.qp_state[1])
            self.depth += 1
            try:
                body, is_map = self._proto_body(proto, env)
            finally:
                self.r = outer_r
                self.qp, self.qp_stack = outer_qp
                self.depth -= 1
            if not body:
                raise self.error(f"{_where(where)}: PROTO {proto.name} has an empty body", start)
            node = body[0]
            node.proto_name = proto.name
            node.proto = ProtoInstance(proto.name, proto.interface, values, is_map)
            if def_name:
                node.def_name = def_name
        if self.is_map is not None:
            for outer_name, ev in bound:
                self.is_map.setdefault(outer_name, []).append((node, ev))
        self.instance_of[id(node)] = proto
        self.keep.append(node)
        if nid:
            self.ids[nid] = node
        return node

    def _extern_instance(self, proto: BifsProto, values: dict, def_name: str | None) -> Node:
        """An EXTERNPROTO instance, as the text readers keep one: the built-in node a
        ``urn:`` URL names, else a node of the declared interface (not drawn)."""
        for url in proto.urls:
            if url.startswith("urn:"):
                for cand in (url.rsplit(":", 1)[-1], proto.name):
                    if cand in NODE_TYPES:
                        node = Node(cand, def_name)
                        node.proto_name = proto.name    # an EXTERNPROTO's instance (writers code it so)
                        for k, v in values.items():
                            if k in node.decl.fields:
                                node.set(k, v)
                        return node
        decl = self.extern_decls.get(proto.name)
        if decl is None or decl.fields != proto.interface:
            decl = NodeDecl(proto.name, _ANY_NDT, dict(proto.interface), family="externproto")
            self.extern_decls[proto.name] = decl
            self.warnings.append(f"{self.name}: EXTERNPROTO {proto.name} ({', '.join(proto.urls) or 'no URL'}): "
                                 "its instances are kept as nodes of the declared interface, and are not drawn")
        node = Node(decl, def_name)
        for k, v in values.items():
            node.set(k, v)
        return node

    def _cstring(self, what: str) -> str:
        r = self.r
        out = bytearray()
        while True:
            b = r.read(8, what)
            if b == 0:
                break
            out.append(b)
        return out.decode("utf-8", "replace")

    # --------------------------------------------------------------- nodes
    def _node(self, ndt: str, where) -> Node | None:
        """One SFNode of data type ``ndt``; ``where`` (a string, or ``(parent node, field,
        index)`` formatted only for an error) names its place."""
        if self.fast_nodes and self.qp is None and self.cur_proto is None:
            got = fast_node(self, ndt, MAX_NESTING - self.depth)
            if got is not SLOW:
                return got
        r = self.r
        start = r.pos
        if r.bit("isReused"):
            bits = self.cfg.node_id_bits
            nid = 1 + r.read(bits, "USE node id")
            if nid == 1 << bits:
                return None         # NULL is coded as a USE of the all-ones id
            node = self.ids.get(nid)
            if node is None:
                raise self.error(f"{_where(where)}: USE of node id {nid - 1}, which no DEF has defined", start)
            if node.type_name in ("Coordinate", "Coordinate2D") and self.qp is not None:
                self._qp14_enter(True)
                self._qp14_length(len(node.get("point")))
                self._qp14_enter(False)
            return node
        version = 1
        while True:
            pos = r.pos
            code = r.read(ndt_bits(ndt, version), "node code")
            if code:
                break
            version += 1
            if version > LAST_VERSION:
                raise self.error(f"{_where(where)}: node code escapes past BIFS version {LAST_VERSION} "
                                 f"for {ndt}", start)
        if version == 2 and code == 1:
            pid = r.read(self.cfg.proto_id_bits, "PROTO id")
            proto = self._find_proto(pid)
            if proto is None:
                raise self.error(f"{_where(where)}: instance of PROTO id {pid}, which no PROTO declares", pos)
            nid = 0
            def_name = None
            if r.bit("isUpdatable"):
                if not self.cfg.node_id_bits:
                    raise self.error(f"{_where(where)}: a DEF node in a stream with nodeIDbits 0", r.pos - 1)
                nid = 1 + r.read(self.cfg.node_id_bits, "node id")
                def_name = self._cstring("DEF name") if self.use_names else f"N{nid - 1}"
            return self._instance(proto, nid, def_name, where, start)
        name = node_name(ndt, version, code)
        if name is None:
            raise self.error(f"{_where(where)}: node code {code} is out of range for {ndt} in BIFS v{version} "
                             f"({ndt_size(ndt, version)} nodes)", pos)
        if name == "IndexedFaceSet" and self.cfg.use_3d_mesh_coding:
            raise self.error(f"{_where(where)}: 3D mesh coding (BIFSConfig use3DMeshCoding) is not supported", pos)
        if name not in NODE_TYPES:
            raise self.error(f"{_where(where)}: node {name} (BIFS v{version}) is not supported by pyafx", pos)
        nid = 0
        def_name = None
        if r.bit("isUpdatable"):
            if not self.cfg.node_id_bits:
                raise self.error(f"{_where(where)}: a DEF node in a stream with nodeIDbits 0", r.pos - 1)
            nid = 1 + r.read(self.cfg.node_id_bits, "node id")
            def_name = self._cstring("DEF name") if self.use_names else f"N{nid - 1}"
        if self.depth >= MAX_NESTING:
            raise self.error(f"{_where(where)}: nodes nested deeper than {MAX_NESTING} levels", start)
        node = Node(name, def_name=def_name)
        if name == "Script":
            # A Script's interface is declared in its url (SFScript): give it its own table.
            base = node.decl
            object.__setattr__(node, "decl", NodeDecl(base.name, base.ndts, dict(base.fields),
                                                      family=base.family, base=base))
            self.script_fields[id(node)] = []
            self.keep.append(node)
            self.scripts += 1
        label = name
        if nid:
            # known from its DEF on: a Script inside may hold it in a field (USE of an
            # ancestor, as GPAC codes and decodes it: bifs counter-auto)
            self.ids[nid] = node
        reset_qp14 = not self.coord_stored
        if name in ("Coordinate", "Coordinate2D"):
            self._qp14_enter(True)
        self.depth += 1
        try:
            c = coding(name)
            in_proto = self.cur_proto is not None
            if r.bit("MaskAccess"):
                # Inside a PROTO body the mask runs over every field (ALL mode), each
                # either IS bound or coded.
                for f in (c.fields if in_proto else c.def_fields):
                    if r.bit("mask bit"):
                        if in_proto and r.bit("IS flag"):
                            self._node_is(node, f, r.pos)
                        else:
                            self._set(node, f, self._field(node, f))
            else:
                bits = c.def_bits
                while not r.bit("end flag"):
                    p = r.pos
                    if in_proto and r.bit("IS flag"):
                        i = r.read(bit_size(len(c.fields) - 1), "field index (ALL mode)")
                        if i >= len(c.fields):
                            raise self.error(f"{_where(where)}/{label}: field index {i} out of range "
                                             f"({len(c.fields)} fields)", p)
                        self._node_is(node, c.fields[i], p)
                        continue
                    i = r.read(bits, "field index")
                    if i >= len(c.def_fields):
                        raise self.error(f"{_where(where)}/{label}: DEF field index {i} out of range "
                                         f"({len(c.def_fields)} fields)", p)
                    f = c.def_fields[i]
                    self._set(node, f, self._field(node, f))
        finally:
            self.depth -= 1
        if self.coord_stored and reset_qp14:
            self._qp14_reset()
        if name in ("Coordinate", "Coordinate2D"):
            self._qp14_enter(False)
        return node

    def _set(self, node: Node, f, value) -> None:
        if value is _UNSET:
            return
        fd = node.decl.fields.get(f.name)
        if fd is None or fd.is_event:
            self.warnings.append(f"{self.name}: {node.type_name}.{f.name} is not a pyafx field; dropped")
            return
        ft = fd.type
        if isinstance(value, np.ndarray) and value.dtype == ft.dtype and (
                value.ndim == (1 if ft.width == 1 else 2) if ft.multi else value.shape == (ft.width,)):
            # Already canonical (float32 rows; an SF vector is a (k,) float32 array):
            # skip coerce's checks and copies, the per-node cost of many small nodes.
            node.values[f.name] = value
            return
        try:
            node.set(f.name, value)
        except (TypeError, ValueError) as e:
            raise self.error(f"{node.label()}.{f.name}: {e}") from None

    def _canonical(self, node: Node, f, value, pos):
        fd = node.decl.fields.get(f.name)
        if fd is None:
            raise self.error(f"{node.type_name}.{f.name} is not a pyafx field", pos)
        if value is _UNSET:
            return fd.default
        return coerce(fd.type, value)

    # -------------------------------------------------------------- fields
    def _field(self, node: Node, f):
        """One field value (SF or MF) as the canonical Python/numpy value."""
        if not f.multi:
            return self._sf_value(node, f)
        r = self.r
        if self.cfg.use_predictive_mf and r.bit("predictive MF flag"):
            raise self.error(f"{node.label()}.{f.name}: predictive MF field coding is not supported")
        if r.bit("MF reserved bit"):
            return _UNSET
        if f.is_node:
            return self._mf_nodes(node, f, r.bit("isListDescription"))
        if r.bit("isListDescription"):
            items = []
            while not r.bit("list end flag"):
                items.append(self._values(node, f, 1))
            self._qp14_length(len(items))
            if not items:
                return self._values(node, f, 0)
            return items[0] if len(items) == 1 else _concat(items)
        p = r.pos
        n = r.read(r.read(5, "MF count bits"), "MF count")
        if n > r.remaining:
            raise self.error(f"{node.label()}.{f.name}: {n} values announced, only {r.remaining} "
                             "bits left", p)
        if self.qp is not None:
            self._qp14_length(n)
        return self._values(node, f, n)

    def _sf_value(self, node: Node, f):
        if f.is_node:
            return self._node(f.ndt, (node, f.name, None))
        v = self._values(node, f, 1)
        return v[0]

    def _mf_nodes(self, node: Node, f, list_mode: bool) -> list:
        r = self.r
        out: list[Node] = []
        entry_qp = self.qp is not None
        qp_on = False
        qp_local = 0
        if list_mode:
            count = None
        else:
            count = r.read(r.read(5, "MF count bits"), "MF count")
            if self.qp is not None:
                self._qp14_length(count)
        i = 0
        while (not r.bit("list end flag")) if count is None else i < count:
            child = self._node(f.ndt, (node, f.name, i))
            if child is None:
                if count is not None:
                    raise self.error(f"{_where((node, f.name, i))}: NULL node in a node list")
            else:
                out.append(child)
                if child.type_name == "QuantizationParameter":
                    qp_local = 2 if child.get("isLocal") else 0
                    if qp_on:
                        self._qp_remove(False)
                    self._qp_set(child)
                    qp_on = True
            i += 1
            if qp_on and qp_local:
                # A local QP applies to the next node only (GPAC's reading of §8.8.3.1).
                if qp_local == 2:
                    qp_local = 1
                else:
                    self._qp_remove(entry_qp)
                    qp_local = 0
                    qp_on = False
        if qp_on:
            self._qp_remove(entry_qp if count is None else True)
        if count is None:
            self._qp14_length(i)
        return out


    def _quant(self, f, sf: str):
        """How ``f`` is coded under the active QP: None (plain) or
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
                raise self.error(f"{f.name}: index quantisation needs the coordinates first "
                                 "(coord is coded after the index field)")
            return (14, nbits, lo, hi)
        if cat == 15:
            raise self.error(f"{f.name}: quantisation category 15 is reserved")
        on, mn, mx, nb = QP_FIELDS[cat]
        if not qp.get(on):
            return None
        nbits = int(qp.get(nb))
        if not 0 <= nbits <= 31:
            raise self.error(f"QuantizationParameter.{nb} {nbits} is outside [0, 31]")
        if cat in (9, 10):
            return (cat, nbits, 0.0, 1.0)
        qmin = np.asarray(qp.get(mn), np.float64)
        qmax = np.asarray(qp.get(mx), np.float64)
        if cat not in (1, 2, 8):
            qmin, qmax = qmin.reshape(-1)[:1], qmax.reshape(-1)[:1]
        return (cat, nbits, np.maximum(lo, qmin).astype(_F32), np.minimum(hi, qmax).astype(_F32))

    # ------------------------------------------------------------- values
    def _values(self, node: Node, f, n: int):
        """``n`` values of field ``f``'s SF type: an array ``(n,)``/``(n, k)``, or a list
        for strings and URLs."""
        r = self.r
        sf = f.sf
        if sf == "SFURL":
            return [self._url() for _ in range(n)]
        if sf == "SFString":
            return [self._string() for _ in range(n)]
        if sf == "SFBool":
            return r.run(n, 1, "booleans").astype(bool)
        if sf == "SFTime":
            r.need(64 * n, f"{n} times")
            # Kept as coded: a player offsets startTime/stopTime by the AU's time
            # (GPAC does when playing), the scene description itself holds them as authored.
            return np.array([r.float64() for _ in range(n)], np.float64)
        if sf == "SFImage":
            return [self._image() for _ in range(n)]
        if sf == "SFCommandBuffer":
            if n != 1:
                raise self.error(f"{node.type_name}.{f.name}: an MF command buffer")
            pos = r.pos
            size = r.read(r.read(5, "buffer length bits"), "buffer length")
            data = r.raw_bytes(size, "command buffer")
            if self.depth == 0:     # the value of a command (REPLACE C.buffer BY ...): now
                outer = self.r
                self.r = BitReader(data, f"{outer.name}: command buffer at bit {pos}")
                try:
                    return [self._command_frame() if data else []]
                finally:
                    self.r = outer
            self.buffers.append((node, f.name, data, pos))
            return [_UNSET]
        if sf == "SFScript":
            if id(node) not in self.script_fields:
                raise self.error(f"{node.type_name}.{f.name}: script code outside a Script node")
            return [self._script(node) for _ in range(n)]
        if sf == "SFAttrRef":
            return [self._attr_ref(node, f) for _ in range(n)]
        q = self._quant(f, sf)
        if sf == "SFInt32":
            if q is not None:
                if q[0] not in (13, 14):
                    raise self.error(f"{node.type_name}.{f.name}: SFInt32 in quantisation category {q[0]}")
                return (r.run(n, q[1], "quantised integers").astype(np.int64) + int(q[2])).astype(np.int32)
            return r.run(n, 32, "integers").astype(np.uint32).view(np.int32)
        k = _FLOAT_WIDTH.get(sf)
        if k is None:
            raise self.error(f"{node.type_name}.{f.name}: field type {f.type} cannot be decoded")
        if q is not None:
            cat, nbits = q[0], q[1]
            if cat == 9:
                if sf != "SFVec3f":
                    raise self.error(f"{f.name}: normal quantisation of a {sf}")
                return np.array([self._normal(nbits) for _ in range(n)], _F32).reshape(n, 3)
            if cat == 10:
                if sf != "SFRotation":
                    raise self.error(f"{f.name}: rotation quantisation of a {sf}")
                return np.array([self._rotation(nbits) for _ in range(n)], _F32).reshape(n, 4)
            if cat in (13, 14) or sf == "SFRotation":
                raise self.error(f"{f.name}: {sf} in quantisation category {cat}")
            raw = r.run(n * k, nbits, "quantised numbers").reshape(n, k)
            lo = np.broadcast_to(q[2], (k,)) if q[2].size in (1, k) else q[2][:k]
            hi = np.broadcast_to(q[3], (k,)) if q[3].size in (1, k) else q[3][:k]
            out = dequantize(raw, lo[:k], hi[:k], nbits)
        elif self.qp is not None and self.qp.get("useEfficientCoding"):
            out = np.array([self._efficient_float() for _ in range(n * k)], _F32).reshape(n, k)
        elif n * k <= 4:
            # A few plain floats (an SF value): bit reads beat a kernel call on a small run.
            out = np.array([r.read(32, "float") for _ in range(n * k)], np.uint32).view(_F32).reshape(n, k)
        else:
            out = r.run(n * k, 32, "floats").astype(np.uint32).view(_F32).reshape(n, k)
        return out[:, 0] if k == 1 else out

    def _script(self, node: Node) -> str:
        """One SFScript: the Script's field declarations, then its functions as text."""
        r = self.r
        declared = self.script_fields[id(node)]
        known = len(declared)       # declared by an earlier value of the url
        names: list[str] = []
        if r.bit("script field list mode"):
            while not r.bit("end flag"):
                names.append(self._script_field(node, declared, known))
        else:
            for _ in range(r.read(r.read(4, "script field count bits"), "script field count")):
                names.append(self._script_field(node, declared, known))
        return script_text(r, names)

    def _script_field(self, node: Node, declared: list, known: int) -> str:
        r = self.r
        pos = r.pos
        kind = r.read(2, "script field kind")
        if kind >= len(SCRIPT_ACCESS):
            raise self.error(f"{node.label()}: script field kind {kind} is reserved", pos)
        code = r.read(6, "script field type")
        name = self._cstring("script field name")
        try:
            pf = ProtoField(SCRIPT_ACCESS[kind], code, name)
        except ValueError as e:
            raise self.error(f"{node.label()}.{name}: {e}", pos) from None
        again = next((d for d in declared[:known] if d.name == name), None)
        if again is not None and (again.kind, again.type) == (pf.kind, pf.type):
            # a later value of the url declares the interface again (GPAC's encoder codes it per value)
            pf = again
        elif name in node.decl.fields:
            raise self.error(f"{node.label()} declares a field {name!r} twice (or one of its own)", pos)
        if pf is not again:
            pf.decl = dataclasses.replace(pf.decl, ndt=None,
                                          default=None if pf.is_event else zero_value(pf.decl.type))
            node.decl.fields[name] = pf.decl
            declared.append(pf)
        if self.cur_proto is not None and r.bit("IS flag"):
            self._node_is(node, pf, pos)
        elif pf.kind == "field" and r.bit("has default"):
            self._set(node, pf, self._field(node, pf))
        return name

    def _attr_ref(self, node: Node, f):
        """SFAttrRef (Storage.storageList): a node id and a DEF field index, kept as the
        text readers keep it, ``'DEFNAME.field'``."""
        target = self._node_id(f"{node.type_name}.{f.name}")
        c = coding(target.type_name)
        pos = self.r.pos
        i = self.r.read(c.def_bits, "DEF field index")
        if i >= len(c.def_fields):
            raise self.error(f"{node.type_name}.{f.name}: DEF field index {i} of {target.label()} out of "
                             f"range ({len(c.def_fields)} fields)", pos)
        return f"{target.def_name}.{c.def_fields[i].name}"

    def _string(self) -> str:
        r = self.r
        n = r.read(r.read(5, "string length bits"), "string length")
        return _text(r.raw_bytes(n, "string"))

    def _url(self) -> str:
        r = self.r
        if r.bit("URL isOD"):
            self.saw_od_url = True
            return f"od:{r.read(10, 'OD id')}"
        return self._string()

    def _image(self) -> np.ndarray:
        r = self.r
        w = r.read(12, "SFImage width")
        h = r.read(12, "SFImage height")
        c = r.read(2, "SFImage components") + 1
        return np.frombuffer(r.raw_bytes(w * h * c, "SFImage pixels"), np.uint8).reshape(h, w, c)

    def _efficient_float(self) -> float:
        r = self.r
        mant_len = r.read(4, "mantissa length")
        if not mant_len:
            return 0.0
        exp_len = r.read(3, "exponent length")
        sign = r.read(1)
        mantissa = r.read(mant_len - 1, "mantissa")
        exp = 127
        if exp_len:
            exp_sign = r.read(1)
            e = r.read(exp_len - 1, "exponent")
            exp += (1 - 2 * exp_sign) * ((1 << (exp_len - 1)) + e)
        word = (sign << 31) | ((exp & 0xFF) << 23) | ((mantissa << 9) & 0x7FFFFF)
        return struct.unpack(">f", word.to_bytes(4, "big"))[0]

    def _unit_sphere(self, nbits: int, ncomp: int) -> list[float]:
        """A point on the unit sphere coded as a cube face and ``ncomp`` tangents (§8.8.3.6)."""
        r = self.r
        if nbits < 1:
            raise self.error(f"a {'normal' if ncomp == 2 else 'rotation'} quantised with {nbits} bits "
                             f"(the QuantizationParameter must give at least 1)", r.pos)
        direction = 1 - 2 * r.read(1, "normal direction") if ncomp == 2 else 1
        pos = r.pos
        orient = r.read(2, "orientation")
        if orient > ncomp:
            raise self.error(f"orientation {orient} out of range for {ncomp + 1} components", pos)
        half = 1 << (nbits - 1) if nbits else 0
        m = []
        for _ in range(ncomp):
            value = r.read(nbits, "quantised component") - half
            sign = 1 if value >= 0 else -1
            m.append(sign * float(dequantize(np.array([sign * value], np.uint64), 0.0, 1.0, nbits - 1)[0]))
        tang = [float(_F32(math.tan(_F32(math.pi / 4) * _F32(x)))) for x in m]
        delta = _F32(1.0)
        for t in tang:
            delta = _F32(delta + _F32(t) * _F32(t))
        delta = _F32(direction / _F32(math.sqrt(delta)))
        out = [0.0] * (ncomp + 1)
        out[orient] = float(delta)
        for i in range(ncomp):
            out[(orient + i + 1) % (ncomp + 1)] = float(_F32(tang[i]) * delta)
        return out

    def _normal(self, nbits: int) -> list[float]:
        v = np.array(self._unit_sphere(nbits, 2), _F32)
        length = _F32(math.sqrt(float(np.dot(v, v))))
        return (v / length).tolist() if length else v.tolist()

    def _rotation(self, nbits: int) -> list[float]:
        c = self._unit_sphere(nbits, 3)
        angle = float(_F32(2 * math.acos(max(-1.0, min(1.0, c[0])))))
        s = float(_F32(math.sin(angle / 2)))
        if abs(s) <= np.finfo(np.float32).eps:
            return [0.0, 0.0, 1.0, angle]
        return [float(_F32(c[1] / s)), float(_F32(c[2] / s)), float(_F32(c[3] / s)), angle]


def _where(where) -> str:
    """``Transform 'T'.children[2]`` from a ``(node, field, index)`` place (or a string)."""
    if isinstance(where, str):
        return where
    node, field, index = where
    return f"{node.label()}.{field}" + (f"[{index}]" if index is not None else "")


def _text(b: bytes) -> str:
    try:
        return b.decode("utf-8")
    except UnicodeDecodeError:
        return b.decode("latin-1")


def _concat(items: list):
    if isinstance(items[0], list):
        return [x for it in items for x in it]
    return np.concatenate(items)


__all__ = ["BifsDecoder", "dequantize", "MAX_NESTING"]


class _XReplaceReader:
    """:class:`xreplace_coding.Coder` reading, through the decoder's own field readers."""

    def __init__(self, dec: "BifsDecoder"):
        self.d = dec

    def flag(self, what: str, value: bool) -> bool:
        return self.d.r.bit(what)

    def node(self, what: str, node) -> Node:
        return self.d._node_id(what)

    def field(self, node: Node, name, mode: str, what: str):
        return self.d._field_ref(node, mode)

    def position(self, index, what: str) -> int:
        return self.d._position(True, what)

    def value(self, node: Node, row, value, whole: bool, what: str):
        return self.d._field(node, row) if whole else self.d._sf_value(node, row)

    def error(self, message: str) -> Exception:
        return self.d.error(message)
