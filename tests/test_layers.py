"""The package's imports go one way (docs/architecture.md, "Layer order").

Every module under ``pyafx/`` is parsed with :mod:`ast`; every ``import`` and
``from ... import`` anywhere in it (module level *and* inside functions, relative
ones resolved against the module's package) is an edge. The test fails on

* an edge from a module to a module of a later layer (an upward import);
* a cycle between modules (function-local imports included);
* a twin in ``pyafx/reference/`` importing a fast (numba) module.

The few deprecation shims that must forward an old name to its new, higher home
are listed in :data:`SHIMS` with the one target each may name; they import it
lazily (inside a module ``__getattr__`` / ``__call__``), so importing the shim
imports nothing above it. Their edges are left out of the cycle check too.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "pyafx"

#: The layer order, bottom first: a module may import its own layer and those before it.
#: A name matches a module and everything below it (``pyafx.scene`` covers
#: ``pyafx.scene.nodes.core``). Keep in step with docs/architecture.md.
LAYERS: list[tuple[str, ...]] = [
    ("pyafx.base.errors", "pyafx.base.io", "pyafx.base.geometry", "pyafx.deprecation", "pyafx.drawables.multitexture_codes",
     "pyafx.base.budget", "pyafx.base.numba_cache"),
    ("pyafx.drawables", "pyafx.drawables.texture", "pyafx.drawables.multitexture_spec"),
    ("pyafx.media.images", "pyafx.media.png", "pyafx.media.video", "pyafx.media.textures"),
    ("pyafx.scene",),
    ("pyafx.morph", "pyafx.dibr", "pyafx.shapes"),
    ("pyafx.formats",),
    ("pyafx.render",),
    ("pyafx.pipeline.prepare", "pyafx.pipeline.inline", "pyafx.pipeline.render_scene", "pyafx.pipeline.animation", "pyafx.pipeline.authoring"),
    ("pyafx.reference",),
    ("pyafx.view", "pyafx.cli.commands", "pyafx.cli.main", "pyafx.cli.commands.summary", "pyafx.cli.commands.demo", "pyafx.examples",
     "pyafx.__main__", "pyafx"),
]

#: The renderer reads drawables, never nodes: what render/ may not import although
#: the order above would allow it (the node layers and the scene codecs).
RENDER_MUST_NOT_IMPORT = ("pyafx.scene", "pyafx.morph", "pyafx.dibr", "pyafx.shapes", "pyafx.formats")

#: Deprecation shims: shim module → the higher modules it may import, lazily (inside
#: a module ``__getattr__`` or ``__call__``), to forward an old name to its new home.
SHIMS: dict[str, set[str]] = {
    "pyafx.render": {"pyafx.pipeline.render_scene"},           # pyafx.render(scene, ...) stays callable
    "pyafx.render.scene": {"pyafx.pipeline.prepare", "pyafx.pipeline.render_scene"},   # old home of render, choose_camera ...
    "pyafx.pipeline.animation": {"pyafx.pipeline.animation"},      # old home of animate / orbit_camera
    "pyafx.shapes.tessellate": {"pyafx.shapes.tessellate"},          # phase-1 moves to shapes/
    "pyafx.shapes.appearance": {"pyafx.shapes.appearance"},
    "pyafx.shapes.drawables_from_nodes": {"pyafx.shapes.drawables_from_nodes"},
    "pyafx.scene.timeline": {"pyafx.morph"},           # morph_at moved to pyafx.morph
    "pyafx.pipeline.inline": {"pyafx.pipeline.inline"},           # Inline reads files with the codecs
    "pyafx.morph": {"pyafx.reference.morph"},          # dense_reference / sparse_reference moved
    "pyafx.reference.raster": {"pyafx.reference.raster"},     # the twins' old home
    "pyafx.reference.splat": {"pyafx.reference.splat"},
    "pyafx.dibr": {"pyafx.pipeline.authoring"},                # pyafx.make_dibr (DIBR authoring, issue 14)
}


def _module_names() -> dict[str, Path]:
    mods = {}
    for p in sorted(PACKAGE.rglob("*.py")):
        parts = list(p.relative_to(PACKAGE.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        mods[".".join(parts)] = p
    return mods


MODULES = _module_names()


def _imports(name: str, path: Path) -> list[tuple[str, int]]:
    """``(imported pyafx module, line)`` for every import statement in the file."""
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(a.name, node.lineno) for a in node.names if a.name.split(".")[0] == "pyafx"]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.split(".")[0] != "pyafx":
                continue
            for a in node.names:      # "from . import render" imports the module pyafx.render
                sub = f"{target}.{a.name}"
                out.append((sub if sub in MODULES else target, node.lineno))
    return out


def _owner(module: str) -> str:
    """The existing module an import names (``pyafx.scene.node.Node`` → ``pyafx.scene.node``)."""
    while module not in MODULES and "." in module:
        module = module.rpartition(".")[0]
    return module


def layer_of(module: str) -> int:
    best, best_len = None, -1
    for k, names in enumerate(LAYERS):
        for n in names:
            if (module == n or module.startswith(n + ".")) and len(n) > best_len:
                best, best_len = k, len(n)
    if best is None:
        raise AssertionError(f"{module} is in no layer: add it to LAYERS and docs/architecture.md")
    return best


EDGES = {(name, _owner(t), line) for name, p in MODULES.items() for t, line in _imports(name, p)}


def _is_shim_edge(src: str, dst: str) -> bool:
    return dst in SHIMS.get(src, ())


def test_every_module_has_a_layer():
    for name in MODULES:
        layer_of(name)


def test_no_import_goes_up():
    bad = [f"{MODULES[s].relative_to(PACKAGE.parent)}:{line}: {s} (layer {layer_of(s)}) imports "
           f"{d} (layer {layer_of(d)})"
           for s, d, line in sorted(EDGES)
           if layer_of(d) > layer_of(s) and not _is_shim_edge(s, d)
           and not (s == "pyafx" or d.startswith(s + "."))]   # a package may import its own modules
    assert not bad, "imports that go up the layer order:\n" + "\n".join(bad)


def test_render_reads_no_nodes():
    bad = [f"{MODULES[s].relative_to(PACKAGE.parent)}:{line}: {s} imports {d}"
           for s, d, line in sorted(EDGES)
           if (s == "pyafx.render" or s.startswith("pyafx.render.")) and not _is_shim_edge(s, d)
           and any(d == n or d.startswith(n + ".") for n in RENDER_MUST_NOT_IMPORT)]
    assert not bad, "the renderer imports node code:\n" + "\n".join(bad)


def test_shims_import_their_targets_lazily():
    """A shim's upward import sits inside a function, so importing the shim imports
    nothing above it (it may still import downward at module level)."""
    for shim, targets in SHIMS.items():
        tree = ast.parse(MODULES[shim].read_text(encoding="utf-8"))
        module_level = {_owner(t) for t, line in _imports(shim, MODULES[shim])
                        if any(getattr(n, "lineno", -1) == line for n in tree.body)}
        for t in targets:
            if layer_of(t) > layer_of(shim):
                assert t not in module_level, f"{shim} imports {t} at import time"


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of two or more modules (Tarjan): the import cycles."""
    index, low, stack, on, comps, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                comps.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return comps


