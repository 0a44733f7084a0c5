"""GPAC's BT preprocessor: ``#define NAME VALUE``, ``#if`` / ``#else`` / ``#endif``.

GPAC's BT loader works line by line (``gf_bt_check_line``): a line whose first
non-blank characters are ``#`` or ``//`` is a directive or a comment and is dropped;
``#define NAME VALUE`` records VALUE (the rest of the line); ``#if X`` opens a skipped
block when X is ``0`` or names a symbol defined as ``0`` (any other condition reads as
true); ``#else`` flips the innermost skip, ``#endif`` closes it; lines inside a skipped
block are dropped; every other line has each defined NAME replaced by its VALUE wherever
NAME is followed by a blank, ``, [ ] { } ' "`` or the line's end (GPAC does not look at
the character before it), repeatedly until none is left.

:func:`preprocess` gives the text the BT lexer then reads: dropped lines become blank
lines, so line numbers in error messages stay those of the file.
"""

from __future__ import annotations

import re

#: A line the preprocessor acts on: a directive GPAC reads (case-insensitively, as it does).
_DIRECTIVE = re.compile(r"^[ \t]*#(?:define |if |else|endif)", re.I | re.M)
_FOLLOW = " \t\r\n,[]{}'\""
#: Replacement rounds per line before GPAC's loop is taken as not ending (a symbol whose
#: value holds its own name would loop forever in GPAC).
_MAX_ROUNDS = 1000


def preprocess(text: str) -> str:
    """The BT text after GPAC's ``#define`` / ``#if`` handling (unchanged without them).

    Examples
    --------
    >>> print(preprocess("#define S CylinderSensor\\n#if 0\\nBox {}\\n#else\\nS {}\\n#endif\\n"))
    <BLANKLINE>
    <BLANKLINE>
    <BLANKLINE>
    <BLANKLINE>
    CylinderSensor {}
    <BLANKLINE>
    <BLANKLINE>
    """
    if not _DIRECTIVE.search(text):
        return text
    symbols: list[tuple[str, str]] = []
    skip = 0
    out = []
    for line in text.split("\n"):
        body = line.lstrip(" \t")
        if body.startswith("#") or body.startswith("//"):
            low = body.lower()
            if low.startswith("#define ") and not skip:
                rest = body[8:].rstrip("\r\t")
                name, sep, value = rest.partition(" ")
                if sep and value:
                    symbols.append((name, value.lstrip(" \t")))
            elif low.startswith("#if "):
                cond = re.match(r"[^ \t\r]*", body[4:]).group()
                if len(cond) == 1:
                    skip += cond == "0"
                elif cond:
                    value = next((v for n, v in symbols if n[:len(cond)].lower() == cond.lower()), None)
                    skip += value == "0"
            elif low.startswith("#endif"):
                skip -= skip > 0
            elif low.startswith("#else"):
                skip = skip - 1 if skip else 1
            out.append("\r" if line.endswith("\r") else "")
            continue
        if skip:
            out.append("\r" if line.endswith("\r") else "")
            continue
        out.append(_substitute(line, symbols) if symbols else line)
    return "\n".join(out)


def _substitute(line: str, symbols: list[tuple[str, str]]) -> str:
    for _ in range(_MAX_ROUNDS):
        found = False
        for name, value in symbols:
            i = line.find(name)
            if i < 0:
                continue
            end = i + len(name)
            if end < len(line) and line[end] not in _FOLLOW:
                continue
            line = line[:i] + value + line[end:]
            found = True
        if not found:
            return line
    return line
