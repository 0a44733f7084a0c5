"""The first run's notice: "compiling renderer kernels (first run only)" with a spinner.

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

__all__ = ["MESSAGE", "kernel_modules", "uncached_kernels", "compile_notice"]

MESSAGE = "compiling renderer kernels (first run only)"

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


@contextmanager
def compile_notice(modules: Iterable[str], stream=None):
    """Show :data:`MESSAGE` on stderr while the block runs if any kernel of ``modules``
    must be compiled (a spinner on a terminal, one line otherwise); silent when all
    are cached."""
    stream = stream if stream is not None else sys.stderr
    if not uncached_kernels(modules):
        yield
        return
    if not stream.isatty():
        print(f"{MESSAGE} ...", file=stream, flush=True)
        yield
        return
    from rich.console import Console

    with Console(file=stream).status(MESSAGE, spinner="dots"):
        yield
