"""Liberal reading for the VRML family (BT, VRML97, X3D classic): what no table declares.

A mature browser (Castle Game Engine, x_ite, FreeWRL) warns about a node type or a
field it does not know and shows the rest. :class:`UnknownReading` gives the parser
that behaviour: an unknown node type becomes an opaque node (its own
:class:`~pyafx.scene.node.NodeDecl`, family ``'unknown'``), an unknown field an
opaque field of that node (``FieldDecl.unknown``), and both are written back as read.
With ``strict=True`` both are errors, as before.

An unknown field's type is not known, so its value is read by its shape alone
(:meth:`UnknownReading._skip_value`):

- a node, ``USE name``, ``NULL``, or ``[`` nodes ``]`` → an SFNode / MFNode value (its
  DEF names are defined, so later USEs find them);
- ``IS name`` in a PROTO body → the interface field's value and type;
- anything else → :class:`~pyafx.scene.fields.RawValue`, the text as written: one
  string, a bracketed list (to its matching ``]``), or numbers and booleans up to the
  next word that is not one (the next field name).

Examples
--------
>>> from pyafx.formats.vrml import loads
>>> s = loads('#VRML V2.0 utf8\\nShape { wobble "PHONG" geometry Teapot2 { size 1 2 } }')
>>> s.roots[0].get("wobble").text, s.roots[0].geometry.type_name, s.roots[0].geometry.get("size").text
('"PHONG"', 'Teapot2', '1 2')
>>> len(s.warnings)
2
"""

from __future__ import annotations

from pyafx.scene.fields import FIELD_TYPES, RawValue
from pyafx.scene.node import FieldDecl, Node, NodeDecl
from pyafx.formats.vrml_lexer import EOF, IDENT, NUMBER, PUNCT, STRING

_BOOLS = {"TRUE", "FALSE", "true", "false"}
#: Words that stand for a number in a value (GPAC and others write them).
_NUMBER_WORDS = {"inf", "-inf", "+inf", "nan", "NaN", "INF"}
_OPAQUE = FIELD_TYPES["Opaque"]


def opaque_node_decl(type_name: str, ndts: frozenset) -> NodeDecl:
    """The declaration of one opaque node: an unknown type, fields added as they are read."""
    return NodeDecl(type_name, ndts, {}, family="unknown")


def with_unknown_field(node: Node, name: str, ft, ndt: str | None = None) -> FieldDecl:
    """Give ``node`` a field no table declares (its own copy of the declaration, as a
    Script's interface gets one), and return the field's declaration."""
    decl = node.decl
    if not decl.dynamic:
        decl = NodeDecl(decl.name, decl.ndts, dict(decl.fields), family=decl.family,
                        ignored=decl.ignored, x3d_only=decl.x3d_only, base=decl)
        object.__setattr__(node, "decl", decl)
    fd = FieldDecl("exposedField", ft, name, None, ndt, unknown=True)
    decl.fields[name] = fd
    return fd


