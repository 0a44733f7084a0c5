"""Writer for MPEG-4 BT, VRML97 and X3D classic text.

Floats are written with the fewest digits that read back to the identical
float32 (or float64 for SFTime), so ``loads(dumps(scene)) == scene`` holds
exactly. Shared nodes are written once with ``DEF`` and then ``USE``d; shared
nodes without a name get one (``N0``, ``N1``, …).
"""

from __future__ import annotations

import re
import warnings

import numpy as np

from pyafx.base.errors import FormatError
from pyafx.scene.fields import ACCESS_X3D, FieldType, format_floats, quote_string, values_equal
from pyafx.scene import xreplace
from pyafx.scene.node import FieldDecl, Node, walk
from pyafx.scene.scene import Command, Descriptor, Route, Scene

_ROW_WRAP = 8       # tuples per line in long MF lists
_INT_WRAP = 24      # integers per line

from pyafx.formats.mpeg4_export import DEFAULT_IOD, ROOTS_DEF, prepare  # noqa: E402  (DEFAULT_IOD re-exported)


class Writer:
    """Serialise a :class:`Scene` in one dialect (``'bt' 'wrl' 'x3dv'``)."""

    def __init__(self, format: str, indent: str = "  ", *, lossy: bool = False):
        self.lossy = lossy
        if format not in ("bt", "wrl", "x3dv"):
            raise ValueError(f"unknown text format {format!r} (bt, wrl, x3dv)")
        self.format = format
        self.indent = indent
        self.out: list[str] = []
        self.written: set[int] = set()
        self.names: dict[int, str] = {}

    # ------------------------------------------------------------------ api
    def dumps(self, scene: Scene) -> str:
        if self.format == "bt":
            # MPEG-4 form: one top node, X3D-only parts converted, tracks as nodes (MP4Box accepts it)
            scene, notes = prepare(scene, lossy=self.lossy)
            for note in notes:
                warnings.warn(note, stacklevel=3)
        # PROTO instances are written as instances of the declarations written with them
        self.instance_types = {m.group(1) for t in scene.protos
                               if (m := re.match(r"\s*(?:EXTERN)?PROTO\s+([^\s\[]+)", t))}
        self._assign_names(scene)
        o = self.out
        if self.format == "wrl":
            o.append("#VRML V2.0 utf8\n\n")
            # X3D statements a VRML97 file held (as Titania writes them): given back
            o.extend(f"META {quote_string(k)} {quote_string(v)}\n" for k, v in scene.metas)
            o.extend(f"UNIT {c} {n} {f}\n" for c, n, f in scene.units)
            if scene.metas or scene.units:
                o.append("\n")
        elif self.format == "x3dv":
            o.append(f"#X3D V{scene.x3d_version or '3.0'} utf8\n")
            o.append(f"PROFILE {scene.profile or 'Interchange'}\n")
            for name, level in scene.components:
                o.append(f"COMPONENT {name}:{level}\n")
            o.extend(f"UNIT {c} {n} {f}\n" for c, n, f in scene.units)
            for k, v in scene.metas:
                o.append(f"META {quote_string(k)} {quote_string(v)}\n")
            o.append("\n")
        else:
            self._descriptor(scene.iod or DEFAULT_IOD, 0)
            o.append("\n\n")
        for text in scene.protos:
            # GPAC's BT reads an MFNode value inside a PROTO body only in brackets; BT's own
            # spellings (true, ""url"") become VRML's in a .wrl / .x3dv
            if self.format == "bt":
                text = bracket_mfnodes(text)
            elif scene.format == "bt":
                text = vrml_spellings(text)
            o.append(text + "\n\n")
        for root in scene.roots:
            self._node(root, 0)
            o.append("\n")
        for text in scene.import_export:
            o.append(text + "\n")
        # A scene made by its first command (``RAP AT 0 { REPLACE SCENE BY ... ROUTE ... }``, GPAC's
        # bifs-all.bt): its ROUTEs are written after that command, where the reader took them
        bare = not scene.roots or (len(scene.roots) == 1 and scene.roots[0].def_name == ROOTS_DEF
                                   and not scene.roots[0].get("children"))   # (prepare's empty top node)
        in_replace = self.format == "bt" and bare and bool(scene.commands) and \
            bool(scene.commands[0].commands) and scene.commands[0].commands[0].kind == "replace_scene"
        if not in_replace:
            self._routes(scene.routes, "")
        for r in scene.kept_routes:   # read liberally: given back as the file wrote them
            ends = [n if isinstance(n, str) else self._name(n) for n in (r.from_node, r.to_node)]
            o.append(f"ROUTE {ends[0]}.{r.from_field} TO {ends[1]}.{r.to_field}\n")
        if scene.weight_tracks:
            warnings.warn(f"{len(scene.weight_tracks)} weight track(s) (keyframed, e.g. from glTF) cannot "
                          f"be expressed in {self.format.upper()} and were not written; glTF keeps them",
                          stacklevel=3)
        if scene.commands:
            if self.format == "bt":
                for block in scene.commands:
                    rap = "RAP " if block.rap else ""
                    sid = f" IN {block.stream_id}" if block.stream_id is not None else ""
                    o.append(f"\n{rap}AT {_fmt_time(block.time_ms)}{sid} {{\n")
                    for c in block.commands:
                        self._command(c, 1)
                        if in_replace and c is scene.commands[0].commands[0]:
                            o.append("\n")
                            self._routes(scene.routes, self.indent)
                    o.append("}\n")
            else:
                n = sum(len(b.commands) for b in scene.commands)
                warnings.warn(f"{n} timed BIFS command(s) cannot be expressed in "
                              f"{self.format.upper()} and were not written", stacklevel=3)
        return "".join(o)

    def _routes(self, routes: list, pad: str) -> None:
        for r in routes:
            self.out.append(pad)
            if r.name and self.format == "bt":
                self.out.append(f"DEF {r.name} ")
            (fn, ff), (tn, tf) = self._route_ends(r)
            self.out.append(f"ROUTE {self._name(fn)}.{ff} TO {self._name(tn)}.{tf}\n")

    def _as_instance(self, node: Node | None) -> bool:
        """Is ``node`` the root of a PROTO instance written as ``Name { ... }``?"""
        return node is not None and node.proto is not None and node.proto.name in self.instance_types

    def _route_ends(self, r) -> tuple[tuple[Node, str], tuple[Node, str]]:
        """The ends of a ROUTE as written: a PROTO instance's own field where the file had one."""
        a = r.from_alias if r.from_alias and self._as_instance(r.from_alias[0]) else (r.from_node, r.from_field)
        b = r.to_alias if r.to_alias and self._as_instance(r.to_alias[0]) else (r.to_node, r.to_field)
        return a, b

    def _written_children(self, node: Node):
        """The nodes written inside ``node``: an instance's field values, else its children."""
        if self._as_instance(node):
            for v in node.proto.values.values():
                if isinstance(v, Node):
                    yield v
                elif isinstance(v, list):
                    yield from (x for x in v if isinstance(x, Node))
            return
        yield from (c for _, _, c in node.children_nodes())

    # -------------------------------------------------------------- naming
    def _assign_names(self, scene: Scene) -> None:
        """Name every node that is referenced twice, or by a ROUTE/command."""
        counts: dict[int, int] = {}
        nodes: dict[int, Node] = {}
        buffered: list[Command] = []
        stack = list(scene.roots) + [n for b in scene.commands for c in b.commands for n in _value_nodes(c)]
        while stack:
            n = stack.pop()
            if n is None:
                continue
            counts[id(n)] = counts.get(id(n), 0) + 1
            nodes[id(n)] = n
            if counts[id(n)] == 1:
                stack.extend(self._written_children(n))
                if self._as_instance(n):
                    continue
                for buf in _command_buffers(n):   # Conditional: its commands name nodes
                    buffered.extend(buf)
                    stack.extend(n for c in buf for n in _value_nodes(c))
        need = {i for i, c in counts.items() if c > 1}
        need |= {id(end[0]) for r in scene.routes for end in self._route_ends(r)}
        need |= {id(n) for r in scene.kept_routes for n in (r.from_node, r.to_node) if not isinstance(n, str)}
        need |= {id(c.target) for b in scene.commands for c in b.commands if c.target is not None}
        need |= {id(c.target) for c in buffered if c.target is not None}
        need |= {id(c.target_alias[0]) for b in scene.commands for c in b.commands if c.target_alias}
        need |= {id(c.target_alias[0]) for c in buffered if c.target_alias}
        need |= {id(ref[0]) for c in [*buffered, *(c for b in scene.commands for c in b.commands)]
                 for ref in (c.index_from, c.value_from) if ref is not None}     # XREPLACE's other nodes
        need |= {id(end[0]) for c in [*buffered, *(c for b in scene.commands for c in b.commands)]
                 if isinstance(c.value, Route) for end in self._route_ends(c.value)}
        used = {n.def_name for n in nodes.values() if n.def_name}
        taken: set[str] = set()
        k = 0
        for i, n in nodes.items():
            if n.def_name:
                # Two nodes with one name (a PROTO body's DEF expanded beside an outer DEF):
                # the later gets a fresh name, so every USE still means its own node.
                name = n.def_name
                j = 1
                while name in taken:
                    name = f"{n.def_name}_{j}"
                    j += 1
                taken.add(name)
                used.add(name)
                self.names[i] = name
            elif i in need:
                while f"N{k}" in used:
                    k += 1
                self.names[i] = f"N{k}"
                used.add(f"N{k}")

    def _name(self, node: Node) -> str:
        return self.names.get(id(node)) or node.def_name or "UNNAMED"

    # ---------------------------------------------------------------- nodes
    def _node(self, node: Node | None, level: int) -> None:
        o = self.out
        if node is None:
            o.append("NULL")
            return
        name = self.names.get(id(node))
        if id(node) in self.written and name:
            o.append(f"USE {name}")
            return
        self.written.add(id(node))
        if name:
            o.append(f"DEF {name} ")
        pad = self.indent * (level + 1)
        if self._as_instance(node):
            inst = node.proto
            o.append(inst.name + " {")
            given = [fd for fname, fd in inst.interface.items() if fname in inst.values]
            if given:
                o.append("\n")
                for fd in given:
                    o.append(f"{pad}{fd.name} ")
                    self._value(fd.type, fd, inst.values[fd.name], level + 1)
                    o.append("\n")
                o.append(self.indent * level)
            o.append("}")
            return
        o.append(node.decl.name + " {")
        own = [fd for fd in node.decl.declared_fields() if not fd.unknown and not (
            node.decl.unknown and fd.access == "exposedField" and fd.default is None)] \
            if node.decl.base is not None or node.decl.unknown else []
        rows = [fd for fd in node.decl.data_fields() if fd not in own and self._should_write(node, fd)]
        if not rows and not own:
            o.append("}")
            return
        o.append("\n")
        for fd in own:   # a Script's interface: declared where it is used
            access = ACCESS_X3D[fd.access] if self.format == "x3dv" else fd.access
            o.append(f"{pad}{access} {fd.type.name} {fd.name}")
            if not fd.is_event:
                o.append(" ")
                self._value(fd.type, fd, node.get(fd.name), level + 1)
            o.append("\n")
        for fd in rows:
            o.append(f"{pad}{fd.name} ")
            self._value(fd.type, fd, node.get(fd.name), level + 1)
            o.append("\n")
        o.append(self.indent * level + "}")

    @staticmethod
    def _should_write(node: Node, fd: FieldDecl) -> bool:
        if fd.unknown:   # kept as read: written back whatever it holds
            return fd.name in node.values
        if fd.always_write:
            return True
        if fd.name not in node.values:
            return False
        return not values_equal(fd.type, node.values[fd.name], fd.default)

    # --------------------------------------------------------------- values
    def _value(self, ft: FieldType, fd: FieldDecl | None, v, level: int) -> None:
        o = self.out
        if ft.kind == "node":
            if ft.multi:
                if not v:
                    o.append("[]")
                    return
                pad = self.indent * (level + 1)
                o.append("[\n")
                for child in v:
                    o.append(pad)
                    self._node(child, level + 1)
                    o.append("\n")
                o.append(self.indent * level + "]")
            else:
                self._node(v, level)
            return
        if ft.kind == "commands":
            o.append("{\n")
            for c in v:
                self._command(c, level + 1)
            o.append(self.indent * level + "}")
            return
        o.append(self.format_value(ft, v, fd))

    def format_value(self, ft: FieldType, v, fd: FieldDecl | None = None) -> str:
        """The text of one field value in this dialect."""
        if ft.name == "MFAttrRef":
            return "[" + " ".join(v) + "]"
        if ft.kind == "opaque":
            return v.as_syntax("vrml")
        if ft.kind == "string":
            q = _quote_bt if self.format == "bt" else quote_string
            if ft.multi:
                return "[" + " ".join(q(s) for s in v) + "]"
            return q(v)
        if ft.kind == "bool":
            if ft.multi:
                return "[" + " ".join("TRUE" if b else "FALSE" for b in v) + "]"
            return "TRUE" if v else "FALSE"
        if ft.kind == "image":
            return _format_image(v)
        if ft.kind == "int":
            if fd is not None and fd.enum is not None and self.format == "x3dv" and ft.multi:
                try:
                    return "[" + " ".join(quote_string(fd.enum.encode(int(c))) for c in v) + "]"
                except ValueError:
                    pass  # out-of-range codes stay numeric (validation reports them)
            if not ft.multi:
                return str(int(v))
            return "[" + _wrap(np.asarray(v).astype(str).tolist(), _INT_WRAP, " ") + "]"
        # floats
        dtype = ft.dtype
        if not ft.multi:
            arr = np.atleast_1d(np.asarray(v, dtype=dtype))
            return " ".join(format_floats(arr))
        arr = np.asarray(v, dtype=dtype)
        if arr.size == 0:
            return "[]"
        strs = format_floats(arr)
        if ft.width == 1:
            return "[" + _wrap(strs, _INT_WRAP, " ") + "]"
        w = ft.width
        rows = [" ".join(strs[i:i + w]) for i in range(0, len(strs), w)]
        return "[" + _wrap(rows, _ROW_WRAP, ", ") + "]"

    # ------------------------------------------------------------- commands
    def _xreplace(self, c: Command, pad: str, level: int) -> None:
        """GPAC's ``XREPLACE N.f[i].g BY value`` (index ``M.g``, ``LAST``; value ``M.g``)."""
        o = self.out
        head = f"{pad}XREPLACE {self._name(c.target)}.{c.field}"
        if c.index_from is not None:
            head += f"[{self._name(c.index_from[0])}.{c.index_from[1]}]"
        elif c.index is not None:
            head += "[LAST]" if c.index < 0 else f"[{c.index}]"
        if c.child_field is not None:
            head += f".{c.child_field}"
        o.append(head + " BY ")
        if c.value_from is not None:
            o.append(f"{self._name(c.value_from[0])}.{c.value_from[1]}")
            return
        ft = xreplace.value_type(c)
        if c.child_field is not None:
            fd = xreplace.child(c).decl.fields[c.child_field]
        else:
            fd = c.target.decl.fields[c.field]
        self._value(ft, fd, c.value, level)

    def _command(self, c: Command, level: int) -> None:
        o = self.out
        pad = self.indent * level
        tgt = self._name(c.target) if c.target is not None else ""
        fname = c.field
        if c.target_alias and self._as_instance(c.target_alias[0]):
            # written as the file had it: the PROTO instance's own field (values keep the
            # type of the body field it is IS'd to, which is the same)
            tgt, fname = self._name(c.target_alias[0]), c.target_alias[1]
        if c.kind == "replace_field":
            fd = c.target.decl.fields[c.field]
            o.append(f"{pad}REPLACE {tgt}.{fname} BY ")
            self._value(fd.type, fd, c.value, level)
        elif c.kind == "replace_indexed":
            fd = c.target.decl.fields[c.field]
            o.append(f"{pad}REPLACE {tgt}.{fname}[{c.index}] BY ")
            self._value(fd.type.sf, fd, c.value, level)
        elif c.kind == "replace_node":
            o.append(f"{pad}REPLACE {tgt} BY ")
            self._node(c.value, level)
        elif c.kind == "insert":
            fd = c.target.decl.fields[c.field]
            where = f"AT {tgt}.{fname}[{c.index}]" if c.index is not None and c.index >= 0 \
                else f"TO {tgt}.{fname}"
            o.append(f"{pad}{'INSERT' if 'AT' in where else 'APPEND'} {where} ")
            if fd.type.kind == "node":
                self._node(c.value, level)
            else:
                self._value(fd.type.sf, fd, c.value, level)
        elif c.kind == "delete":
            o.append(f"{pad}DELETE {tgt}")
        elif c.kind == "delete_ex":
            o.append(f"{pad}XDELETE {tgt}")
        elif c.kind == "xreplace":
            self._xreplace(c, pad, level)
        elif c.kind == "delete_indexed":
            idx = "END" if c.index is None or c.index < 0 else str(c.index)
            o.append(f"{pad}DELETE {tgt}.{fname}[{idx}]")
        elif c.kind == "replace_scene":
            o.append(f"{pad}REPLACE SCENE BY ")
            for n in c.value:
                self._node(n, level)
            if not c.value:
                o.append("NULL")
        elif c.kind in ("insert_route", "replace_route"):
            r = c.value
            head = "INSERT ROUTE" if c.kind == "insert_route" else f"REPLACE ROUTE {c.route_name} BY"
            if c.kind == "insert_route" and r.name:
                head += f" DEF {r.name}"
            (fn, ff), (tn, tf) = self._route_ends(r)      # an instance's own field where the file had one
            o.append(f"{pad}{head} {self._name(fn)}.{ff} TO {self._name(tn)}.{tf}")
        elif c.kind == "delete_route":
            o.append(f"{pad}DELETE ROUTE {c.route_name}")
        elif c.kind in ("od_update", "od_remove", "esd_update", "esd_remove", "delete_proto"):
            head = {"od_update": "UPDATE OD", "od_remove": "REMOVE OD",
                    "esd_update": f"UPDATE ESD IN {c.route_name} {c.field}",
                    "esd_remove": f"REMOVE ESD FROM {c.route_name}", "delete_proto": "DELETEPROTO"}[c.kind]
            o.append(f"{pad}{head} ")
            if c.value == ["ALL"]:
                o.append("ALL")
            else:
                self._descriptor_value(c.value, level)
        elif c.kind == "global_qp":
            o.append(f"{pad}GLOBALQP ")
            self._node(c.value, level)
        elif c.kind == "insert_proto":
            o.append(f"{pad}INSERTPROTO [\n{c.value}\n{pad}]")
        else:  # pragma: no cover - all kinds listed above
            raise ValueError(f"unknown command kind {c.kind!r}")
        o.append("\n")

    # ----------------------------------------------------------- descriptors
    def _descriptor(self, d: Descriptor, level: int) -> None:
        o = self.out
        pad = self.indent * (level + 1)
        o.append(d.type_name + " {\n")
        for key, v in d.items:
            o.append(f"{pad}{key} ")
            self._descriptor_value(v, level + 1)
            o.append("\n")
        o.append(self.indent * level + "}")

    def _descriptor_value(self, v, level: int) -> None:
        o = self.out
        if isinstance(v, Descriptor):
            self._descriptor(v, level)
        elif isinstance(v, list):
            o.append("[\n")
            for item in v:
                o.append(self.indent * (level + 1))
                self._descriptor_value(item, level + 1)
                o.append("\n")
            o.append(self.indent * level + "]")
        else:
            o.append(str(v))


