"""GPAC's BT preprocessor directives: ``#define``, ``#if`` / ``#ifdef`` / ``#ifndef``,
``#else`` and ``#endif`` (MP4Box's BT loader obeys them; to VRML they are comments).

``#define NAME text`` replaces the word ``NAME`` by ``text`` in the code after it (not in
strings or comments). ``#if X`` keeps the lines up to its ``#else`` / ``#endif`` when
``X`` is a non-zero integer or a name defined as one; ``#ifdef`` / ``#ifndef`` test that
a name is defined. Lines left out become empty lines, so every place the parser names
is the file's own line and column.

Examples
--------
>>> text, notes = preprocess("#define SIZE 2\\n#if 0\\nBox {}\\n#endif\\nSphere { radius SIZE }\\n")
>>> text
'\\n\\n\\n\\nSphere { radius 2 }\\n'
"""

from __future__ import annotations

import re

#: A directive line, a string (which may span lines), a comment, or a word.
_TOKEN = re.compile(r'^[ \t]*#(define|if|ifdef|ifndef|else|endif)\b[^\n]*'
                    r'|"(?:[^"\\]|\\.)*"?|#[^\n]*|[A-Za-z_][\w]*', re.M | re.S)
_QUICK = re.compile(r"^[ \t]*#(?:define|if|ifdef|ifndef|else|endif)\b", re.M)


def has_directives(text: str) -> bool:
    """Whether ``text`` holds a directive line (a fast test before :func:`preprocess`)."""
    return "#" in text and _QUICK.search(text) is not None


def _truth(expr: str, defines: dict[str, str]) -> bool | None:
    """``#if``'s condition: an integer, or a name defined as one; None when it is neither."""
    expr = defines.get(expr, expr).strip()
    try:
        return int(expr, 0) != 0
    except ValueError:
        return None


def preprocess(text: str, filename: str | None = None) -> tuple[str, list[str]]:
    """The BT text with its directives applied, and notes on what could not be (an
    ``#if`` on a name that is no integer, an unmatched ``#else`` / ``#endif``, an
    unterminated ``#if``), each naming its line."""
    defines: dict[str, str] = {}
    notes: list[str] = []
    # each open #if: (this branch kept, some branch already taken, the enclosing state)
    stack: list[tuple[bool, bool, bool]] = []
    active = True
    out: list[str] = []
    last = 0
    where = filename or "<bt>"

    def line_of(pos: int) -> int:
        return text.count("\n", 0, pos) + 1

    for m in _TOKEN.finditer(text):
        tok = m.group(0)
        kind = m.group(1)
        out.append(text[last:m.start()] if active else "\n" * text.count("\n", last, m.start()))
        last = m.end()
        if kind is None:        # a string, a comment or a word
            if not active:
                out.append("\n" * tok.count("\n"))
            elif tok[0].isalpha() or tok[0] == "_":
                out.append(defines.get(tok, tok))
            else:
                out.append(tok)
            continue
        arg = tok.split(kind, 1)[1].strip()
        if kind == "define":
            if active:
                name, _, value = arg.partition(" ")
                if name:
                    defines[name] = value.strip()
        elif kind in ("if", "ifdef", "ifndef"):
            if kind == "if":
                keep = _truth(arg, defines)
                if keep is None:
                    notes.append(f"{where}:{line_of(m.start())}: #if {arg}: not an integer or a name "
                                 "defined as one; taken as false")
                    keep = False
            else:
                keep = (arg in defines) == (kind == "ifdef")
            stack.append((keep, keep, active))
            active = active and keep
        elif kind == "else":
            if not stack:
                notes.append(f"{where}:{line_of(m.start())}: #else without #if; ignored")
                continue
            _, taken, outer = stack[-1]
            stack[-1] = (not taken, True, outer)
            active = outer and not taken
        else:   # endif
            if not stack:
                notes.append(f"{where}:{line_of(m.start())}: #endif without #if; ignored")
                continue
            active = stack.pop()[2]
    out.append(text[last:] if active else "\n" * text.count("\n", last))
    if stack:
        notes.append(f"{where}: {len(stack)} #if without #endif: the rest of the file is read as "
                     "they leave it")
    return "".join(out), notes
