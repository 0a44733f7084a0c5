"""Inline (VRML97 §6.25): the roots of another scene file, drawn in place.

(It reads scene files with the codecs, so it sits above them, beside
:mod:`pyafx.pipeline.prepare` which uses it; formerly ``pyafx.pipeline.inline``.)

The file is found with the scene's folder rule (inside the top scene's folder
tree unless outside access is allowed; never the network) and read with the
codec its extension names. Each file is read once per resolver; a file that
inlines itself (directly or through others) and nesting deeper than
:data:`MAX_INLINE_DEPTH` are refused with an error naming the chain.
"""

from __future__ import annotations

from pathlib import Path

from pyafx.base.errors import AccessError, FormatError, ResourceError
from pyafx.scene.node import Node

#: Inline nesting allowed (file inlines file inlines file …).
MAX_INLINE_DEPTH = 16
#: Files one scene may inline in all.
MAX_INLINE_FILES = 1000


class InlineResolver:
    """``resolver(inline_node) -> list of root nodes`` for :func:`pyafx.scene.traverse.walk`.

    Parameters
    ----------
    base_dir : Path
        The top scene's folder: relative URLs of its Inlines start here, and (unless
        ``allow_outside``) every inlined file must lie in this tree.
    allow_outside : bool
    warn : callable, optional
        Receives one message per Inline that cannot be read (it then draws nothing).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (d / "box.wrl").write_text("#VRML V2.0 utf8\\nShape { geometry Box { } }")
    >>> r = InlineResolver(d)
    >>> [n.type_name for n in r(Node("Inline", url=["box.wrl"]))]
    ['Shape']
    """

    def __init__(self, base_dir, allow_outside: bool = False, warn=None):
        self.root = Path(base_dir or ".").resolve()
        self.allow_outside = allow_outside
        self.warn = warn or (lambda msg: None)
        self._cache: dict[Path, list] = {}
        self._dir_of: dict[int, Path] = {}     # id(root node of an inlined file) → its folder
        self._chain: list[Path] = []

    def _resolve(self, url: str, base: Path) -> Path:
        from pyafx.media.images import resolve_url

        path = resolve_url(url, base, allow_outside=True)
        if self.allow_outside is True:
            return path
        # allow_outside False: the scene's folder tree; a folder (--root DIR): that tree
        tree = self.root if self.allow_outside in (False, None) else Path(self.allow_outside).resolve()
        if not path.resolve().is_relative_to(tree):
            from pyafx.media.images import _outside_hint

            where = f"the scene's folder {tree}" if tree == self.root else f"the allowed tree {tree}"
            raise AccessError(f"Inline URL {url!r} points outside {where}; "
                              f"{_outside_hint(path.resolve(), tree)}")
        return path

    def __call__(self, node: Node) -> list:
        from pyafx import formats

        base = self._dir_of.get(id(node), self.root)
        urls = [str(u) for u in node.get("url")]
        errors = []
        for url in urls:
            try:
                path = self._resolve(url, base).resolve()
            except AccessError as e:
                errors.append(e.message)
                continue
            if not path.is_file():
                errors.append(f"{url!r}: no such file")
                continue
            if path in self._chain:
                raise ResourceError(f"Inline loop: {' -> '.join(p.name for p in self._chain + [path])}")
            if path not in self._cache:
                if len(self._chain) >= MAX_INLINE_DEPTH:
                    raise ResourceError(f"Inlines nested more than {MAX_INLINE_DEPTH} deep: "
                                        f"{' -> '.join(p.name for p in self._chain + [path])}")
                if len(self._cache) >= MAX_INLINE_FILES:
                    raise ResourceError(f"more than {MAX_INLINE_FILES} Inline files")
                try:
                    scene = formats.load(path, allow_outside=self.allow_outside)
                except FormatError as e:
                    errors.append(f"{url!r}: {e.message}")
                    continue
                roots = [r for r in scene.roots if r is not None]
                self._cache[path] = roots
                self._chain.append(path)
                try:
                    self._mark(roots, path.parent)
                finally:
                    self._chain.pop()
            return self._cache[path]
        where = f"{node.location}: " if node.location else ""
        self.warn(f"{where}Inline {node.label()} is not drawn: " + ("; ".join(errors) or "no url"))
        return []

    def _mark(self, roots, folder: Path) -> None:
        """Remember the folder of every Inline inside an inlined file, and check its nesting."""
        stack = list(roots)
        while stack:
            n = stack.pop()
            if n is None:
                continue
            if n.type_name == "Inline":
                self._dir_of[id(n)] = folder
                self(n)      # read now, while the chain is known (loops and depth)
            for _, _, child in n.children_nodes():
                stack.append(child)