def vrml_spellings(text: str) -> str:
    """BT declaration text with BT's spellings VRML97 and X3D classic refuse rewritten:
    lower-case booleans as ``TRUE`` / ``FALSE`` and GPAC's ``""url""`` as ``"url"``
    (strings and comments otherwise kept as written).

    Examples
    --------
    >>> vrml_spellings('EXTERNPROTO P [ field SFBool on true ] ""lib.bt#P""')
    'EXTERNPROTO P [ field SFBool on TRUE ] "lib.bt#P"'
    >>> vrml_spellings('PROTO Q [] { Script { url "javascript: x = true;" } }')
    'PROTO Q [] { Script { url "javascript: x = true;" } }'
    """
    from pyafx.formats.vrml_lexer import EOF, IDENT, STRING, Lexer

    lex = Lexer(text, gpac_strings=True)
    out, last = [], 0
    while True:
        k, t, start = lex.next()
        if k == EOF:
            break
        new = None
        if k == IDENT and t in ("true", "false"):
            new = t.upper()
        elif k == STRING and t[:2] == '""' and len(t) > 2 and t[2] != '"':
            new = quote_string(lex.unquote(t))
        if new is not None:
            out += [text[last:start], new]
            last = lex.pos
    return "".join(out) + text[last:]


def bracket_mfnodes(text: str) -> str:
    """PROTO declaration text with every bare MFNode value put in brackets.

    VRML lets an MFNode field hold one node without brackets (``children Shape {}``);
    GPAC's BT parser refuses that inside a PROTO body ("Shape: Unknown field"), so the BT
    writer brackets them. The text is otherwise kept as written (comments, spacing).

    Examples
    --------
    >>> bracket_mfnodes("PROTO P [] { Transform { children Shape { geometry Box {} } } }")
    'PROTO P [] { Transform { children [ Shape { geometry Box {} } ] } }'
    >>> bracket_mfnodes("PROTO P [] { Group { children [ Shape {} ] } }")
    'PROTO P [] { Group { children [ Shape {} ] } }'
    """
    from pyafx.scene.node import NODE_TYPES
    from pyafx.formats.vrml_lexer import EOF, IDENT, PUNCT, Lexer

    lex = Lexer(text, gpac_strings=True)
    toks = []
    while True:
        k, t, start = lex.next()
        if k == EOF:
            break
        toks.append((k, t, start, lex.pos))

    def value_end(i: int) -> int | None:
        """Index of the last token of the node value starting at token ``i``."""
        if i < len(toks) and toks[i][1] == "DEF":
            i += 2
        if i >= len(toks) or toks[i][0] != IDENT:
            return None
        if toks[i][1] in ("USE",):
            return i + 1
        if toks[i][1] == "NULL" or i + 1 >= len(toks) or toks[i + 1][1] != "{":
            return None
        depth = 0
        for j in range(i + 1, len(toks)):
            if toks[j][0] == PUNCT and toks[j][1] in "{}":
                depth += 1 if toks[j][1] == "{" else -1
                if depth == 0:
                    return j
        return None

    inserts: list[tuple[int, str]] = []
    stack: list = []        # the node type of each open { ... } (None: a PROTO body, an unknown type)
    i = 0
    while i < len(toks):
        k, t, start, end = toks[i]
        nxt = toks[i + 1][1] if i + 1 < len(toks) else ""
        if k == IDENT and t in ("PROTO", "EXTERNPROTO") and i + 2 < len(toks) and toks[i + 2][1] == "[":
            depth, i = 0, i + 2                 # skip the interface
            while i < len(toks):
                depth += {"[": 1, "]": -1}.get(toks[i][1], 0) if toks[i][0] == PUNCT else 0
                if depth == 0:
                    break
                i += 1
            if i + 1 < len(toks) and toks[i + 1][1] == "{":
                stack.append(None)
                i += 1
            i += 1
            continue
        if k == IDENT and nxt == "{":
            stack.append(NODE_TYPES.get(t))
            i += 2
            continue
        if k == PUNCT and t == "}":
            if stack:
                stack.pop()
            i += 1
            continue
        decl = stack[-1] if stack else None
        fd = decl.fields.get(t) if decl is not None and k == IDENT else None
        if fd is not None and fd.type.kind == "node" and fd.type.multi and nxt not in ("[", "IS"):
            last = value_end(i + 1)
            if last is not None:
                inserts += [(toks[i + 1][2], "[ "), (toks[last][3], " ]")]
        i += 1
    for pos, add in sorted(inserts, reverse=True):
        text = text[:pos] + add + text[pos:]
    return text


