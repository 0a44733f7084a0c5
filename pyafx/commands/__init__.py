"""The ``pyafx`` subcommands, one module per command.

A module here defines ``register(main: click.Group) -> None``; list it in
:data:`MODULES`. Options every command shares are declared once in
:mod:`.options`; the helpers behind commands (:mod:`.summary` for ``info``,
:mod:`.demo` and :mod:`.gallery`) live here too.
"""

from __future__ import annotations

import importlib

#: Modules under pyafx.cli.commands that add subcommands.
MODULES: list[str] = ["info", "validate", "convert", "render", "animate", "morph", "dibr", "demo", "view"]


def registrars():
    for name in MODULES:
        mod = importlib.import_module(f"{__name__}.{name}")
        yield mod.register
