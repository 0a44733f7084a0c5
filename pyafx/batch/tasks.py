"""One batch task: one input file through the library function its single command
uses (:func:`pyafx.load`, :func:`pyafx.render`, :func:`pyafx.dump`,
:func:`pyafx.check`, :func:`pyafx.pipeline.authoring.make_files`), run on a Dask worker.

A task never raises for a fault of its own input: it returns a record with status
``failed`` and the error message (which names the place, as the single commands'
errors do), so one bad file does not stop the job. Anything else (a bug, a worker that
dies) reaches Dask, which retries the task (``retries``).
"""

from __future__ import annotations

import os
import time
import warnings
from pathlib import Path

from pyafx.base.errors import PyafxError

__all__ = ["run_task", "run_chunk", "check_paths", "worker_info"]


def _load(path: str, allow_outside):
    """The scene, with Python warnings raised while reading joined to ``scene.warnings``
    (as the single commands load it)."""
    from pyafx.formats import load

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        scene = load(path, allow_outside=allow_outside)
    for w in caught:
        msg = str(w.message)
        if msg not in scene.warnings and not issubclass(w.category, DeprecationWarning):
            scene.warnings.append(msg)
    return scene


def _render(inp: str, out: str, opts: dict, allow_outside) -> list[str]:
    from pyafx.pipeline.render_scene import render, save_png

    scene = _load(inp, allow_outside)
    img = render(scene, allow_outside=allow_outside, **opts)
    save_png(out, img)
    return scene.warnings


def _convert(inp: str, out: str, opts: dict, allow_outside) -> list[str]:
    from pyafx.formats import dump, format_from_path
    from pyafx.pipeline import copy_media as media

    scene = _load(inp, allow_outside)
    dump(scene, out, allow_outside=allow_outside, lossy=opts.get("lossy", False))
    if format_from_path(out) == "ply":
        return scene.warnings
    out_dir = Path(out).parent
    lost = media.missing_beside(media.relative_media(scene, allow_outside=allow_outside), out_dir)
    if lost and opts.get("copy_media"):
        media.copy_media(lost, out_dir)
    elif lost:
        first = ", ".join(repr(u) for u, _ in lost[:3]) + (" ..." if len(lost) > 3 else "")
        warnings.warn(f"{out}: {len(lost)} relative URL(s) ({first}) name files beside {inp} that are "
                      f"not beside the output; --copy-media copies them")
    return scene.warnings


class _Invalid(PyafxError):
    """A validated file breaks rules (its record lists them)."""


def _validate(inp: str, out, opts: dict, allow_outside) -> list[str]:
    from pyafx.base.budget import Budget
    from pyafx.scene.validate import check

    scene = _load(inp, allow_outside)
    rep = check(scene, allow_outside=allow_outside, max_memory=Budget.of(opts.get("max_memory")))
    for w in rep.warnings:
        warnings.warn(str(w))
    if rep.errors:
        raise _Invalid(f"{len(rep.errors)} problem(s): " + "; ".join(str(e) for e in rep.errors))
    return scene.warnings


def _dibr_make(inp: str, out: str, opts: dict, allow_outside) -> list[str]:
    from pyafx.pipeline.authoring import make_files

    src = inp if Path(inp).suffix.lower() == ".ply" else _load(inp, allow_outside)
    make_files(src, out, **opts)
    return [] if isinstance(src, str) else src.warnings


#: kind → the function doing one input.
RUNNERS = {"render": _render, "convert": _convert, "validate": _validate, "dibr-make": _dibr_make}


def run_task(kind: str, inp: str, out: str | None, opts: dict, allow_outside=False) -> dict:
    """Do one input; the record for the journal (``status`` ok or failed, warnings,
    error, seconds, and which worker ran it).

    Examples
    --------
    >>> import tempfile, os
    >>> d = tempfile.mkdtemp(); src = os.path.join(d, "a.wrl")
    >>> _ = open(src, "w").write('#VRML V2.0 utf8\\nShape { geometry Box { } }')
    >>> r = run_task("convert", src, os.path.join(d, "a.x3dv"), {})
    >>> r["status"], r["error"], os.path.exists(os.path.join(d, "a.x3dv"))
    ('ok', None, True)
    >>> run_task("validate", os.path.join(d, "missing.bt"), None, {})["status"]
    'failed'
    """
    from pyafx.base.budget import Budget, using

    fn = RUNNERS[kind]
    t0 = time.perf_counter()
    status, error = "ok", None
    scene_warnings: list[str] = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            if out is not None:
                Path(out).parent.mkdir(parents=True, exist_ok=True)
            with using(Budget.of(opts.get("max_memory"))):
                scene_warnings = fn(inp, out, opts, allow_outside)
        except (PyafxError, OSError, MemoryError) as e:    # the input's own fault
            status, error = "failed", str(e) or type(e).__name__
    seen: list[str] = []
    for msg in [str(w.message) for w in caught if not issubclass(w.category, DeprecationWarning)] + \
            list(scene_warnings):
        if msg not in seen:
            seen.append(msg)
    return {"input": inp, "output": out, "status": status, "warnings": seen, "error": error,
            "seconds": round(time.perf_counter() - t0, 4), "worker": worker_name()}


def run_chunk(kind: str, items: list[tuple[str, str | None]], opts: dict, allow_outside=False) -> list[dict]:
    """:func:`run_task` for each ``(input, output)`` of a chunk: one Dask task for many
    small inputs, so the scheduler's cost per task (about a millisecond on a quiet
    machine) does not rival a 10 ms conversion."""
    return [run_task(kind, inp, out, opts, allow_outside) for inp, out in items]


def worker_name() -> str:
    """The Dask worker's address, or the process id outside a worker."""
    try:
        from distributed import get_worker

        return get_worker().address
    except (ImportError, ValueError):
        return f"pid {os.getpid()}"


def check_paths(paths: list[str], out_dir: str | None) -> list[str]:
    """On a worker: the first unreadable input and an unwritable output folder, as
    messages (empty: all fine)."""
    bad = []
    for p in paths:
        if not os.access(p, os.R_OK):
            bad.append(f"cannot read {p}" + ("" if os.path.exists(p) else " (no such file there)"))
            break
    if out_dir is not None:
        probe = Path(out_dir)
        while not probe.exists() and probe != probe.parent:
            probe = probe.parent
        if not os.access(probe, os.W_OK):
            bad.append(f"cannot write the output folder {out_dir} (at {probe})")
    return bad


def worker_info() -> dict:
    """On a worker: where numba caches kernels, and whether any pyafx kernel is cached
    there yet (a first run compiles them, once per worker machine)."""
    env = os.environ.get("NUMBA_CACHE_DIR")
    root = Path(env) if env else Path(__file__).resolve().parents[1]      # the pyafx package
    cached = next(iter(root.rglob("*.nbi")), None) is not None
    return {"cache": str(root), "cached": cached, "pid": os.getpid()}