def _quote_bt(s: str) -> str:
    """A BT string literal as GPAC reads it: only ``"`` is escaped, backslashes stay.

    GPAC's rule cannot spell a string that ends with a backslash (its closing quote
    would read as escaped), so such a string is refused.
    """
    if s.endswith("\\"):
        raise FormatError(f"the string {s[-40:]!r} ends with a backslash, which BT cannot hold "
                          f"(GPAC's strings end at a quote not preceded by a backslash); "
                          f"write VRML97 or X3D instead")
    return '"' + s.replace('"', '\\"') + '"'


def _value_nodes(c: Command) -> list[Node]:
    """The nodes a command's value holds (one, or a list: REPLACE SCENE, an MFNode value)."""
    v = c.value
    return [n for n in (v if isinstance(v, list) else [v]) if isinstance(n, Node)]


def _command_buffers(node: Node):
    for fd in node.decl.fields.values():
        if fd.type.kind == "commands" and fd.name in node.values:
            yield node.values[fd.name]


def assign_names(scene: Scene) -> dict[int, str]:
    """DEF names to write, by node id: every named node keeps its name (a name used twice
    gets ``_1``, ``_2`` …); every node referenced twice, or by a ROUTE or command, without
    one gets ``N0``, ``N1``, … (the same rule the text writers use; PROTO instances counted
    expanded)."""
    w = Writer("wrl")
    w.instance_types = set()
    w._assign_names(scene)
    return w.names


