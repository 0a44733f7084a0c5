"""Run every benchmark: ``python -m benchmarks`` (or ``python -m benchmarks parse splat``).

``--json out.json`` also writes every figure: per benchmark, what it recorded through
:func:`benchmarks.common.record` (or returned as a dict), the lines it printed, the
load average at its start and end, and the machine's core and thread counts.
"""

from __future__ import annotations

import contextlib
import importlib
import io
import json
import pkgutil
import sys
import time
from pathlib import Path

from . import common


class _Tee(io.TextIOBase):
    """Writes to the terminal and keeps a copy (the printed figures go into the JSON)."""

    def __init__(self, out):
        self.out, self.buf = out, io.StringIO()

    def write(self, s):
        self.out.write(s)
        self.buf.write(s)
        return len(s)

    def flush(self):
        self.out.flush()


def _jsonable(v):
    """Numbers, strings, lists and dicts as JSON takes them (numpy scalars become floats)."""
    if isinstance(v, dict):
        return {str(k): _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    if isinstance(v, (str, bool, int, float)) or v is None:
        return v
    try:
        return float(v)
    except (TypeError, ValueError):
        return str(v)


def main(argv: list[str]) -> None:
    json_path = None
    if "--json" in argv:
        i = argv.index("--json")
        if i + 1 >= len(argv):
            raise SystemExit("--json needs a file name")
        json_path = Path(argv[i + 1])
        argv = argv[:i] + argv[i + 2:]
    here = Path(__file__).parent
    names = sorted(m.name for m in pkgutil.iter_modules([str(here)]) if m.name.startswith("bench_"))
    if argv:
        names = [n for n in names if any(a in n for a in argv)]
    report = {"machine": common.machine(), "started": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
              "benchmarks": {}}
    for name in names:
        print(f"\n=== {name} ===", flush=True)
        t0 = time.perf_counter()
        load0 = common.load_average()
        mod = importlib.import_module(f"benchmarks.{name}")
        saved, sys.argv = sys.argv, [name]   # scripts with their own options see none
        tee = _Tee(sys.stdout)
        try:
            with contextlib.redirect_stdout(tee):
                returned = mod.main()
        finally:
            sys.argv = saved
        entry = dict(common.RESULTS.get(name, {}))
        if isinstance(returned, dict):
            entry.update(returned)
        report["benchmarks"][name] = {
            "figures": _jsonable(entry), "load_average_start": load0,
            "load_average_end": common.load_average(), "seconds": time.perf_counter() - t0,
            "printed": tee.buf.getvalue().splitlines()}
        print(f"({name} took {time.perf_counter() - t0:.1f} s)", flush=True)
    if json_path is not None:
        report["machine"]["load_average_end"] = common.load_average()
        tmp = json_path.with_name(json_path.name + ".tmp")
        tmp.write_text(json.dumps(report, indent=2) + "\n")
        tmp.replace(json_path)
        print(f"figures written to {json_path}")


if __name__ == "__main__":
    main(sys.argv[1:])
