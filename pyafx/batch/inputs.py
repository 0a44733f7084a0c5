"""A job's inputs: the files a glob names, and the output path each one gets.

The part of the pattern before its first wildcard is the *base* folder; an input's
output keeps its path below the base (``scenes/a/x.bt`` with ``scenes/**/*.bt`` and
``-o out`` renders ``out/a/x.png``), so files of the same name in different folders
do not collide.
"""

from __future__ import annotations

import glob
from pathlib import Path

from pyafx.base.errors import PyafxError

__all__ = ["expand", "glob_base", "output_for", "KINDS", "OUTPUT_SUFFIX"]

#: The batch kinds and what each writes per input (None: no file, validate only reports).
KINDS = ("render", "convert", "validate", "dibr-make")

#: Output suffix per kind (convert: from ``--to``).
OUTPUT_SUFFIX = {"render": ".png", "dibr-make": ".bt", "validate": None}


def glob_base(pattern: str) -> Path:
    """The folder before the pattern's first wildcard.

    Examples
    --------
    >>> glob_base("scenes/**/*.bt"), glob_base("a/b.bt"), glob_base("*.wrl")
    (PosixPath('scenes'), PosixPath('a'), PosixPath('.'))
    """
    parts = Path(pattern).parts
    static = []
    for p in parts:
        if glob.has_magic(p):
            break
        static.append(p)
    else:
        static = static[:-1]        # no wildcard: the file's own folder
    return Path(*static) if static else Path(".")


def expand(patterns, readable_suffixes) -> tuple[list[tuple[Path, Path]], int]:
    """``[(absolute input, path below its base)]`` for every file the patterns match,
    sorted and without duplicates, and the number of matched files skipped because
    their extension is no scene format pyafx reads (``readable_suffixes``)."""
    from pyafx.formats.scene_text import plain_suffix

    seen: dict[Path, Path] = {}
    skipped = 0
    for pattern in patterns:
        base = glob_base(pattern).resolve()
        for name in sorted(glob.glob(pattern, recursive=True)):
            path = Path(name).resolve()
            if not path.is_file() or path in seen:
                continue
            if plain_suffix(path) not in readable_suffixes:
                skipped += 1
                continue
            seen[path] = path.relative_to(base)
    return list(seen.items()), skipped


def output_for(rel: Path, out_dir: Path, suffix: str | None) -> Path | None:
    """Where the input ``rel`` (below its base) writes: ``out_dir/rel`` with ``suffix``.

    Examples
    --------
    >>> output_for(Path("a/x.wrl"), Path("/out"), ".x3dv")
    PosixPath('/out/a/x.x3dv')
    >>> output_for(Path("x.bt"), Path("/out"), None) is None
    True
    """
    if suffix is None:
        return None
    name = rel.name
    for s in (".gz",):              # x.wrl.gz → x.x3dv
        if name.lower().endswith(s):
            name = name[: -len(s)]
    return out_dir / rel.parent / (Path(name).stem + suffix)


def check_unique(pairs: list[tuple[Path, Path | None]]) -> None:
    """Refuse a job in which two inputs would write the same output, naming both."""
    by_out: dict[Path, Path] = {}
    for inp, out in pairs:
        if out is None:
            continue
        if out in by_out:
            raise PyafxError(f"{by_out[out]} and {inp} would both write {out}; "
                             f"run them as separate jobs or to separate -o folders")
        if out == inp:
            raise PyafxError(f"{inp}: the output would overwrite the input; choose another -o folder")
        by_out[out] = inp
