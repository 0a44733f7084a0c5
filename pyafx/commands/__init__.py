"""Subcommands of ``pyafx`` beyond the core ones, one module per capability.

A module here defines ``register(main: click.Group) -> None``; list it in
:data:`MODULES`.
"""

from __future__ import annotations

import importlib

#: Modules under pyafx.commands that add subcommands.
MODULES: list[str] = ["render", "morph", "dibr", "view"]


def registrars():
    for name in MODULES:
        mod = importlib.import_module(f"{__name__}.{name}")
        yield mod.register