def test_the_cycle_finder_finds_cycles():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []


def test_no_cycles():
    graph: dict[str, set[str]] = {}
    for s, d, _ in EDGES:
        if s != d and not _is_shim_edge(s, d):
            graph.setdefault(s, set()).add(d)
    comps = _cycles(graph)
    assert not comps, "import cycles:\n" + "\n".join(" <-> ".join(c) for c in comps)


def _fast_modules() -> set[str]:
    """Modules that import numba (the compiled kernels)."""
    fast = set()
    for name, p in MODULES.items():
        tree = ast.parse(p.read_text(encoding="utf-8"))
        for n in ast.walk(tree):
            if isinstance(n, ast.Import) and any(a.name.split(".")[0] == "numba" for a in n.names):
                fast.add(name)
            elif isinstance(n, ast.ImportFrom) and (n.module or "").split(".")[0] == "numba":
                fast.add(name)
    return fast


def test_twins_import_no_fast_module():
    fast = _fast_modules()
    assert "pyafx.draw.splat" in fast           # the detector works
    bad = [f"{s} imports {d}" for s, d, _ in sorted(EDGES)
           if s.startswith("pyafx.reference") and d in fast]
    assert not bad, "\n".join(bad)
    assert not any(m.startswith("pyafx.reference") for m in fast), "a twin uses numba"


@pytest.mark.parametrize("src,dst", [("pyafx.scene.node", "pyafx.draw.splat"),
                                     ("pyafx.scene.validate", "pyafx.dibr.decode"),
                                     ("pyafx.media.images", "pyafx.scene.node"),
                                     ("pyafx.draw.raster", "pyafx.pipeline.prepare"),
                                     ("pyafx.drawables", "pyafx.draw.camera")])
def test_the_order_forbids_what_it_should(src, dst):
    assert layer_of(dst) > layer_of(src)


def test_the_scanner_sees_function_local_and_relative_imports():
    # pyafx/dibr/__init__ has a module-level relative import of .decode
    assert ("pyafx.dibr", "pyafx.dibr.decode") in {(s, d) for s, d, _ in EDGES}
    # commands/summary imports pyafx.dibr inside a function only
    assert ("pyafx.cli.commands.summary", "pyafx.dibr") in {(s, d) for s, d, _ in EDGES}


def test_architecture_doc_lists_the_same_layers():
    doc = (PACKAGE.parent / "docs" / "architecture.md").read_text(encoding="utf-8")
    section = doc.split("## Layer order", 1)[1].split("\n## ", 1)[0]
    rows = [line for line in section.splitlines() if line.lstrip().startswith(tuple("0123456789"))]
    assert len(rows) == len(LAYERS), rows
    for row, names in zip(rows, LAYERS):
        for n in names:
            short = n.removeprefix("pyafx.") if n != "pyafx" else "pyafx"
            assert f"`{short}`" in row, (short, row)
