"""One tokenizer for the VRML97 family (MPEG-4 BT, VRML97, X3D classic).

Tokens are read lazily from a ``str`` with compiled regular expressions; long
numeric lists are not tokenized at all but handed in bulk to numpy (see
:meth:`Lexer.bulk_numbers`), which is what makes large DIBR files fast.
"""

from __future__ import annotations

import bisect
import re
import warnings

import numpy as np

from pyafx.base.errors import Location, ParseError, text_location

# Whitespace, commas (whitespace in VRML) and comments between tokens.
_SKIP = re.compile(r"(?:[ \t\r\n,]+|#[^\n\r]*)*")
# GPAC's BT also takes // to the end of the line as a comment.
_SKIP_BT = re.compile(r"(?:[ \t\r\n,]+|#[^\n\r]*|//[^\n\r]*)*")
# A number token: hex or decimal (one definition, for the token pattern and SF vectors').
_NUMBER = r"[+-]?(?:0[xX][0-9a-fA-F]+|(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)"
_TOKEN = re.compile(r"""
   (?P<punct>[\[\]{}])
  |(?P<string>"(?:[^"\\]|\\.)*")
  |(?P<number>""" + _NUMBER + r""")
  |(?P<ident>[^\x00-\x20"'\#,.\[\]{}\\+\-0-9][^\x00-\x20"'\#,\[\]{}\\]*)
""", re.X)
# GPAC's BT strings: a string ends at the first '"' not preceded by a backslash, and
# only \" is an escape (backslashes stay: scripts keep their "\n").
# GPAC's test files also write a URL between doubled quotes, ""od:20"" (or ""url" with
# one closing quote, which MP4Box reads the same): one string token, its value the URL.
_TOKEN_BT = re.compile(_TOKEN.pattern.replace(r'"(?:[^"\\]|\\.)*"', r'""[^"\s\\]+""?|"(?:\\"|[^"])*"'), re.X)
_UNESCAPE_BT = re.compile(r'\\(")')


def _skip_then_token(skip: re.Pattern, token: re.Pattern) -> re.Pattern:
    """One pattern for the gap and the token after it (one ``match`` call per token).

    The gap is matched inside a lookahead and consumed by a backreference, so it is
    taken whole, as ``skip.match`` alone takes it: a bare ``(?:gap)*`` followed by the
    token would backtrack into a trailing comment when no token follows it and read
    its last letters as one. (Atomic groups would say the same; they need Python 3.11.)
    """
    return re.compile(rf"(?=({skip.pattern}))\1(?:{token.pattern})", re.X)
# Text that np.fromstring can read as whitespace-separated numbers (no comments, no hex).
_PLAIN_NUMBERS = re.compile(r"[0-9eE.+\-\s,]*")
_UNESCAPE = re.compile(r"\\(.)", re.S)

def _numbers_pattern(skip: re.Pattern, k: int) -> str:
    """``k`` (gap, number) pairs, each part matched whole: groups 2, 4 ... are the numbers."""
    gap = skip.pattern.replace("#", r"\#")
    return "".join(rf"(?=({gap}))\{2 * i + 1}(?=({_NUMBER}))\{2 * i + 2}" for i in range(k))


_NEXT = _skip_then_token(re.compile(_SKIP.pattern.replace("#", r"\#")), _TOKEN)
_NEXT_BT = _skip_then_token(re.compile(_SKIP_BT.pattern.replace("#", r"\#")), _TOKEN_BT)

PUNCT, STRING, NUMBER, IDENT, EOF = "punct", "string", "number", "ident", "eof"


