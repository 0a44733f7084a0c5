"""The job's journal ``pyafx-batch.jsonl``: one JSON line per input.

Each line holds ``input``, ``output``, ``status`` (``ok`` or ``failed``),
``warnings``, ``error``, ``seconds``, the ``worker`` that ran it, and the two hashes
that make a re-run resumable: ``input_sha256`` (the input file's bytes) and
``options_sha256`` (the job kind, its options and the pyafx version). Lines are
appended as tasks finish (a job that is killed keeps what it did); when the job ends
the file is rewritten atomically with the last line of each input, so it holds one
line per input.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

__all__ = ["JOURNAL", "file_sha256", "options_sha256", "read", "Journal", "is_done"]

#: The journal's file name in the output folder.
JOURNAL = "pyafx-batch.jsonl"


def file_sha256(path: Path | str) -> str:
    """The SHA-256 of a file's bytes (read in 1 MiB blocks).

    Examples
    --------
    >>> import tempfile, os
    >>> p = os.path.join(tempfile.mkdtemp(), "x"); _ = open(p, "wb").write(b"abc")
    >>> file_sha256(p)[:16]
    'ba7816bf8f01cfea'
    """
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def options_sha256(kind: str, options: dict) -> str:
    """A hash of what decides an output besides the input: kind, options, pyafx version.

    Examples
    --------
    >>> options_sha256("render", {"size": (8, 8)}) == options_sha256("render", {"size": [8, 8]})
    True
    >>> options_sha256("render", {"size": (8, 8)}) == options_sha256("render", {"size": (9, 8)})
    False
    """
    from importlib.metadata import PackageNotFoundError, version

    try:
        v = version("pyafx")
    except PackageNotFoundError:
        v = "unknown"
    text = json.dumps({"kind": kind, "options": options, "pyafx": v}, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def read(path: Path) -> dict[str, dict]:
    """The last record of each input in a journal (none when there is no file; a torn
    last line, from a killed job, is ignored)."""
    out: dict[str, dict] = {}
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        return out
    for line in text.splitlines():
        try:
            rec = json.loads(line)
        except json.JSONDecodeError:
            continue
        if isinstance(rec, dict) and "input" in rec:
            out[rec["input"]] = rec
    return out


def is_done(rec: dict | None, input_sha: str, opts_sha: str) -> bool:
    """Whether an input's earlier record lets a resumed job skip it: ok, same hashes,
    and its output (if it has one) still there."""
    return (rec is not None and rec.get("status") == "ok" and rec.get("input_sha256") == input_sha
            and rec.get("options_sha256") == opts_sha
            and (rec.get("output") is None or Path(rec["output"]).is_file()))


class Journal:
    """Appends records as they arrive; :meth:`close` rewrites the file with one line per
    input (atomically, :func:`pyafx.base.io.atomic_write`)."""

    def __init__(self, path: Path, previous: dict[str, dict]):
        self.path = path
        self.records = dict(previous)
        path.parent.mkdir(parents=True, exist_ok=True)
        self._fh = open(path, "a", encoding="utf-8")

    def add(self, rec: dict) -> None:
        self.records[rec["input"]] = rec
        self._fh.write(json.dumps(rec, sort_keys=False) + "\n")
        self._fh.flush()

    def close(self) -> None:
        from pyafx.base.io import atomic_write

        self._fh.close()
        with atomic_write(self.path) as f:
            for rec in self.records.values():
                f.write(json.dumps(rec) + "\n")
