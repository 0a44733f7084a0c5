"""Coverage-guided fuzz campaign over every pyafx reader (atheris / libFuzzer).

Usage::

    python tools/fuzz.py [--harness NAME ...] [--seconds S | --runs N] [--jobs J] [--out DIR]
    python tools/fuzz.py --replay NAME FILE...       # run saved inputs (regression, coverage)

Each harness (``tools/fuzz_harnesses.py``) runs in its own process, seeded from
tests/data and the bundled examples, with a dictionary of its format's tokens, a
time limit per input (a hang is more than 5 s) and a memory limit (RLIMIT_AS and
libFuzzer's RSS limit: growing past the budget without pyafx's own budget error is
a bug). Crashing and hanging inputs are saved under ``OUT/NAME/crashes/`` and
minimised; ``OUT/report.json`` and ``OUT/report.md`` give executions, coverage
(libFuzzer's edges and, with ``coverage`` installed, lines of pyafx reached) and the
crashes per harness. ``--jobs`` harnesses run at once (default: the cores).

Only the readers' modules are instrumented (those without numba kernels: atheris
rewrites bytecode, which numba must compile unchanged).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(REPO))

HANG_S = 5
MEMORY_MB = 4096


def _dict_file(tokens, path: Path) -> Path | None:
    if not tokens:
        return None
    lines = []
    for i, t in enumerate(tokens):
        esc = "".join(chr(c) if 32 <= c < 127 and chr(c) not in '"\\' else f"\\x{c:02x}" for c in t)
        lines.append(f'kw{i}="{esc}"')
    path.write_text("\n".join(lines) + "\n")
    return path


def _limit_memory() -> None:
    import resource

    cap = MEMORY_MB * 2**20 * 4          # address space: numba and LLVM reserve far more than they touch
    resource.setrlimit(resource.RLIMIT_AS, (cap, cap))


def worker(name: str, libfuzzer_args: list[str], render: bool) -> None:
    """The process atheris runs in: instrument the readers, then fuzz one harness."""
    import importlib
    import pkgutil

    import atheris

    import pyafx
    from fuzz_harnesses import HARNESSES

    mods, fast = [], []
    for m in pkgutil.walk_packages(pyafx.__path__, "pyafx."):
        if m.name.startswith(("pyafx.view", "pyafx.cli")):
            continue
        spec = importlib.util.find_spec(m.name)
        src = Path(spec.origin).read_text(encoding="utf-8") if spec and spec.origin else ""
        (fast if "numba" in src else mods).append(m.name)
    with atheris.instrument_imports(include=["pyafx"], exclude=fast):
        for name_ in mods + fast:
            importlib.import_module(name_)
    harness = HARNESSES[name]

    def one(data: bytes) -> None:
        harness.run(data, render=render)

    atheris.Setup([sys.argv[0], *libfuzzer_args], one)
    atheris.Fuzz()


def _campaign_one(name: str, out: Path, seconds: float | None, runs: int | None, render: bool) -> dict:
    from fuzz_harnesses import HARNESSES

    h = HARNESSES[name]
    d = out / name
    corpus, crashes = d / "corpus", d / "crashes"
    corpus.mkdir(parents=True, exist_ok=True)
    crashes.mkdir(exist_ok=True)
    seeds = d / "seeds"
    seeds.mkdir(exist_ok=True)
    for i, data in enumerate(h.seed_inputs()):
        (seeds / f"seed{i:03d}{Path(h.filename).suffix}").write_bytes(data)
    args = [str(corpus), str(seeds), f"-timeout={HANG_S}", f"-rss_limit_mb={MEMORY_MB}",
            f"-artifact_prefix={crashes}/", "-print_final_stats=1", "-max_len=262144"]
    if (dic := _dict_file(h.tokens, d / "tokens.dict")) is not None:
        args.append(f"-dict={dic}")
    if seconds:
        args.append(f"-max_total_time={int(seconds)}")
    if runs:
        args.append(f"-runs={runs}")
    cmd = [sys.executable, __file__, "--worker", name, *(["--render"] if render else []), "--", *args]
    t0 = time.time()
    log = d / "fuzz.log"
    with open(log, "w") as f:
        subprocess.run(cmd, stdout=f, stderr=subprocess.STDOUT, preexec_fn=_limit_memory, cwd=REPO)
    text = log.read_text(errors="replace")
    execs = [int(x) for x in re.findall(r"stat::number_of_executed_units:\s*(\d+)", text)]
    cov = [int(x) for x in re.findall(r"\bcov: (\d+)", text)]
    found = sorted(p.name for p in crashes.iterdir() if p.name.startswith(("crash-", "timeout-", "oom-")))
    for c in found:                      # minimise each in place (best effort, bounded)
        subprocess.run([sys.executable, __file__, "--worker", name, "--", "-minimize_crash=1", "-runs=2000",
                        f"-exact_artifact_path={crashes / ('min-' + c)}", str(crashes / c)],
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=600, cwd=REPO)
    return {"harness": name, "executions": execs[-1] if execs else 0, "edges": max(cov) if cov else 0,
            "seconds": round(time.time() - t0, 1), "crashes": found, "corpus": len(list(corpus.iterdir()))}


def replay(name: str, files: list[str], render: bool = True) -> int:
    """Run saved inputs through a harness without atheris; non-zero if any crashes."""
    from fuzz_harnesses import HARNESSES

    bad = 0
    for f in files:
        try:
            HARNESSES[name].run(Path(f).read_bytes(), render=render)
        except Exception as e:       # noqa: BLE001 - a replay reports every kind of crash
            bad += 1
            print(f"{f}: {type(e).__name__}: {e}")
    return 1 if bad else 0


def report(rows: list[dict], out: Path) -> None:
    (out / "report.json").write_text(json.dumps(rows, indent=1))
    md = ["| harness | executions | edges | seconds | corpus | crashes |", "|---|---|---|---|---|---|"]
    for r in rows:
        md.append(f"| {r['harness']} | {r['executions']:,} | {r['edges']} | {r['seconds']} | {r['corpus']} | "
                  f"{', '.join(r['crashes']) or 0} |")
    md.append(f"| **all** | {sum(r['executions'] for r in rows):,} | | | | "
              f"{sum(len(r['crashes']) for r in rows)} |")
    (out / "report.md").write_text("\n".join(md) + "\n")
    print("\n".join(md))


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["--worker"]:
        rest = argv[1:]
        render = "--render" in rest
        rest = [a for a in rest if a != "--render"]
        name, lf = rest[0], rest[rest.index("--") + 1:] if "--" in rest else []
        worker(name, lf, render)
        return 0
    from fuzz_harnesses import HARNESSES

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--harness", action="append", choices=sorted(HARNESSES))
    ap.add_argument("--seconds", type=float, default=None, help="per harness")
    ap.add_argument("--runs", type=int, default=None, help="executions per harness")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--out", default=str(REPO / "fuzz-out"))
    ap.add_argument("--no-render", action="store_true", help="skip the 32x24 render of loaded scenes")
    ap.add_argument("--replay", nargs="+", metavar=("NAME", "FILE"))
    a = ap.parse_args(argv)
    if a.replay:
        return replay(a.replay[0], a.replay[1:], render=not a.no_render)
    if a.seconds is None and a.runs is None:
        ap.error("give --seconds or --runs (the campaign's budget per harness)")
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    names = a.harness or sorted(HARNESSES)
    with ThreadPoolExecutor(max_workers=a.jobs) as pool:
        rows = list(pool.map(lambda n: _campaign_one(n, out, a.seconds, a.runs, not a.no_render), names))
    report(rows, out)
    return 1 if any(r["crashes"] for r in rows) else 0


if __name__ == "__main__":
    sys.exit(main())