class UnknownReading:
    """Mixin of :class:`~pyafx.formats.vrml.Parser`: unknown node types and fields."""

    strict: bool

    def _where(self, pos: int) -> str:
        return str(self.lex.location(pos))

    def _unknown_type(self, type_name: str, start: int, ndts: frozenset, hint: str) -> NodeDecl:
        """An unknown node type: an error when strict, else an opaque declaration and a warning."""
        if self.strict:
            raise self.lex.error(f"unknown node type {type_name!r}{hint}; declare it with PROTO or "
                                 f"EXTERNPROTO", start)
        self._warn(f"unknown node {type_name}",
                   f"{self._where(start)}: unknown node type {type_name!r}: kept as written, with its "
                   f"fields and children, and not drawn")
        return opaque_node_decl(type_name, ndts)

    def _unknown_field(self, node: Node, tok: str, scope, depth: int, s: int) -> FieldDecl | None:
        """``tok value`` where ``node`` has no field ``tok``: an error when strict, else kept."""
        lex = self.lex
        if self.strict:
            raise lex.error(f"{node.decl.name} has no field {tok!r}", s)
        if tok in node.decl.fields:
            raise lex.error(f"{node.decl.name}: field {tok!r} given twice", s)
        ft, value = self._skip_value(scope, depth, s)
        if ft is None:
            return None
        fd = with_unknown_field(node, tok, ft)
        node.values[tok] = value
        node.field_locations[tok] = lex.location(s)
        if not node.decl.unknown:
            self._warn(f"unknown field {node.decl.name}.{tok}",
                       f"{self._where(s)}: {node.decl.name} has no field {tok!r}: its value is kept "
                       f"as written and not used")
        return fd

    def _skip_value(self, scope, depth: int, pos: int):
        """Read one value of unknown type: ``(field type, value)`` (see the module doc)."""
        lex = self.lex
        kind, tok, start = lex.peek()
        if kind == IDENT and tok == "IS":
            lex.next()
            k, name, s = lex.next()
            env = scope.is_env
            if env is None:
                if scope.in_proto_decl:
                    return _OPAQUE, RawValue(f"IS {name}")
                raise lex.error("IS outside a PROTO body", s)
            if name not in env:
                raise lex.error(f"IS {name}: the PROTO has no field {name!r}", s)
            proto_fd = (scope.is_fields or {}).get(name)
            value = env[name]
            if proto_fd is None or (value is None and proto_fd.type.kind != "node"):
                return None, None   # bound to an interface event: no value to keep
            return proto_fd.type, value
        if kind == IDENT and tok not in _BOOLS and tok not in _NUMBER_WORDS:
            if tok == "NULL":
                lex.next()
                return FIELD_TYPES["SFNode"], None
            if tok in ("USE", "DEF") or self._opens_node():
                return FIELD_TYPES["SFNode"], self._node_statement(scope, depth + 1)
            raise lex.error(f"cannot read a value here: {tok!r} is neither a node, a number, a boolean "
                            f"nor a string", start)
        if kind == PUNCT and tok == "[":
            lex.next()
            k2, t2, s2 = lex.peek()
            if k2 == IDENT and (t2 in ("USE", "DEF", "NULL") or (t2 not in _BOOLS and self._opens_node())):
                nodes = []
                while not lex.at("]"):
                    if lex.peek()[0] == EOF:
                        raise lex.error("unterminated '[' of a node list", start)
                    child = self._node_statement(scope, depth + 1)
                    if child is not None:
                        nodes.append(child)
                lex.next()
                return FIELD_TYPES["MFNode"], nodes
            level = 1
            while level:
                k3, t3, s3 = lex.next()
                if k3 == EOF:
                    raise lex.error("unterminated '[' of a value", start)
                if k3 == PUNCT and t3 in "[]":
                    level += 1 if t3 == "[" else -1
            return _OPAQUE, RawValue(lex.text[start:lex.pos])
        if kind == STRING:
            lex.next()
            return _OPAQUE, RawValue(lex.text[start:lex.pos])
        if kind == NUMBER or (kind == IDENT and (tok in _BOOLS or tok in _NUMBER_WORDS)):
            end = start
            while True:
                k, t, s = lex.peek()
                if not (k == NUMBER or (k == IDENT and (t in _BOOLS or t in _NUMBER_WORDS))):
                    break
                lex.next()
                end = lex.pos
            return _OPAQUE, RawValue(lex.text[start:end])
        raise lex.error(f"expected a field value, found {self._describe(kind, tok)}", start)

    def _opens_node(self) -> bool:
        """Is the peeked word a node type (a word followed by ``{``)?"""
        lex = self.lex
        saved = (lex.pos, lex._peeked)
        lex.next()
        ok = lex.at("{")
        lex.pos, lex._peeked = saved
        return ok

    def _unknown_route(self, route_text: str, reason: str, pos: int) -> None:
        if self.strict:
            raise self.lex.error(f"{route_text}: {reason}" if reason.startswith("types") else reason, pos)
        self._warn(f"route {route_text}", f"{self._where(pos)}: {route_text}: {reason}; the ROUTE is "
                   f"kept as written and not run")


__all__ = ["UnknownReading", "opaque_node_decl", "with_unknown_field"]
