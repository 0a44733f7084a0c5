r"""The token table of BIFS-coded Script (ISO/IEC 14496-11 §8.7.3, ``SFScript``), read
both ways: :mod:`~pyafx.formats.bifs.script` decodes the codes to text, and
:mod:`~pyafx.formats.bifs.script_write` tokenises text to the codes.

Statements are coded in 3 bits and expressions in 6; a real number is a run of 4-bit
characters. ``RANK`` is the operator precedence GPAC's encoder splits an expression
with (its own table, kept as it is so that pyafx writes the bits MP4Box writes: an
expression tree is decoded back to the same text whichever operator is the root,
because binary operators are written without parentheses).

Examples
--------
>>> BINARY[35], OPERATOR_CODES["+"], STATEMENT_CODES["switch"]
('+', 35, 7)
>>> DIGITS.index("E"), DIGIT_END
(11, 15)
"""

from __future__ import annotations

STATEMENT_BITS, EXPR_BITS = 3, 6

#: Statement types (3 bits).
STATEMENT_CODES = {"if": 0, "for": 1, "while": 2, "return": 3, "expression": 4, "break": 5,
                   "continue": 6, "switch": 7}

# Expression types (6 bits) that are not operators.
CURVED, CONDTEST, STRING, NUMBER, IDENTIFIER = 0, 8, 9, 10, 11
CALL, NEW, MEMBER, METHOD, INDEX = 12, 13, 14, 15, 16
BOOLEAN, VAR, FUNCTION = 48, 49, 50
NEGATIVE, INCREMENT, DECREMENT, POST_INCREMENT, POST_DECREMENT = 1, 4, 5, 6, 7

#: Binary operators (expression type → the operator), written ``a<op>b``.
BINARY = {17: "=", 18: "+=", 19: "-=", 20: "*=", 21: "/=", 22: "%=", 23: "&=", 24: "|=", 25: "^=",
          26: "<<=", 27: ">>=", 28: ">>>=", 29: "==", 30: "!=", 31: "<", 32: "<=", 33: ">", 34: ">=",
          35: "+", 36: "-", 37: "*", 38: "/", 39: "%", 40: "&&", 41: "||", 42: "&", 43: "|", 44: "^",
          45: "<<", 46: ">>", 47: ">>>"}
#: Prefix and postfix unary operators.
PREFIX = {NEGATIVE: "-", 2: "!", 3: "~", INCREMENT: "++", DECREMENT: "--"}
POSTFIX = {POST_INCREMENT: "++", POST_DECREMENT: "--"}
#: The assignment operators (their left side must be a variable, a member or an element).
ASSIGNMENTS = frozenset(range(17, 29))
#: Binary operator text → expression type (the inverse of ``BINARY``).
OPERATOR_CODES = {op: code for code, op in BINARY.items()}
#: Prefix operator text → expression type (``-`` is NEGATIVE; ``++``/``--`` become the
#: postfix types when they follow their operand).
PREFIX_CODES = {op: code for code, op in PREFIX.items()}

#: Real-number characters (4 bits each, ``DIGIT_END`` ends the number).
DIGITS = "0123456789.E-"
DIGIT_END = 15

#: GPAC's precedence rank of each expression type (higher binds looser); ``RIGHT_RANKS``
#: group to the right (the first operator of the rank is the root), the others to the left.
RANK = {CURVED: 1, NEGATIVE: 2, 2: 2, 3: 2, INCREMENT: 2, DECREMENT: 2, POST_INCREMENT: 2,
        POST_DECREMENT: 2, CONDTEST: 14, STRING: 0, NUMBER: 0, IDENTIFIER: 0, CALL: 1, NEW: 2,
        MEMBER: 1, METHOD: 1, INDEX: 1, 17: 14, 18: 14, 19: 14, 20: 14, 21: 14, 22: 14, 23: 14,
        24: 14, 25: 14, 26: 14, 27: 14, 28: 14, 29: 8, 30: 9, 31: 6, 32: 6, 33: 7, 34: 7, 35: 5,
        36: 5, 37: 3, 38: 3, 39: 3, 40: 13, 41: 14, 42: 10, 43: 12, 44: 11, 45: 5, 46: 6, 47: 6,
        BOOLEAN: 0, VAR: 14, FUNCTION: 0}
RIGHT_RANKS = frozenset({2, 14})

#: Script text prefixes (case-insensitive) that mark inline code.
SCRIPT_PREFIXES = ("javascript:", "vrmlscript:", "ecmascript:", "mpeg4script:")

__all__ = [
                   "ASSIGNMENTS",
                   "BINARY",
                   "DIGITS",
                   "DIGIT_END",
                   "EXPR_BITS",
                   "OPERATOR_CODES",
                   "POSTFIX",
                   "PREFIX",
                   "PREFIX_CODES",
                   "RANK",
                   "RIGHT_RANKS",
                   "SCRIPT_PREFIXES",
                   "STATEMENT_BITS",
                   "STATEMENT_CODES",
]
