"""The first run's notice: "compiling renderer kernels (first run only, about N s)".

pyafx's hot loops are numba kernels compiled on first use and cached on disk
(:mod:`pyafx.base.numba_cache`). A command that is about to call kernels with no cache
entry yet would sit silent for up to a minute; :func:`compile_notice` says why on
stderr first (a spinner on a terminal, one line otherwise). numba compiles lazily,
so a command compiles only the kernels it calls; the notice checks only the kernel
modules the scene needs (:func:`kernel_modules`).
"""

from __future__ import annotations

import importlib
import os
import sys
from contextlib import contextmanager
from typing import Iterable

__all__ = ["MESSAGE", "COMPILE_SECONDS", "kernel_modules", "uncached_kernels", "notice_text", "compile_notice"]

MESSAGE = "compiling renderer kernels (first run only"

#: CPU seconds numba takes to compile each kernel module on its first use, with an
#: empty cache: the rasteriser 10 s, the splatter 8 s and the DIBR sample builder 3 s
#: since the parallel kernels stopped being parfors (issue 25 third session,
#: docs/speed.md: cold mesh / DIBR render 13 / 12 s of process CPU at load 2–3); the
#: mesh shading module as measured before (the lit, textured fused shader alone is
#: 14 s); a PointTexture render adds 8 s and a morph 0.3 s (issue 27); dibr make's
#: capture is estimated from its kernels. A module not listed counts 5 s.
COMPILE_SECONDS = {
    "pyafx.draw.raster": 10, "pyafx.draw.mesh_draw": 9, "pyafx.drawables.texture": 4,
    "pyafx.dibr.samples": 3, "pyafx.draw.splat": 8,
    "pyafx.scene.dibr_rules": 6, "pyafx.morph": 1,
    "pyafx.draw.capture": 8, "pyafx.drawables.texture": 5, "pyafx.dibr.normals": 6,
}

_told = False     # the notice is printed once per process (the demo runs many commands' work)

#: The modules holding the kernels each kind of content calls.
KERNELS = {
    "mesh": ("pyafx.draw.raster", "pyafx.draw.mesh_draw", "pyafx.drawables.texture"),
    "dibr": ("pyafx.dibr.samples", "pyafx.draw.splat"),
    "pointtexture": ("pyafx.scene.dibr_rules",),
    "morph": ("pyafx.morph",),
}


def kernel_modules(scene, *, render: bool = True) -> list[str]:
    """The kernel modules a command on ``scene`` will call: DIBR decoding and splatting
    for DepthImageV2 nodes, PointTexture layout, morph evaluation, and (``render``)
    the rasteriser for Shapes."""
    names = {n.decl.name for n in scene.nodes()}
    mods: list[str] = []
    if "DepthImageV2" in names:
        mods += KERNELS["dibr"] if render else KERNELS["dibr"][:1]
    if "PointTextureV2" in names:
        mods += KERNELS["pointtexture"]
    if "MorphShape" in names:
        mods += KERNELS["morph"]
    if render and names & {"Shape", "MorphShape"}:
        mods += KERNELS["mesh"]
    return list(dict.fromkeys(mods))


def _kernel_indexes(module) -> list[str]:
    """The cache index file of every numba kernel defined in ``module`` (helpers that are
    always inlined into their callers have no cache of their own and are left out)."""
    out = []
    for obj in vars(module).values():
        index = getattr(getattr(getattr(obj, "_cache", None), "_cache_file", None), "_index_path", None)
        if index is not None and getattr(obj, "targetoptions", {}).get("inline") != "always" \
                and getattr(obj, "py_func", None) is not None and obj.py_func.__module__ == module.__name__:
            out.append(index)
    return out


def uncached_kernels(modules: Iterable[str]) -> list[str]:
    """The kernel modules among ``modules`` of which no kernel is cached on disk yet —
    a first run. (A module some of whose kernels are cached has run before; a kernel
    it has not used yet compiles in a few seconds without the notice.)"""
    missing = []
    for name in modules:
        indexes = _kernel_indexes(importlib.import_module(name))
        if indexes and not any(os.path.exists(p) for p in indexes):
            missing.append(name)
    return missing


def notice_text(modules: Iterable[str]) -> str:
    """``compiling renderer kernels (first run only, about N s)`` for the uncached
    ``modules`` (N from :data:`COMPILE_SECONDS`, rounded up to 5 s).

    Examples
    --------
    >>> notice_text(["pyafx.draw.raster", "pyafx.draw.splat"])
    'compiling renderer kernels (first run only, about 20 s)'
    """
    total = sum(COMPILE_SECONDS.get(m, 5) for m in modules)
    return f"{MESSAGE}, about {max(5, -(-total // 5) * 5)} s)"


@contextmanager
def compile_notice(modules: Iterable[str], stream=None):
    """Print :func:`notice_text` on stderr, once per process, before the block runs if
    any kernel of ``modules`` must be compiled (the same line on a terminal or not; a
    spinner follows it on a terminal); silent when all are cached."""
    global _told
    stream = stream if stream is not None else sys.stderr
    missing = [] if _told else uncached_kernels(modules)
    if not missing:
        yield
        return
    _told = True
    print(notice_text(missing), file=stream, flush=True)
    if not stream.isatty():
        yield
        return
    from rich.console import Console

    with Console(file=stream).status("compiling ...", spinner="dots"):
        yield
