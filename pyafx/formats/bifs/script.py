r"""The text of a BIFS-coded Script (ISO/IEC 14496-11 §8.7.3, ``SFScript``): functions
coded as a tree of statements and expressions, identifiers by index once seen.

:func:`script_text` decodes the functions of one script back to ECMAScript text,
laid out as GPAC's decoder writes it (one statement per line, one space of indent
per block, ``javascript:`` first), so a decoded scene equals ``MP4Box -bt``'s decode.
pyafx does not run scripts; the text is kept so the scene can be written back.

Examples
--------
>>> from pyafx.formats.bifs.bits import BitReader
>>> # reserved bit; a function "f" with no argument and the body { return 1; }
>>> name_f = "0" + format(ord("f"), "08b") + "00000000"
>>> bits = "0" + "1" + name_f + "0" + "1" + "1" + "011" + "1" + "001010" + "1" + "00001" + "1" + "0" + "0"
>>> bits += "0" * (-len(bits) % 8)
>>> script_text(BitReader(int(bits, 2).to_bytes(len(bits) // 8, "big")), [])
'javascript:\nfunction f() {\n return 1;\n\n}\n\n'
"""

from __future__ import annotations

from pyafx.formats.bifs.bits import BitReader
from pyafx.formats.bifs.script_codes import (BINARY, BOOLEAN, CALL, CONDTEST, CURVED, DIGIT_END, DIGITS,
                                             EXPR_BITS, FUNCTION, IDENTIFIER, INDEX, MEMBER, METHOD, NEW,
                                             NUMBER, POSTFIX, PREFIX, STATEMENT_BITS, STATEMENT_CODES,
                                             STRING, VAR)
from pyafx.formats.bifs.tables import bit_size

MAX_DEPTH = 400


