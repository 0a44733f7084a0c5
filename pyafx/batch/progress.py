"""The job's terminal display (rich, on stderr): done, failed and running tasks,
throughput and ETA while it runs; a final table of the outcome by status."""

from __future__ import annotations

import time

__all__ = ["Display"]


class Display:
    """A live line while the job runs, then a summary table. ``enabled=False`` prints
    nothing (the API default); on a stream that is no terminal rich prints no live
    bar, only the notes and the table."""

    def __init__(self, total: int, label: str, enabled: bool = True):
        self.total, self.label, self.enabled = total, label, enabled
        self.done = self.failed = self.running = 0
        self.t0 = time.perf_counter()
        self._progress = None
        if enabled:
            from rich.console import Console

            self.console = Console(stderr=True)

    def note(self, text: str) -> None:
        if self.enabled:
            self.console.print(text, markup=False, highlight=False)

    def __enter__(self) -> "Display":
        self.t0 = time.perf_counter()      # throughput counts from the first task, not the cluster start
        if not self.enabled or not self.total:
            return self
        from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn,
                                   TimeElapsedColumn, TimeRemainingColumn)

        self._progress = Progress(
            TextColumn(self.label), BarColumn(), MofNCompleteColumn(),
            TextColumn("[red]{task.fields[failed]} failed[/] {task.fields[running]} running "
                       "{task.fields[rate]}/s"),
            TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn(),
            console=self.console, transient=True)
        self._progress.__enter__()
        self._task = self._progress.add_task(self.label, total=self.total, failed=0, running=0, rate="-")
        return self

    def update(self, *, finished: int = 0, failed: int = 0, running: int | None = None) -> None:
        self.done += finished
        self.failed += failed
        if running is not None:
            self.running = running
        if self._progress is not None:
            dt = time.perf_counter() - self.t0
            self._progress.update(self._task, completed=self.done, failed=self.failed,
                                  running=self.running, rate=f"{self.done / dt:.2f}" if dt > 0 else "-")

    def __exit__(self, *exc) -> None:
        if self._progress is not None:
            self._progress.__exit__(*exc)
            self._progress = None

    def table(self, counts: dict[str, int], seconds: float, failures: list[tuple[str, str]]) -> None:
        """The final table: inputs per status, wall time, throughput; the first failures."""
        if not self.enabled:
            return
        from rich.table import Table

        t = Table(title=f"pyafx batch {self.label}", show_edge=False)
        t.add_column("status")
        t.add_column("inputs", justify="right")
        for status in ("ok", "failed", "skipped"):
            t.add_row(status, str(counts.get(status, 0)))
        ran = counts.get("ok", 0) + counts.get("failed", 0)
        t.add_row("seconds", f"{seconds:.1f}")
        t.add_row("per second", f"{ran / seconds:.2f}" if seconds > 0 else "-")
        self.console.print(t)
        for inp, err in failures[:5]:
            self.console.print(f"failed: {inp}: {err}", markup=False, highlight=False)
        if len(failures) > 5:
            self.console.print(f"... and {len(failures) - 5} more failures (see the journal)")
