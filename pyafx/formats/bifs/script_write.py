r"""Script text → BIFS-coded functions (ISO/IEC 14496-11 §8.7.3, ``SFScript``): the
inverse of :mod:`~pyafx.formats.bifs.script`, reading the same token table
(:mod:`~pyafx.formats.bifs.script_codes`).

The text is tokenised, parsed into statements and expressions, and written as the
coding has them. Expressions are split the way GPAC's encoder splits them (the
operator of the loosest :data:`~pyafx.formats.bifs.script_codes.RANK` at the top level
is the root), so the bits are MP4Box's for the scripts it codes. Text the coding
cannot express — a top-level statement that is not a function, ``do``/``try``/
``for-in``, object literals, ``===`` — is a :class:`ScriptSyntaxError` naming the line
and column in the script.

Where GPAC's encoder writes a broken stream, pyafx codes the text's meaning instead
(docs/decisions.md): ``var x = 5`` is the compound ``var x, x=5``; ``//`` comments are
skipped; an integer past 31 bits is written as a real; a stray ``;`` is dropped.

Examples
--------
>>> from pyafx.formats.bifs.bitwriter import BitWriter
>>> from pyafx.formats.bifs.bits import BitReader
>>> from pyafx.formats.bifs.script import script_text
>>> w = BitWriter()
>>> script_bits(w, "javascript: function f(a) { return a+1; }", ["a"])
>>> script_text(BitReader(w.getvalue()), ["a"])
'javascript:\nfunction f(a) {\n return a+1;\n\n}\n\n'
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from pyafx.base.errors import PyafxError
from pyafx.base.recursion import recursion_room
from pyafx.formats.bifs.bitwriter import BitWriter
from pyafx.formats.bifs.script import MAX_DEPTH as DECODE_DEPTH
from pyafx.formats.bifs.script_codes import (ASSIGNMENTS, BINARY, BOOLEAN, CALL, CONDTEST, CURVED, DECREMENT,
                                             DIGIT_END, DIGITS, EXPR_BITS, FUNCTION, IDENTIFIER, INCREMENT,
                                             INDEX, MEMBER, METHOD, NEGATIVE, NEW, NUMBER, OPERATOR_CODES,
                                             POST_DECREMENT, POST_INCREMENT, PREFIX, PREFIX_CODES, RANK, RIGHT_RANKS,
                                             SCRIPT_PREFIXES, STATEMENT_BITS, STATEMENT_CODES, STRING, VAR)
from pyafx.formats.bifs.tables import bit_size


class ScriptSyntaxError(PyafxError):
    """Script text the SFScript coding cannot express (the message names line and column)."""


@dataclass(frozen=True)
class Token:
    kind: str       # name, keyword, number, string, bool, op
    text: str
    line: int
    col: int


KEYWORDS = frozenset({"function", "if", "else", "for", "while", "return", "break", "continue", "new",
                      "switch", "case", "default", "var"})
#: JavaScript the coding has no type for (refused with the construct named).
_NOT_CODED = {"do": "do-while loops", "try": "try statements", "throw": "throw statements",
              "catch": "try statements", "with": "with statements", "typeof": "the typeof operator",
              "instanceof": "the instanceof operator", "delete": "the delete operator",
              "in": "the in operator (for-in loops)", "void": "the void operator"}
_OPS = sorted([">>>=", ">>>", "<<=", ">>=", "===", "!==", "==", "!=", "<=", ">=", "&&", "||", "++", "--",
               "+=", "-=", "*=", "/=", "%=", "&=", "|=", "^=", "<<", ">>", *"{}()[].!~-+*/%<>&|^?:,;="],
              key=len, reverse=True)
_TOKEN = re.compile(r"""
    (?P<ws>[ \t\r\n]+)
  | (?P<comment>/\*.*?\*/|//[^\n]*)
  | (?P<name>[A-Za-z_][A-Za-z0-9_]*)
  | (?P<number>0[xX][0-9A-Fa-f]+|(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?)
  | (?P<string>"(?:[^"\\]|\\.)*"|'(?:[^'\\]|\\.)*')
  | (?P<op>""" + "|".join(re.escape(o) for o in _OPS) + r""")
""", re.VERBOSE | re.DOTALL)
_CLOSE = {"(": ")", "[": "]", "{": "}"}
#: Statements and expressions nest at most as deep as the decoder reads them (a chain
#: ``a+b+c...`` nests one level per operator; each level is a few Python frames in the
#: parser and the writer, given room by :func:`script_bits`).
MAX_DEPTH = DECODE_DEPTH


def tokenize(text: str, line: int = 1, col: int = 1) -> list[Token]:
    """Tokens of script ``text`` (comments and white space dropped), each with its place.

    >>> [t.text for t in tokenize("x+=0x1F; // c")]
    ['x', '+=', '0x1F', ';']
    """
    out: list[Token] = []
    i = 0
    while i < len(text):
        if text.startswith("/*", i) and text.find("*/", i + 2) < 0:
            raise ScriptSyntaxError(f"script line {line} col {col}: an unclosed comment")
        m = _TOKEN.match(text, i)
        if m is None:
            what = "an unclosed string" if text[i] in "'\"" else f"the character {text[i]!r}"
            raise ScriptSyntaxError(f"script line {line} col {col}: {what} is not in the SFScript coding")
        kind, s = m.lastgroup, m.group()
        if kind == "name":
            if s in KEYWORDS:
                kind = "keyword"
            elif s.lower() in ("true", "false"):
                kind = "bool"
        if kind not in ("ws", "comment"):
            out.append(Token(kind, s, line, col))
        nl = s.count("\n")
        if nl:
            line += nl
            col = len(s) - s.rindex("\n")
        else:
            col += len(s)
        i = m.end()
    return out


class _Parser:
    """Text → a tree of tuples: statements ``(kind, ...)`` and expressions ``(code, ...)``."""

    def __init__(self, toks: list[Token]):
        self.t = toks
        self.depth = 0
        self.match: dict[int, int] = {}     # index of an opening bracket → its closing one
        stack: list[int] = []
        for i, tok in enumerate(toks):
            if tok.kind == "op" and tok.text in _CLOSE:
                stack.append(i)
            elif tok.kind == "op" and tok.text in (")", "]", "}"):
                if not stack or _CLOSE[toks[stack[-1]].text] != tok.text:
                    raise self.error(i, f"unbalanced {tok.text!r}")
                self.match[stack.pop()] = i
        if stack:
            raise self.error(stack[-1], f"{toks[stack[-1]].text!r} is never closed")

    # ------------------------------------------------------------ helpers
    def error(self, i: int, message: str) -> ScriptSyntaxError:
        if i < len(self.t):
            tok = self.t[i]
            return ScriptSyntaxError(f"script line {tok.line} col {tok.col} (at {tok.text!r}): {message}")
        last = self.t[-1] if self.t else Token("op", "", 1, 1)
        return ScriptSyntaxError(f"script line {last.line} col {last.col + len(last.text)} (at the end): {message}")

    def is_op(self, i: int, op: str) -> bool:
        return i < len(self.t) and self.t[i].kind == "op" and self.t[i].text == op

    def is_kw(self, i: int, kw: str) -> bool:
        return i < len(self.t) and self.t[i].kind == "keyword" and self.t[i].text == kw

    def expect(self, i: int, op: str, what: str) -> int:
        if not self.is_op(i, op):
            raise self.error(i, f"{op!r} expected {what}")
        return i + 1

    def find(self, i: int, stops: tuple[str, ...]) -> int:
        """The first top-level token from ``i`` in ``stops``, or an unmatched closer, or the end."""
        while i < len(self.t):
            tok = self.t[i]
            if tok.kind == "op":
                if tok.text in stops or tok.text in (")", "]", "}"):
                    return i
                if tok.text in _CLOSE:
                    i = self.match[i]
            i += 1
        return i

    def enter(self, i: int) -> None:
        self.depth += 1
        if self.depth > MAX_DEPTH:
            raise self.error(i, f"statements or expressions nested deeper than {MAX_DEPTH}")

    # --------------------------------------------------------- statements
    def script(self) -> list:
        funcs = []
        i = 0
        while i < len(self.t):
            if self.is_op(i, ";"):
                i += 1
                continue
            if not self.is_kw(i, "function"):
                raise self.error(i, "the SFScript coding holds function declarations only at the top level")
            if i + 1 >= len(self.t) or self.t[i + 1].kind != "name":
                raise self.error(i + 1, "a function name expected")
            name = self.t[i + 1].text
            args, i = self.arguments(i + 2)
            body, i = self.block(i)
            funcs.append((name, args, body))
        return funcs

    def arguments(self, i: int) -> tuple[list[str], int]:
        i = self.expect(i, "(", "before the arguments")
        names = []
        while not self.is_op(i, ")"):
            if i >= len(self.t) or self.t[i].kind != "name":
                raise self.error(i, "an argument name expected")
            names.append(self.t[i].text)
            i += 1
            if self.is_op(i, ","):
                i += 1
            elif not self.is_op(i, ")"):
                raise self.error(i, "',' or ')' expected in the arguments")
        return names, i + 1

    def block(self, i: int) -> tuple[tuple, int]:
        """``("block", [statements])`` for ``{ ... }``, else one statement."""
        if self.is_op(i, "{"):
            end = self.match[i]
            return ("block", self.statements(i + 1, end)), end + 1
        if self.is_op(i, ";") or i >= len(self.t):
            raise self.error(i, "a statement expected (the coding has no empty statement)")
        stmts, i = self.statement(i)
        return (stmts[0] if len(stmts) == 1 else ("block", stmts)), i

    def statements(self, i: int, end: int) -> list:
        out: list = []
        while i < end:
            if self.is_op(i, ";"):
                i += 1
                continue
            stmts, i = self.statement(i)
            out.extend(stmts)
        return out

    def statement(self, i: int) -> tuple[list, int]:
        self.enter(i)
        try:
            return self._statement(i)
        finally:
            self.depth -= 1

    def _statement(self, i: int) -> tuple[list, int]:
        tok = self.t[i]
        if tok.kind == "op" and tok.text == "{":        # a bare block: its statements, in line
            end = self.match[i]
            return self.statements(i + 1, end), end + 1
        if tok.kind == "name" and tok.text in _NOT_CODED:
            raise self.error(i, f"{_NOT_CODED[tok.text]}: not in the SFScript coding")
        if tok.kind != "keyword" or tok.text in ("new", "var"):
            e, i = self.compound(i, (";",))
            return [("expression", e)], self.end_statement(i)
        k = tok.text
        if k == "if":
            cond, i = self.condition(i + 1, "if")
            then, i = self.block(i)
            other = None
            if self.is_kw(i, "else"):
                other, i = self.block(i + 1)
            return [("if", cond, then, other)], i
        if k == "while":
            cond, i = self.condition(i + 1, "while")
            body, i = self.block(i)
            return [("while", cond, body)], i
        if k == "for":
            i = self.expect(i + 1, "(", "after for")
            close = self.match[i - 1]
            parts = []
            for stop in (";", ";", ")"):
                j = self.find(i, (";",)) if stop == ";" else close
                if stop == ";" and not self.is_op(j, ";") or j > close:
                    raise self.error(j, "for (init; test; step) expected (for-in loops are not in the coding)")
                parts.append(self.compound(i, (stop,), j)[0] if j > i else None)
                i = j + 1
            body, i = self.block(i)
            return [("for", *parts, body)], i
        if k == "return":
            j = self.find(i + 1, (";",))
            value = self.compound(i + 1, (";",), j)[0] if j > i + 1 else None
            return [("return", value)], self.end_statement(j)
        if k in ("break", "continue"):
            return [(k,)], self.end_statement(i + 1)
        if k == "switch":
            st, i = self.switch(i)
            return [st], i
        if k == "function":
            raise self.error(i, "a function declared inside a function is not in the coding "
                             "(assign a function expression: f = function (...) {...};)")
        raise self.error(i, f"{k!r} cannot start a statement")

    def end_statement(self, i: int) -> int:
        if self.is_op(i, ";"):
            return i + 1
        if i >= len(self.t) or self.is_op(i, "}"):
            return i
        raise self.error(i, "';' expected")

    def condition(self, i: int, what: str) -> tuple[list, int]:
        i = self.expect(i, "(", f"after {what}")
        close = self.match[i - 1]
        if close == i:
            raise self.error(i, f"an expression expected in {what} (...)")
        return self.compound(i, (")",), close)[0], close + 1

    def switch(self, i: int) -> tuple[tuple, int]:
        cond, i = self.condition(i + 1, "switch")
        i = self.expect(i, "{", "after switch (...)")
        end = self.match[i - 1]
        cases: list[tuple[int, list]] = []
        default = None
        while i < end:
            if self.is_kw(i, "case"):
                if default is not None:
                    raise self.error(i, "a case after default is not in the coding (default comes last)")
                value = self.case_value(i + 1)
                i = self.expect(i + 2, ":", "after the case value")
                body, i = self.case_body(i, end)
                cases.append((value, body))
            elif self.is_kw(i, "default"):
                if default is not None:
                    raise self.error(i, "two defaults in one switch")
                i = self.expect(i + 1, ":", "after default")
                default, i = self.case_body(i, end)
            else:
                raise self.error(i, "case or default expected")
        if not cases:
            raise self.error(end, "a switch needs at least one case in the coding")
        return ("switch", cond, cases, default), end + 1

    def case_value(self, i: int) -> int:
        tok = self.t[i] if i < len(self.t) else None
        v = _integer(tok.text) if tok is not None and tok.kind == "number" else None
        if v is None or v >= 1 << 31:
            raise self.error(i, "a case value must be a non-negative integer below 2^31 in the coding")
        return v

    def case_body(self, i: int, end: int) -> tuple[list, int]:
        """The statements of one case: to the next top-level case or default."""
        j = i
        while j < end and not (self.is_kw(j, "case") or self.is_kw(j, "default")):
            if self.t[j].kind == "op" and self.t[j].text in _CLOSE:
                j = self.match[j]
            j += 1
        return self.statements(i, j), j

    # -------------------------------------------------------- expressions
    def compound(self, i: int, stops: tuple[str, ...], end: int | None = None) -> tuple[list, int]:
        """The comma-separated expressions from ``i`` to the first top-level stop (or ``end``)."""
        if end is None:
            end = self.find(i, stops)
        if end == i:
            raise self.error(i, "an expression expected")
        if self.is_kw(i, "var"):
            return self.var(i, end), end
        return [self.expression(a, b) for a, b in self.split(i, end)], end

    def split(self, i: int, end: int) -> list[tuple[int, int]]:
        out = []
        j = i
        while True:
            k = self.find(j, (",",))
            k = min(k, end)
            if k == j:
                raise self.error(j, "an expression expected")
            out.append((j, k))
            if k >= end:
                return out
            j = k + 1

    def var(self, i: int, end: int) -> list:
        """``var a, b = e`` → ``[VAR(a, b), a=e ...]`` (the coding's var lists names only)."""
        names, inits = [], []
        for a, b in self.split(i + 1, end) if end > i + 1 else [(i + 1, i + 1)]:
            if a >= b or self.t[a].kind != "name":
                raise self.error(a, "a variable name expected after var")
            names.append(self.t[a].text)
            if b > a + 1:
                if not self.is_op(a + 1, "="):
                    raise self.error(a + 1, "'=' or ',' expected after a var name")
                inits.append((OPERATOR_CODES["="], (IDENTIFIER, self.t[a].text), self.expression(a + 2, b)))
        return [(VAR, names), *inits]

    def params(self, i: int, close: int) -> list:
        return [self.expression(a, b) for a, b in self.split(i, close)] if close > i else []

    def expression(self, s: int, e: int) -> tuple:
        self.enter(s)
        try:
            return self.build(*self.root(s, e))
        finally:
            self.depth -= 1

    def root(self, s: int, e: int) -> tuple[int, int, int, int]:
        """``(code, operator index, s, e)`` of the expression over ``[s, e)``."""
        # GPAC's split: scan the top level, each token (a bracketed group counts as one) has
        # an expression type and a rank; the loosest rank is the root, the last of its rank
        # (the first for the right-grouping ranks).
        t = self.t
        while s < e and self.is_op(s, "+"):     # a unary plus has no code (GPAC drops it too)
            s += 1
        if s >= e:
            raise self.error(s, "an operand expected")
        best, best_rank, at = None, -1, s
        prev_operand = prev_name = False
        n = s
        while n < e:
            tok = t[n]
            pos = n
            code = None
            operand = False
            if tok.kind == "name":
                if tok.text in _NOT_CODED:
                    raise self.error(n, f"{_NOT_CODED[tok.text]}: not in the SFScript coding")
                code, operand = IDENTIFIER, True
            elif tok.kind in ("number", "string", "bool"):
                code, operand = {"number": NUMBER, "string": STRING, "bool": BOOLEAN}[tok.kind], True
            elif tok.kind == "keyword":
                if tok.text == "new":
                    if n + 2 >= e or t[n + 1].kind != "name" or not self.is_op(n + 2, "("):
                        raise self.error(n, "new Name(...) expected")
                    code, n = NEW, self.match[n + 2]
                elif tok.text == "function":
                    code, n = FUNCTION, self.function_end(n) - 1
                else:
                    raise self.error(n, f"{tok.text!r} cannot be part of an expression")
                operand = True
            else:
                op = tok.text
                if op == "(":
                    code, n = (CALL if prev_name else CURVED), self.match[n]
                    operand = True
                elif op == "[":
                    code, n, operand = INDEX, self.match[n], True
                elif op == "{":
                    raise self.error(n, "object literals are not in the SFScript coding")
                elif op == ".":
                    if n + 1 >= e or t[n + 1].kind != "name":
                        raise self.error(n + 1, "a member name expected after '.'")
                    if n + 2 < e and self.is_op(n + 2, "("):
                        code, n = METHOD, self.match[n + 2]
                    else:
                        code, n = MEMBER, n + 1
                    operand = True
                elif op in ("+", "-"):
                    if prev_operand:
                        code = OPERATOR_CODES[op]
                    elif op == "-":
                        code = NEGATIVE
                    else:       # a unary plus has no code (GPAC drops it too)
                        n += 1
                        continue
                elif op in ("++", "--"):
                    code, operand = PREFIX_CODES[op], True
                elif op in ("!", "~"):
                    code = PREFIX_CODES[op]
                elif op == "?":
                    code = CONDTEST
                elif op == ":":
                    prev_operand = prev_name = False
                    n += 1
                    continue
                elif op in ("===", "!=="):
                    raise self.error(n, f"{op!r} is not in the SFScript coding (use {op[:-1]!r})")
                elif op in OPERATOR_CODES:
                    code = OPERATOR_CODES[op]
                else:
                    raise self.error(n, f"{op!r} cannot be part of an expression")
            r = RANK[code]
            if r > best_rank or (r == best_rank and r not in RIGHT_RANKS):
                best, best_rank, at = code, r, pos
            prev_operand = operand
            prev_name = code in (IDENTIFIER, MEMBER)
            n += 1
        if best is None:
            raise self.error(s, "an operand expected")
        return best, at, s, e

    def function_end(self, n: int) -> int:
        """The index after ``function (args) { body }`` starting at ``n``."""
        if not self.is_op(n + 1, "("):
            raise self.error(n + 1, "a function expression has no name in the coding: function (...) {...}")
        close = self.match[n + 1]
        if not self.is_op(close + 1, "{"):
            raise self.error(close + 1, "'{' expected after the function's arguments")
        return self.match[close + 1] + 1

    def build(self, code: int, at: int, s: int, e: int) -> tuple:
        """The expression of type ``code`` whose operator token is at ``at``, over ``[s, e)``."""
        t, m = self.t, self.match
        if code in BINARY:
            if at == s or at == e - 1:
                raise self.error(at, f"an operand expected on each side of {t[at].text!r}")
            left = self.expression(s, at)
            if code in ASSIGNMENTS and left[0] not in (IDENTIFIER, MEMBER, INDEX):
                raise self.error(at, "the left side of an assignment must be a variable, a member or an element")
            return (code, left, self.expression(at + 1, e))
        if code in (INCREMENT, DECREMENT):
            if at == s:
                return (code, self.expression(s + 1, e))
            if at == e - 1:
                return (POST_INCREMENT if code == INCREMENT else POST_DECREMENT, self.expression(s, at))
            raise self.error(at, f"{t[at].text!r} must come first or last in its expression")
        if code in PREFIX:
            if at != s:
                raise self.error(at, "an operator expected before this")
            return (code, self.expression(s + 1, e))
        if code == CONDTEST:
            colon, depth, n = None, 0, at + 1
            while n < e:
                if self.is_op(n, "?"):
                    depth += 1
                elif self.is_op(n, ":"):
                    if depth == 0:
                        colon = n
                        break
                    depth -= 1
                elif t[n].kind == "op" and t[n].text in _CLOSE:
                    n = m[n]
                n += 1
            if colon is None:
                raise self.error(at, "'?' without its ':'")
            return (CONDTEST, self.expression(s, at), self.expression(at + 1, colon),
                    self.expression(colon + 1, e))
        close = m.get(at)
        if code == CURVED:
            if at != s or close != e - 1:
                raise self.error(at if at != s else close + 1, "an operator expected")
            return (CURVED, self.compound(at + 1, (), close)[0])
        if code == CALL:
            if at - 1 != s or close != e - 1:
                raise self.error(close + 1 if close != e - 1 else s, "an operator expected")
            return (CALL, t[s].text, self.params(at + 1, close))
        if code == NEW:
            close = m[at + 2]
            if at != s or close != e - 1:
                raise self.error(at if at != s else close + 1, "an operator expected")
            return (NEW, t[at + 1].text, self.params(at + 3, close))
        if code == MEMBER:
            if at == s or at + 2 != e:
                raise self.error(at, "an operand expected before '.'" if at == s else "an operator expected")
            return (MEMBER, self.expression(s, at), t[at + 1].text)
        if code == METHOD:
            close = m[at + 2]
            if at == s or close != e - 1:
                raise self.error(at, "an operand expected before '.'" if at == s else "an operator expected")
            return (METHOD, self.expression(s, at), t[at + 1].text, self.params(at + 3, close))
        if code == INDEX:
            if at == s or close != e - 1:
                raise self.error(at, "an operand expected before '['" if at == s else "an operator expected")
            return (INDEX, self.expression(s, at), self.compound(at + 1, (), close)[0])
        if code == FUNCTION:
            if at != s or self.function_end(at) != e:
                raise self.error(at, "an operator expected")
            args, i = self.arguments(at + 1)
            return (FUNCTION, args, self.block(i)[0])
        if e - s != 1:
            raise self.error(s + 1, "an operator expected")
        return (code, t[s].text)


class _Emitter:
    """Writes a parsed script as the SFScript bits (identifiers by index once seen)."""

    def __init__(self, w: BitWriter, identifiers: list[str]):
        self.w = w
        self.ids = list(identifiers)

    def name(self, s: str) -> None:
        b = s.encode("utf-8")
        if b"\0" in b:
            raise ScriptSyntaxError(f"a NUL character in {s!r} cannot be coded")
        self.w.raw_bytes(b + b"\0")

    def ident(self, s: str) -> None:
        w = self.w
        if s in self.ids:
            w.bit(1)
            w.write(self.ids.index(s), bit_size(len(self.ids) - 1))
        else:
            w.bit(0)
            self.name(s)
            self.ids.append(s)

    def names(self, names: list[str]) -> None:
        for n in names:
            self.w.bit(1)
            self.ident(n)
        self.w.bit(0)

    def block(self, b: tuple) -> None:
        if b[0] == "block":
            self.w.bit(1)
            self.statements(b[1])
        else:
            self.w.bit(0)
            self.statement(b)

    def statements(self, stmts: list) -> None:
        for st in stmts:
            self.w.bit(1)
            self.statement(st)
        self.w.bit(0)

    def statement(self, st: tuple) -> None:
        w = self.w
        kind = st[0]
        w.write(STATEMENT_CODES[kind], STATEMENT_BITS)
        if kind == "if":
            self.compound(st[1])
            self.block(st[2])
            w.bit(st[3] is not None)
            if st[3] is not None:
                self.block(st[3])
        elif kind == "for":
            for part in st[1:4]:
                w.bit(part is not None)
                if part is not None:
                    self.compound(part)
            self.block(st[4])
        elif kind == "while":
            self.compound(st[1])
            self.block(st[2])
        elif kind == "return":
            w.bit(st[1] is not None)
            if st[1] is not None:
                self.compound(st[1])
        elif kind == "expression":
            self.compound(st[1])
        elif kind == "switch":
            _, cond, cases, default = st
            self.compound(cond)
            nbits = max(bit_size(v) for v, _ in cases) + 1
            w.write(nbits, 5)
            for k, (v, body) in enumerate(cases):
                w.write(v, nbits)
                w.bit(1)
                self.statements(body)
                w.bit(k + 1 < len(cases))
            w.bit(default is not None)
            if default is not None:
                w.bit(1)
                self.statements(default)

    def compound(self, exprs: list) -> None:
        self.expression(exprs[0])
        for x in exprs[1:]:
            self.w.bit(1)
            self.expression(x)
        self.w.bit(0)

    def params(self, exprs: list) -> None:
        self.w.bit(bool(exprs))
        if exprs:
            self.compound(exprs)

    def expression(self, x: tuple) -> None:
        w = self.w
        code = x[0]
        w.write(code, EXPR_BITS)
        if code in BINARY or code == CONDTEST:
            for sub in x[1:]:
                self.expression(sub)
        elif code in PREFIX or code in (POST_INCREMENT, POST_DECREMENT):
            self.expression(x[1])
        elif code == CURVED:
            self.compound(x[1])
        elif code == STRING:
            self.name(x[1][1:-1])
        elif code == NUMBER:
            self.number(x[1])
        elif code == IDENTIFIER:
            self.ident(x[1])
        elif code in (CALL, NEW):
            self.ident(x[1])
            self.params(x[2])
        elif code == MEMBER:
            self.expression(x[1])
            self.ident(x[2])
        elif code == METHOD:
            self.expression(x[1])
            self.ident(x[2])
            self.params(x[3])
        elif code == INDEX:
            self.expression(x[1])
            self.compound(x[2])
        elif code == BOOLEAN:
            w.bit(x[1].lower() == "true")
        elif code == VAR:
            self.names(x[1])
        elif code == FUNCTION:
            self.names(x[1])
            self.block(x[2])

    def number(self, text: str) -> None:
        w = self.w
        v = _integer(text)
        if v is not None and v < 1 << 31:
            w.bit(1)
            w.write(bit_size(v), 5)
            w.write(v, bit_size(v))
            return
        w.bit(0)                # a real: its characters (an integer past 31 bits, in decimal)
        for c in (str(v) if v is not None else text.replace("+", "")):
            w.write(DIGITS.index(c.upper()), 4)
        w.write(DIGIT_END, 4)


def _integer(text: str) -> int | None:
    """The value of an integer literal (hex, GPAC's octal for a leading 0, decimal); None for a real."""
    if text[:2] in ("0x", "0X"):
        return int(text, 16)
    if any(c in text for c in ".eE"):
        return None
    if len(text) > 1 and text[0] == "0":
        if any(c in "89" for c in text):
            return None
        return int(text, 8)
    return int(text)


def script_bits(w: BitWriter, text: str, identifiers: list[str]) -> None:
    """Write the functions of script ``text`` to ``w`` (the reserved bit, then each function),
    as :func:`~pyafx.formats.bifs.script.script_text` reads them; ``identifiers`` are the
    script's field names (the first identifiers). Raises :class:`ScriptSyntaxError`."""
    lead = len(text) - len(text.lstrip())
    low = text[lead:lead + 12].lower()
    prefix = next((p for p in SCRIPT_PREFIXES if low.startswith(p)), None)
    if prefix is None:
        raise ScriptSyntaxError(f"{text[lead:lead + 40]!r} is not inline script code (javascript:, vrmlscript:, "
                                "ECMAScript:, mpeg4script:) and names no readable script file inside the scene's folder: "
                                "SFScript codes script text only, not a script URL")
    start = lead + len(prefix)
    line = 1 + text.count("\n", 0, start)
    col = start - (text.rfind("\n", 0, start) + 1) + 1
    with recursion_room(MAX_DEPTH * 12 + 2000):
        funcs = _Parser(tokenize(text[start:], line, col)).script()
        out = _Emitter(w, identifiers)
        w.bit(1)        # reserved
        for name, args, body in funcs:
            w.bit(1)
            out.ident(name)
            out.names(args)
            out.block(body)
    w.bit(0)


__all__ = ["ScriptSyntaxError", "script_bits", "tokenize"]
