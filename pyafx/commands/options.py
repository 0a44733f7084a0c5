"""What every ``pyafx`` subcommand shares, declared once: options (``--allow-outside``
with ``--root``, ``--max-memory``, ``--debug``, ``--time``), scene loading, and how
Python warnings reach the user."""

from __future__ import annotations

import functools
import warnings
from contextlib import contextmanager
from pathlib import Path

import click

__all__ = ["allow_outside_option", "debug_option", "time_option", "max_memory_option", "parents_option",
           "load_scene", "reported_warnings", "folder_rule", "check_output"]


def folder_rule(allow_outside: bool, root: str | None):
    """The ``allow_outside`` value the API takes for ``--allow-outside`` / ``--root DIR``:
    True (any folder), the root folder (that tree), or False (the scene's own folder)."""
    if allow_outside:
        return True
    return Path(root).resolve() if root else False


def allow_outside_option(f):
    """``--root DIR`` and ``--allow-outside``: which files a scene may read. Declared
    once for every command that reads a scene; the command receives one
    ``allow_outside`` argument (:func:`folder_rule`)."""
    @functools.wraps(f)
    def command(*args, allow_outside: bool = False, root: str | None = None, **kwargs):
        return f(*args, allow_outside=folder_rule(allow_outside, root), **kwargs)

    command = click.option(
        "--root", type=click.Path(file_okay=False, exists=True), default=None, metavar="DIR",
        help="The folder tree the scene may read files from (default: the scene's own "
             "folder), e.g. a project folder holding scenes/ and textures/.")(command)
    return click.option(
        "--allow-outside", is_flag=True,
        help="Let the scene read files in any local folder (never the network).")(command)


def max_memory_option(f):
    """``--max-memory SIZE``: the memory budget (:mod:`pyafx.base.budget`), passed as a Budget
    that names this option in its messages, and the default budget of everything the
    command runs (:func:`pyafx.base.budget.using`) until the command ends."""
    def to_budget(ctx, param, value):
        from pyafx.base.budget import Budget, using

        try:
            budget = Budget.of(value, option="--max-memory")
        except ValueError as e:
            raise click.BadParameter(str(e)) from None
        ctx.with_resource(using(budget))
        return budget

    return click.option(
        "--max-memory", "max_memory", default=None, callback=to_budget, metavar="SIZE",
        help="Memory the command may plan to use, e.g. 4G or 512M (default: half of the "
             "memory available). Work over it is refused before it starts.")(f)

#: ``--parents``: create the output file's missing folders (else they are an error).
parents_option = click.option(
    "--parents", is_flag=True,
    help="Create the output's folder (and its parents) when it does not exist.")

#: ``--debug`` (on the group): Python tracebacks instead of one-line errors.
debug_option = click.option("--debug", is_flag=True, help="Show Python tracebacks on errors.")


def time_option(default: float | None = 0.0, help: str = "Scene time in seconds."):
    """``--time SECONDS``, passed to the command as ``time_s``."""
    return click.option("--time", "time_s", default=default, show_default=default is not None,
                        type=float, help=help)


@contextmanager
def reported_warnings(also=None):
    """Collect Python warnings raised inside the block; on success print each distinct
    message once as ``warning: ...`` on stderr (not Python's ``file:line: UserWarning``
    form). ``also`` — a callable returning more messages (e.g. ``scene.warnings``) —
    is merged in, without duplicates."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        yield
    seen: list[str] = []
    for msg in [str(w.message) for w in caught] + list(also() if also else []):
        if msg not in seen:
            seen.append(msg)
            click.echo(f"warning: {msg}", err=True)


def load_scene(path: str, allow_outside=False):
    """Load a scene for a command (errors propagate as PyafxError); with a ``--root``
    folder, the scene itself must lie inside it.

    Python warnings raised while reading (glTF's dropped attributes, ...) are not
    printed here: they join ``scene.warnings`` (once each), which every command
    prints once as ``warning: ...`` (:func:`reported_warnings`)."""
    from pyafx import load
    from pyafx.base.errors import AccessError

    if isinstance(allow_outside, Path):
        try:
            Path(path).resolve().relative_to(allow_outside)
        except ValueError:
            raise AccessError(f"{path}: the scene is not inside --root {allow_outside}") from None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        scene = load(path, allow_outside=allow_outside)
    for w in caught:
        msg = str(w.message)
        if msg not in scene.warnings and not issubclass(w.category, DeprecationWarning):
            scene.warnings.append(msg)
    return scene


def check_output(path: str, parents: bool) -> None:
    """Before any work: the output's folder must exist (a typo would otherwise
    create a stray tree), unless ``--parents`` asks for it to be created."""
    from pathlib import Path

    from pyafx.base.errors import OutputError

    folder = Path(path).parent
    if folder.is_dir():
        return
    if folder.exists():
        raise OutputError(f"cannot write {path}: {folder} is not a folder")
    if not parents:
        raise OutputError(f"cannot write {path}: the folder {folder} does not exist "
                          f"(pass --parents to create it)")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise OutputError(f"cannot create the folder {folder}: {e.strerror or e}") from None
