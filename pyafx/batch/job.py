"""``pyafx.batch.run``: one Dask task per input file, resumable, with a journal."""

from __future__ import annotations

import queue
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterable

from pyafx.batch.cluster import BatchError
from pyafx.batch.inputs import KINDS, OUTPUT_SUFFIX, check_unique, expand, output_for

__all__ = ["run", "BatchResult"]


@dataclass
class BatchResult:
    """What a job did: the record of each of its inputs (skipped ones: their earlier
    record, with ``status`` ``skipped``), counts per status, the journal's path, and
    the wall time."""

    records: list[dict]
    counts: dict[str, int]
    journal: Path
    seconds: float
    skipped_files: int = 0          #: matched files that are no scene format
    notes: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        """True when no input failed."""
        return self.counts.get("failed", 0) == 0


def _suffixes(kind: str) -> set[str]:
    from pyafx.formats.registry import CODECS

    readable = {e for c in CODECS if c.reader for e in c.extensions}
    return readable | {".ply"} if kind == "dibr-make" else readable


def run(kind: str, patterns: str | Iterable[str], out_dir: str | Path | None = None, *,
        options: dict | None = None, to: str | None = None, allow_outside=False,
        scheduler: str | None = None, workers: int | None = None, retries: int = 2,
        resume: bool = True, progress: bool = False, chunk: int | None = None,
        on_record: Callable[[dict], None] | None = None) -> BatchResult:
    """Run ``kind`` (``render``, ``convert``, ``validate``, ``dibr-make``) on every file
    the glob ``patterns`` match, as Dask tasks; write ``out_dir/pyafx-batch.jsonl``.

    Parameters
    ----------
    kind : str
    patterns : str or list of str
        Globs (``**`` spans folders). Files of no scene format pyafx reads are skipped
        (counted in :attr:`BatchResult.skipped_files`).
    out_dir : path
        Where outputs go, keeping each input's path below the pattern's base folder;
        ``validate`` writes only the journal there (default: the current folder).
    options : dict
        The keywords of the library function: :func:`pyafx.render` (``size``,
        ``time_s``, ``quality`` ...); ``convert``: ``lossy``, ``copy_media``;
        ``validate``: ``max_memory``; ``dibr-make``: :func:`pyafx.make_dibr`'s.
    to : str
        ``convert``: the output format (a name or extension: ``x3dv``, ``glb`` ...).
    allow_outside : bool or path
        The folder rule, as everywhere (``--root`` / ``--allow-outside``).
    scheduler : str, optional
        A scheduler address (``tcp://host:8786``); default ``DASK_SCHEDULER_ADDRESS``,
        else a LocalCluster of ``workers`` processes (default one per core).
    retries : int
        Dask re-runs a task whose worker died (or that hit an internal error) this often.
    resume : bool
        Skip inputs whose journal line says ok with the same input hash and options and
        whose output exists. A job with nothing left to do starts no cluster.
    progress : bool
        The rich progress display and final table on stderr.
    chunk : int, optional
        Inputs per Dask task (default: about a quarter of each worker's share, at most
        32, so small conversions do not pay the scheduler's cost each; 1 for renders
        of few inputs).
    on_record : callable, optional
        Called with each record as it arrives.

    Examples
    --------
    >>> import tempfile, os
    >>> d = tempfile.mkdtemp()
    >>> _ = open(os.path.join(d, "a.wrl"), "w").write('#VRML V2.0 utf8\\nShape { geometry Box { } }')
    >>> run("convert", os.path.join(d, "*.wrl"), os.path.join(d, "out"), to="x3dv",
    ...     workers=1).counts        # doctest: +SKIP
    {'ok': 1}
    """
    from pyafx.formats.registry import codec
    from pyafx.batch.journal import JOURNAL, Journal, file_sha256, is_done, options_sha256, read

    t0 = time.perf_counter()
    if kind not in KINDS:
        raise BatchError(f"unknown batch kind {kind!r} (known: {', '.join(KINDS)})")
    opts = dict(options or {})
    if kind == "convert":
        if not to:
            raise BatchError("batch convert needs the output format (--to x3dv, glb, bt ...)")
        c = codec(to)
        if c.writer is None:
            raise BatchError(f"pyafx cannot write {to} files")
        suffix = c.extensions[0]
        opts["to"] = c.name
    else:
        suffix = OUTPUT_SUFFIX[kind]
    if out_dir is None:
        if kind != "validate":
            raise BatchError(f"batch {kind} needs an output folder (-o DIR)")
        out_dir = "."
    out = Path(out_dir).resolve()
    if out.exists() and not out.is_dir():
        raise BatchError(f"cannot write to {out}: it is a file, not a folder")
    pats = [patterns] if isinstance(patterns, (str, Path)) else list(patterns)
    found, skipped_files = expand([str(p) for p in pats], _suffixes(kind))
    if not found:
        raise BatchError(f"no scene file matches {' '.join(map(str, pats))}")
    jobs = [(inp, output_for(rel, out, suffix)) for inp, rel in found]
    check_unique(jobs)

    journal_path = out / JOURNAL
    previous = read(journal_path)
    task_opts = {k: v for k, v in opts.items() if k != "to"}
    # the memory budget decides only whether work is refused, never what it writes
    opts_sha = options_sha256(kind, dict({k: v for k, v in opts.items() if k != "max_memory"},
                                         allow_outside=str(allow_outside)))
    todo, records = [], {}
    for inp, outp in jobs:
        sha = file_sha256(inp)
        rec = previous.get(str(inp))
        if resume and is_done(rec, sha, opts_sha):
            records[str(inp)] = dict(rec, status="skipped")
        else:
            todo.append((str(inp), None if outp is None else str(outp), sha))

    from pyafx.batch.progress import Display

    display = Display(len(todo), kind, enabled=progress)
    notes: list[str] = []

    def note(text: str) -> None:
        notes.append(text)
        display.note(text)

    if skipped_files:
        note(f"{skipped_files} matched file(s) are no scene format pyafx reads; left out")
    if len(records):
        note(f"{len(records)} input(s) already done (same input and options; --no-resume redoes them)")
    if todo:
        out.mkdir(parents=True, exist_ok=True)
        journal = Journal(journal_path, previous)
        try:
            _run_tasks(kind, todo, task_opts, allow_outside, opts_sha, out, journal, records, display, note,
                       scheduler=scheduler, workers=workers, retries=retries, on_record=on_record,
                       chunk=chunk)
        finally:
            journal.close()
    counts: dict[str, int] = {}
    ordered = [records[str(inp)] for inp, _ in jobs if str(inp) in records]
    for rec in ordered:
        counts[rec["status"]] = counts.get(rec["status"], 0) + 1
    seconds = time.perf_counter() - t0
    display.table(counts, seconds, [(r["input"], r["error"]) for r in ordered if r["status"] == "failed"])
    return BatchResult(ordered, counts, journal_path, seconds, skipped_files, notes)