def _wrap(items: list[str], per_line: int, sep: str) -> str:
    if len(items) <= per_line:
        return sep.join(items)
    lines = [sep.join(items[i:i + per_line]) for i in range(0, len(items), per_line)]
    return (sep.rstrip() + "\n").join(lines)


def _format_image(img: np.ndarray) -> str:
    h, w, c = img.shape
    if h == 0 or w == 0:
        return f"{w} {h} {c if img.size else 0}"
    shifts = np.arange(c - 1, -1, -1) * 8
    vals = (img.reshape(-1, c).astype(np.int64) << shifts).sum(axis=1)
    digits = 2 * c
    hexes = [f"0x{v:0{digits}X}" for v in vals.tolist()]
    return f"{w} {h} {c} " + _wrap(hexes, 16, " ")


def _fmt_time(ms: float) -> str:
    return str(int(ms)) if float(ms).is_integer() else repr(float(ms))


def dumps(scene: Scene, format: str | None = None, *, lossy: bool = False) -> str:
    """Serialise ``scene`` as text; ``format`` defaults to the scene's own.

    BT goes through :func:`pyafx.formats.mpeg4_export.prepare` (``lossy``: drop,
    with warnings, what has no MPEG-4 form instead of refusing the scene)."""
    return Writer(format or scene.format, lossy=lossy).dumps(scene)


def dump(scene: Scene, path, *, format: str | None = None, allow_outside: bool = False,
         lossy: bool = False) -> None:
    """Write ``scene`` as text to ``path`` atomically (temporary file, then rename).

    ``allow_outside`` is accepted for the codec contract; writing text reads no files.
    """
    from pyafx.base.io import atomic_write

    text = dumps(scene, format, lossy=lossy)
    with atomic_write(path) as f:
        f.write(text)