class Lexer:
    """Tokens of ``text`` with positions, and bulk numeric reads.

    Parameters
    ----------
    text : str
        The whole file.
    filename : str, optional
        Used in error locations.
    """

    def __init__(self, text: str, filename: str | None = None, gpac_strings: bool = False):
        """``gpac_strings``: GPAC's BT rules for strings and ``//`` comments."""
        self.text = text
        self.filename = filename
        self.gpac_strings = gpac_strings
        self._token = _TOKEN_BT if gpac_strings else _TOKEN
        self._skip = _SKIP_BT if gpac_strings else _SKIP
        self._next = _NEXT_BT if gpac_strings else _NEXT
        self._numbers: dict[int, re.Pattern] = {}
        self.pos = 0
        self._newlines: list[int] | None = None
        self._peeked: tuple[str, str, int, int] | None = None

    # ------------------------------------------------------------- locations
    def location(self, pos: int) -> Location:
        """1-based line and column of character offset ``pos``."""
        nl = self._newlines
        if nl is None:
            nl = self._newlines = [m.start() for m in re.finditer("\n", self.text)]
        line = bisect.bisect_left(nl, pos)
        return text_location(self.filename, line + 1, pos - (nl[line - 1] + 1 if line else 0) + 1)

    def error(self, message: str, pos: int | None = None) -> ParseError:
        return ParseError(message, self.location(self.pos if pos is None else pos))

    # ---------------------------------------------------------------- tokens
    def peek(self) -> tuple[str, str, int]:
        """``(kind, text, start)`` of the next token without consuming it."""
        if self._peeked is None:
            self._peeked = self._scan()
        kind, text, start, _ = self._peeked
        return kind, text, start

    def next(self) -> tuple[str, str, int]:
        """Consume and return the next token."""
        tok = self._peeked
        if tok is None:
            m = self._next.match(self.text, self.pos)
            if m is not None:       # (the common case, inlined: the parser's hottest call)
                kind = m.lastgroup
                self.pos = m.end()
                return kind, m.group(kind), m.start(kind)
            tok = self._scan()
        self._peeked = None
        self.pos = tok[3]
        return tok[0], tok[1], tok[2]

    def _scan(self) -> tuple[str, str, int, int]:
        m = self._next.match(self.text, self.pos)
        if m is not None:
            kind = m.lastgroup
            return kind, m.group(kind), m.start(kind), m.end()
        # no token: the end of the text, or a character no token starts with
        p = self._skip.match(self.text, self.pos).end()
        if p >= len(self.text):
            return EOF, "", p, p
        m = self._token.match(self.text, p)
        if m is None:
            ch = self.text[p]
            raise self.error(f"unexpected character {ch!r}", p)
        return m.lastgroup, m.group(), p, m.end()

    def expect(self, text: str, what: str = "") -> int:
        kind, tok, start = self.next()
        if tok != text or kind not in (PUNCT, IDENT):
            found = "end of file" if kind == EOF else repr(tok)
            raise self.error(f"expected {text!r}{' ' + what if what else ''}, found {found}", start)
        return start

    def at(self, text: str) -> bool:
        kind, tok, _ = self.peek()
        return tok == text and kind in (PUNCT, IDENT)

    def unquote(self, token: str) -> str:
        """The value of a string token (quotes removed, ``\\x`` → ``x``; BT: only ``\\"``)."""
        if self.gpac_strings and token[:2] == '""' and len(token) > 2 and token[2] != '"':
            return token[2:].rstrip('"')        # GPAC's ""url"" form
        return (_UNESCAPE_BT if self.gpac_strings else _UNESCAPE).sub(r"\1", token[1:-1])

    # --------------------------------------------------------- bulk numbers
    def numbers(self, k: int) -> list[float] | None:
        """The next ``k`` tokens as floats when all are numbers, in one regex match (an SF
        vector); None (nothing consumed) lets the caller read them token by token.

        The same tokens as :meth:`next` gives: each gap and each number is matched whole
        (lookahead and backreference, as in the one-token pattern), so no number is cut
        short to let a later one match.

        >>> lex = Lexer("1 -2.5e1, 0x10 ]")
        >>> lex.numbers(3), lex.next()
        ([1.0, -25.0, 16.0], ('punct', ']', 15))
        """
        rx = self._numbers.get(k)
        if rx is None:
            rx = self._numbers[k] = re.compile(_numbers_pattern(self._skip, k), re.X)
        m = rx.match(self.text, self.pos)
        if m is None:
            return None
        self._peeked = None
        self.pos = m.end()
        return [float(int(t, 16)) if "x" in t or "X" in t else float(t) for t in m.groups()[1::2]]

    def bulk_numbers(self, dtype) -> np.ndarray | None:
        """Read ``[ n n n ... ]`` in one numpy call, or return None to let the caller go slow.

        Must be called right after the opening ``[`` was consumed. On success the
        closing ``]`` is consumed too. Lists with comments, hex numbers or any
        oddity return None without moving, so the token-by-token path reports
        exact positions.
        """
        start = self.pos
        end = self.text.find("]", start)
        if end < 0:
            return None
        chunk = self.text[start:end]
        if _PLAIN_NUMBERS.fullmatch(chunk) is None:
            return None
        if "," in chunk:
            chunk = chunk.replace(",", " ")
        if not chunk.strip():
            arr = np.zeros(0, dtype)
        else:
            with warnings.catch_warnings():
                warnings.simplefilter("error")
                try:
                    if np.dtype(dtype).kind in "iu":
                        arr = np.fromstring(chunk, dtype=np.int64, sep=" ")
                    else:
                        arr = np.fromstring(chunk, dtype=np.float64, sep=" ")
                except (DeprecationWarning, ValueError):
                    return None
        self.pos = end + 1
        self._peeked = None
        return arr
