"""Failure reasons for the corpus reports (tools/corpus.py, tools/conformance.py): one line
per exception, and the same line with its places and numbers taken out, so that alike
failures are counted together.

Examples
--------
>>> reason(ValueError("bad\\nmore"))
'ValueError: bad'
>>> construct("ParseError: a.bt:3:4: unknown node type 'Foo'")
"ParseError: unknown node type 'Foo'"
"""

from __future__ import annotations

import re


def reason(exc: BaseException, limit: int = 400) -> str:
    """``Kind: first line of the message``, at most ``limit`` characters."""
    text = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
    return f"{type(exc).__name__}: {text}"[:limit]


def construct(text: str, *, keep_path: bool = False) -> str:
    """A reason with its places (file:line:col, file names, folders, indices, DEF names) and
    numbers taken out. A node path at the head of the message is cut to its last node and
    field unless ``keep_path`` (the conformance matrix, where the path says which part of
    the graph a writer lost).

    Examples
    --------
    >>> construct("ParseError: my scenes/a b.wrl:3:4: expected '}'")
    "ParseError: expected '}'"
    >>> construct("ValidationError: x.wrl:10:2: Group.children[3]/IndexedFaceSet 'A'.coordIndex: 7 >= 4")
    'ValidationError: IndexedFaceSet.coordIndex: N >= N'
    >>> construct("root[0]/Group.children[3]/Shape.geometry: 2 nodes != 3", keep_path=True)
    'Group.children/Shape.geometry: N nodes != N'
    >>> construct("ConversionError: 2 part(s) have no MPEG-4 BT form: Transform 'C'.children/Disk2D")
    'ConversionError: N part(s) have no MPEG-4 BT form: Transform.children/Disk2D'
    """
    kind, sep, rest = text.partition(": ")
    if sep:   # places right after the kind (a file name there may hold blanks)
        text = kind + sep + re.sub(r"^(?:[^:\n]*?:\d+:\d+:\s*)+", "", rest)
    msg = re.sub(r"(?:\S*?:\d+:\d+:\s*)+", "", text)                       # file:line:col
    msg = re.sub(r"(?:(?<=: )|^)[^:\s]*?\.(?:wrl|x3dv|x3d|bt|glb|gltf|xmt|mp4|gz|wrz)\b:?\s*", "", msg)   # a file
    msg = re.sub(r"(?:(?<=[\s'])|^)/\S+/", "…/", msg)                        # folders
    msg = re.sub(r"root\[\d+\]/", "", msg)
    if not keep_path:
        kind, sep, rest = msg.partition(": ")
        head, sep2, tail = rest.partition(": ")
        if sep and sep2 and "." in head and re.fullmatch(r"[\w\[\]/' .-]+", head):
            msg = f"{kind}: {head.split('/')[-1]}: {tail}"
    msg = re.sub(r"\[\d+\]", "", msg)
    msg = re.sub(r"(\b[A-Z]\w*) '[^']*'", r"\1", msg)                      # a node's DEF name
    msg = re.sub(r"(?<![\w-])\d+(\.\d+)?(e[-+]?\d+)?\b", "N", msg)
    msg = re.sub(r"\[[^\]]*\] != \[[^\]]*\]", "[…] != […]", msg)
    msg = re.sub(r"got '[^']*'", "got '…'", msg)
    return msg[:160]