class _Script:
    def __init__(self, r: BitReader, identifiers: list[str]):
        self.r = r
        self.ids = list(identifiers)
        self.out: list[str] = []
        self.indent = 0
        self.depth = 0

    def add(self, s: str) -> None:
        self.out.append(s)

    def line(self) -> None:
        self.out.append("\n")

    def pad(self) -> None:
        self.out.append(" " * self.indent)

    def name(self, what: str) -> str:
        b = bytearray()
        while True:
            c = self.r.read(8, what)
            if not c:
                return b.decode("utf-8", "replace")
            b.append(c)

    def identifier(self) -> None:
        r = self.r
        if r.bit("identifier received"):
            pos = r.pos
            i = r.read(bit_size(len(self.ids) - 1), "identifier index")
            if i >= len(self.ids):
                raise r.error(f"script identifier index {i}: only {len(self.ids)} identifiers so far", pos)
            self.add(self.ids[i])
        else:
            n = self.name("identifier")
            self.ids.append(n)
            self.add(n)

    def arguments(self, is_var: bool) -> None:
        if not is_var:
            self.add("(")
        more = self.r.bit("argument")
        while more:
            self.identifier()
            more = self.r.bit("more arguments")
            if more:
                self.add(",")
        if not is_var:
            self.add(")")

    def block(self, function_body: bool) -> None:
        r = self.r
        if r.bit("compound statement"):
            self.add("{")
            self.indent += 1
            while r.bit("more statements"):
                self.line()
                self.pad()
                self.statement()
            self.indent -= 1
            self.line()
            self.pad()
            self.add("}")
        elif function_body:
            self.add("{")
            self.statement()
            self.add("}")
        else:
            self.statement()

    def statement(self) -> None:
        r = self.r
        self.depth += 1
        if self.depth > MAX_DEPTH:
            raise r.error(f"script statements nested deeper than {MAX_DEPTH}")
        t = r.read(STATEMENT_BITS, "statement type")
        if t == STATEMENT_CODES["if"]:
            self.add("if (")
            self.compound()
            self.add(") ")
            self.block(False)
            if r.bit("has else"):
                self.line()
                self.pad()
                self.add("else ")
                self.block(False)
        elif t == STATEMENT_CODES["for"]:
            self.add("for (")
            self.optional()
            self.add(";")
            self.optional()
            self.add(";")
            self.optional()
            self.add(")")
            self.block(False)
        elif t == STATEMENT_CODES["while"]:
            self.add("while (")
            self.compound()
            self.add(")")
            self.block(False)
        elif t == STATEMENT_CODES["return"]:
            self.add("return")
            if r.bit("has return value"):
                self.add(" ")
                self.compound()
            self.add(";")
            self.line()
        elif t == STATEMENT_CODES["expression"]:
            self.compound()
            self.add(";")
        elif t == STATEMENT_CODES["break"]:
            self.add("break;")
        elif t == STATEMENT_CODES["continue"]:
            self.add("continue;")
        else:           # switch
            self.add("switch (")
            self.compound()
            self.add(")")
            self.add("{")
            self.line()
            nbits = r.read(5, "case value bits")
            while True:
                self.pad()
                self.add("case ")
                self.add(str(r.read(nbits, "case value")))
                self.add(":")
                self.line()
                self.pad()
                self.block(False)
                self.line()
                if not r.bit("more cases"):
                    break
            if r.bit("has default"):
                self.add("default:")
                self.line()
                self.block(False)
            self.add("}")
        self.depth -= 1

    def compound(self) -> None:
        self.expression()
        while self.r.bit("more expressions"):
            self.add(",")
            self.expression()

    def optional(self) -> None:
        if self.r.bit("has expression"):
            self.compound()

    def params(self) -> None:
        more = self.r.bit("parameter")
        while more:
            self.expression()
            more = self.r.bit("more parameters")
            if more:
                self.add(",")

    def expression(self) -> None:
        r = self.r
        self.depth += 1
        if self.depth > MAX_DEPTH:
            raise r.error(f"script expressions nested deeper than {MAX_DEPTH}")
        pos = r.pos
        t = r.read(EXPR_BITS, "expression type")
        if t in BINARY:
            self.expression()
            self.add(BINARY[t])
            self.expression()
        elif t in PREFIX:
            self.add(PREFIX[t])
            self.expression()
        elif t in POSTFIX:
            self.expression()
            self.add(POSTFIX[t])
        elif t == CURVED:
            self.add("(")
            self.compound()
            self.add(")")
        elif t == CONDTEST:
            self.expression()
            self.add(" ? ")
            self.expression()
            self.add(" : ")
            self.expression()
        elif t == STRING:
            self.add("'")
            self.add(self.name("string"))
            self.add("'")
        elif t == NUMBER:
            self.number()
        elif t == IDENTIFIER:
            self.identifier()
        elif t == CALL:
            self.identifier()
            self.add("(")
            self.params()
            self.add(")")
        elif t == NEW:
            self.add("new ")
            self.identifier()
            self.add("(")
            self.params()
            self.add(") ")
        elif t == MEMBER:
            self.expression()
            self.add(".")
            self.identifier()
        elif t == METHOD:
            self.expression()
            self.add(".")
            self.identifier()
            self.add("(")
            self.params()
            self.add(")")
        elif t == INDEX:
            self.expression()
            self.add("[")
            self.compound()
            self.add("]")
        elif t == BOOLEAN:
            self.add("true" if r.bit("boolean") else "false")
        elif t == VAR:
            self.add("var ")
            self.arguments(True)
        elif t == FUNCTION:
            self.add("function ")
            self.arguments(False)
            self.block(True)
        else:
            raise r.error(f"script expression type {t} is not defined (0-50)", pos)
        self.depth -= 1

    def number(self) -> None:
        r = self.r
        if r.bit("integer"):
            self.add(str(r.read(r.read(5, "integer bits"), "integer")))
            return
        while True:
            d = r.read(4, "digit")
            if d == DIGIT_END:
                return
            if d < len(DIGITS):
                self.add(DIGITS[d])


def script_text(r: BitReader, identifiers: list[str]) -> str:
    """The functions of one SFScript after its field declarations (read from ``r``),
    as text; ``identifiers`` are the script's field names (the first identifiers)."""
    s = _Script(r, identifiers)
    r.bit("reserved")
    s.add("javascript:")
    s.line()
    while r.bit("has function"):
        s.add("function ")
        s.identifier()
        s.arguments(False)
        s.add(" ")
        s.block(True)
        s.line()
    s.line()
    return "".join(s.out)


__all__ = ["script_text"]