def _run_tasks(kind, todo, opts, allow_outside, opts_sha, out, journal, records, display, note, *,
               scheduler, workers, retries, on_record, chunk) -> None:
    from pyafx.batch.cluster import _need_dask, check_workers, connect, dashboard
    from pyafx.batch.tasks import run_chunk

    _need_dask()
    from distributed import as_completed

    with connect(scheduler, workers, retries) as client:
        info = check_workers(client, [t[0] for t in todo], str(out) if kind != "validate" else None)
        n_workers = len(info)
        where = scheduler or "a LocalCluster"
        note(f"{len(todo)} input(s) on {n_workers} worker(s) of {where}"
             + (f"; dashboard {dashboard(client)}" if dashboard(client) else ""))
        cold = sum(1 for v in info.values() if not v["cached"])
        note("numba kernels compile once per worker on first use, then load from the cache"
             + (f" ({cold} worker(s) have none cached yet: their first tasks compile, about a minute)"
                if cold else " (cached on every worker)"))
        size = chunk or max(1, min(32, len(todo) // (4 * max(1, n_workers))))
        futures = {}
        for start in range(0, len(todo), size):
            part = todo[start:start + size]
            f = client.submit(run_chunk, kind, [(inp, outp) for inp, outp, _ in part], opts, allow_outside,
                              retries=retries, pure=False, key=f"pyafx-{kind}-{part[0][2][:12]}-{start}")
            futures[f.key] = (f, part)
        done_q: queue.Queue = queue.Queue()

        def collect():
            for f in as_completed([v[0] for v in futures.values()]):
                done_q.put(f)
            done_q.put(None)

        threading.Thread(target=collect, daemon=True).start()
        last_poll = 0.0
        with display:
            while True:
                try:
                    f = done_q.get(timeout=0.5)
                except queue.Empty:
                    f = False
                now = time.perf_counter()
                if progress_due := (now - last_poll > 1.0):
                    last_poll = now
                    try:
                        running = sum(len(v) for v in client.processing().values())
                    except Exception:
                        running = None
                if f is None:
                    display.update(running=0)
                    break
                if f is False:
                    if progress_due:
                        display.update(running=running)
                    continue
                _, part = futures.pop(f.key)
                if f.status == "finished":
                    recs = f.result()
                else:
                    exc = f.exception()
                    recs = [{"input": inp, "output": outp, "status": "failed", "warnings": [],
                             "error": f"the task failed {retries + 1} times: {type(exc).__name__}: {exc}",
                             "seconds": None, "worker": None} for inp, outp, _ in part]
                f.release()
                for rec, (inp, _, sha) in zip(recs, part):
                    rec.update(kind=kind, input_sha256=sha, options_sha256=opts_sha)
                    records[inp] = rec
                    journal.add(rec)
                    if on_record is not None:
                        on_record(rec)
                display.update(finished=len(recs), failed=sum(r["status"] == "failed" for r in recs),
                               running=running if progress_due else None)
