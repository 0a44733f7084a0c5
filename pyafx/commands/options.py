"""What every ``pyafx`` subcommand shares, declared once: options (``--allow-outside``,
``--debug``, ``--time``), scene loading, and how Python warnings reach the user."""

from __future__ import annotations

import warnings
from contextlib import contextmanager

import click

__all__ = ["allow_outside_option", "debug_option", "time_option", "parents_option", "load_scene",
           "reported_warnings", "check_output"]

#: ``--allow-outside``: the one switch for reading files outside the scene's folder tree.
allow_outside_option = click.option(
    "--allow-outside", is_flag=True,
    help="Let the scene read files outside its own folder tree (never the network).")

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


def load_scene(path: str, allow_outside: bool = False):
    """Load a scene for a command (errors propagate as PyafxError).

    Python warnings raised while reading (glTF's dropped attributes, ...) are not
    printed here: they join ``scene.warnings`` (once each), which every command
    prints once as ``warning: ...`` (:func:`reported_warnings`)."""
    from .. import load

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

    from ..errors import OutputError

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
