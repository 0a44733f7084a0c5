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
#: One numba thread per worker: the campaign runs a worker per core, and a parallel
#: kernel's threads on a loaded machine turn a 32x24 render of 0.2 s into 4 s (a false hang).
_ENV = {**os.environ, "NUMBA_NUM_THREADS": "1"}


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


def signature(err: BaseException) -> str:
    """What makes two crashes the same bug: the exception's type and the innermost pyafx
    line it came from (for a refusal without a place, the line that raised the refusal).

    Examples
    --------
    >>> try:
    ...     int("x")
    ... except ValueError as e:
    ...     signature(e)
    'ValueError at (outside pyafx)'
    """
    import traceback

    from fuzz_harnesses import NoPlace

    kind = type(err).__name__
    if isinstance(err, NoPlace) and err.__cause__ is not None:
        kind, err = f"NoPlace({type(err.__cause__).__name__})", err.__cause__
    where = "(outside pyafx)"
    for fr in traceback.extract_tb(err.__traceback__):
        f = fr.filename.replace("\\", "/")
        if "/pyafx/" in f:
            where = f"{f[f.rindex('/pyafx/') + 1:]}:{fr.lineno}"
    return f"{kind} at {where}"


def worker(name: str, libfuzzer_args: list[str], render: bool, sample: int, crash_dir: Path | None) -> None:
    """The process atheris runs in: instrument the readers, then fuzz one harness.

    With ``crash_dir`` the fuzzer keeps going past a crash: the first input of each
    distinct :func:`signature` is saved there (``crash-SHA1`` and ``crash-SHA1.txt`` with
    the traceback); without it the first crash ends the run (libFuzzer saves and
    minimises it). Loaded inputs go on through the writers and the render when
    ``crc32(input) % sample == 0`` (every one for ``sample`` 1)."""
    import hashlib
    import importlib
    import pkgutil
    import traceback
    import zlib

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
    seen = set()
    if crash_dir is not None:
        seen = {t.read_text(errors="replace").split("\n", 1)[0] for t in crash_dir.glob("crash-*.txt")}

    def one(data: bytes) -> None:
        down = sample <= 1 or zlib.crc32(data) % sample == 0
        if crash_dir is None:
            harness.run(data, render=render, downstream=down)
            return
        try:
            harness.run(data, render=render, downstream=down)
        except Exception as e:       # noqa: BLE001 - every kind of crash is what this records
            sig = signature(e)
            if sig in seen:
                return
            seen.add(sig)
            h = hashlib.sha1(data).hexdigest()
            (crash_dir / f"crash-{h}").write_bytes(data)
            (crash_dir / f"crash-{h}.txt").write_text(sig + "\n\n" + "".join(traceback.format_exception(e)))
            print(f"PYAFX-CRASH {sig}", flush=True)

    extra = {}
    if harness.mutator is not None:
        def mutate(data: bytes, max_size: int, seed: int) -> bytes:
            # half the time the format's own edit (boxes, descriptors, JSON), else libFuzzer's
            out = harness.mutator(data, seed) if seed % 2 else None
            if out is None or len(out) > max_size:
                out = atheris.Mutate(data, max_size)
            return out
        extra["custom_mutator"] = mutate
    atheris.Setup([sys.argv[0], *libfuzzer_args], one, **extra)
    atheris.Fuzz()


def minimise(name: str, data: bytes, sig: str, budget_s: float = 60.0) -> bytes:
    """The smallest input found (delta debugging: drop chunks, halving their size) that
    still crashes with signature ``sig``, in at most ``budget_s`` seconds.

    Examples
    --------
    >>> minimise("vrml", b"#VRML V2.0 utf8\\nShape { }", "nothing")   # no crash: returned as it is
    b'#VRML V2.0 utf8\\nShape { }'
    """
    from fuzz_harnesses import HARNESSES

    h = HARNESSES[name]

    def crashes(d: bytes) -> bool:
        try:
            h.run(d, render=True)
        except Exception as e:       # noqa: BLE001 - any crash may be the one looked for
            return signature(e) == sig
        return False

    if not crashes(data):
        return data
    t0, chunk = time.time(), max(1, len(data) // 2)
    while chunk >= 1 and time.time() - t0 < budget_s:
        i, smaller = 0, False
        while i < len(data) and time.time() - t0 < budget_s:
            cand = data[:i] + data[i + chunk:]
            if cand and crashes(cand):
                data, smaller = cand, True
            else:
                i += chunk
        if not smaller:
            chunk //= 2
    return data


def _minimise_saved(name: str, crashes: Path) -> None:
    """Write ``min-crash-SHA1`` beside every crash the keep-going worker saved."""
    import warnings

    for c in sorted(crashes.glob("crash-*.txt")):
        out = crashes / f"min-{c.stem}"
        if out.exists() or not (crashes / c.stem).exists():
            continue
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            sig = c.read_text(errors="replace").split("\n", 1)[0]
            out.write_bytes(minimise(name, (crashes / c.stem).read_bytes(), sig))


def _triage_hangs(name: str, crashes: Path) -> None:
    """Tell hangs from first compiles: each ``timeout-*`` input runs twice in a fresh
    process (one numba thread); when the second run is under the hang limit, the time went
    to numba compiling a kernel for a signature not seen before (once per machine, then
    cached), and the input is renamed ``compile-stall-*`` with the two times beside it."""
    for t in sorted(crashes.glob("timeout-*")):
        code = (f"import sys, time, warnings; sys.path.insert(0, {str(HERE)!r}); warnings.simplefilter('ignore')\n"
                f"from fuzz_harnesses import HARNESSES\nh = HARNESSES[{name!r}]\n"
                f"d = open({str(t)!r}, 'rb').read()\nts = []\n"
                "for _ in range(2):\n    t0 = time.time()\n    h.run(d)\n    ts.append(time.time() - t0)\n"
                "print(' '.join(f'{x:.2f}' for x in ts))\n")
        try:
            r = subprocess.run([sys.executable, "-c", code], cwd=REPO, env=_ENV, capture_output=True, text=True,
                               timeout=600)
            times = [float(x) for x in r.stdout.split()] if r.returncode == 0 else []
        except (subprocess.TimeoutExpired, ValueError):
            times = []
        if len(times) == 2 and times[1] < HANG_S:
            stall = crashes / ("compile-stall-" + t.name[len("timeout-"):])
            t.rename(stall)
            stall.with_suffix(".txt").write_text(f"first run {times[0]:.2f} s (compiling), second {times[1]:.2f} s\n")


def _executions(text: str) -> int:
    """Executions of one libFuzzer run: its final stats, or its last progress line when
    it was ended by a hang or the memory limit before printing them."""
    stats = re.findall(r"stat::number_of_executed_units:\s*(\d+)", text)
    if stats:
        return int(stats[-1])
    progress = re.findall(r"^#(\d+)\s", text, re.M)
    return int(progress[-1]) if progress else 0


def _campaign_one(name: str, out: Path, seconds: float | None, runs: int | None, render: bool,
                  sample: int = 1, replay_corpus: bool = True) -> dict:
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
    base = [f"-timeout={HANG_S}", f"-rss_limit_mb={MEMORY_MB}", f"-artifact_prefix={crashes}/",
            "-print_final_stats=1", f"-max_len={h.max_len}"]
    if (dic := _dict_file(h.tokens, d / "tokens.dict")) is not None:
        base.append(f"-dict={dic}")
    # the seeds once without atheris: numba compiles (and caches) the kernels they reach,
    # which would otherwise count against the first inputs' hang limit
    seed_list = d / "seed-files.txt"
    seed_list.write_text("\n".join(str(p) for p in sorted(seeds.iterdir())))
    subprocess.run([sys.executable, __file__, "--replay-list", name, str(seed_list), str(d / "seed-replay.txt"),
                    "--no-alarm"],
                   cwd=REPO, env=_ENV, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=3600)
    t0 = time.time()
    total, cov, restarts = 0, [], 0
    log = d / "fuzz.log"
    log.write_text("")
    # A hang or the memory limit ends libFuzzer's process (it saves the input); the
    # campaign goes on in a new one, from the corpus so far, until the budget is spent.
    while restarts < 40:
        left_s = None if seconds is None else seconds - (time.time() - t0)
        left_runs = None if runs is None else runs - total
        if (left_s is not None and left_s < 1) or (left_runs is not None and left_runs <= 0):
            break
        args = [str(corpus), str(seeds), *base]
        if left_s is not None:
            args.append(f"-max_total_time={int(left_s)}")
        if left_runs is not None:
            args.append(f"-runs={left_runs}")
        cmd = [sys.executable, __file__, "--worker", name, *(["--render"] if render else []),
               f"--sample={sample}", f"--keep-going={crashes}", "--", *args]
        with open(d / "run.log", "w") as f:
            rc = subprocess.run(cmd, stdout=f, stderr=subprocess.STDOUT, preexec_fn=_limit_memory, cwd=REPO,
                                env=_ENV).returncode
        text = (d / "run.log").read_text(errors="replace")
        with open(log, "a") as f:
            f.write(text)
        total += _executions(text)
        cov += [int(x) for x in re.findall(r"\bcov: (\d+)", text)]
        if rc == 0:
            break
        restarts += 1
    _triage_hangs(name, crashes)
    found = sorted(p.name for p in crashes.iterdir()
                   if p.name.startswith(("crash-", "timeout-", "oom-")) and p.suffix != ".txt")
    for c in found:                      # minimise what libFuzzer itself caught (hangs, memory)
        if c.startswith(("timeout-", "oom-")) and not (crashes / f"min-{c}").exists():
            subprocess.run([sys.executable, __file__, "--worker", name, "--", "-minimize_crash=1",
                            "-max_total_time=120", f"-timeout={HANG_S}",
                            f"-exact_artifact_path={crashes / ('min-' + c)}", str(crashes / c)],
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=600, cwd=REPO, env=_ENV)
    subprocess.run([sys.executable, __file__, "--minimise", name, str(crashes)], cwd=REPO, env=_ENV,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=3600)
    row = {"harness": name, "executions": total, "edges": max(cov) if cov else 0, "restarts": restarts,
           "compile_stalls": len([p for p in crashes.glob("compile-stall-*") if p.suffix != ".txt"]),
           "seconds": round(time.time() - t0, 1), "crashes": found, "corpus": len(list(corpus.iterdir())),
           "signatures": sorted({(crashes / f"{c}.txt").read_text(errors="replace").split("\n", 1)[0]
                                 for c in found if (crashes / f"{c}.txt").exists()})}
    if replay_corpus:
        row.update(_replay_corpus(name, corpus, d))
    return row


def _replay_corpus(name: str, corpus: Path, d: Path) -> dict:
    """The final corpus (every input that reached new coverage) through the whole pipeline
    -- load, check, every writer, the render -- under coverage.py: the lines of pyafx the
    campaign reached, and any crash in the stages the sampled inputs skipped."""
    files = sorted(str(p) for p in corpus.iterdir() if p.is_file())
    lst = d / "corpus-files.txt"
    lst.write_text("\n".join(files))
    data_file = d / ".coverage"
    env = {**_ENV, "COVERAGE_FILE": str(data_file)}
    subprocess.run([sys.executable, "-m", "coverage", "run", "--source=pyafx", __file__, "--replay-list", name,
                    str(lst), str(d / "replay.txt")], cwd=REPO, env=env, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL, timeout=3600)
    rep = subprocess.run([sys.executable, "-m", "coverage", "json", "-q", "-o", str(d / "coverage.json")],
                         cwd=REPO, env=env, capture_output=True, text=True)
    lines = 0
    if rep.returncode == 0 and (d / "coverage.json").exists():
        lines = json.loads((d / "coverage.json").read_text())["totals"]["covered_lines"]
    bad = (d / "replay.txt").read_text().splitlines() if (d / "replay.txt").exists() else ["replay did not finish"]
    return {"replayed": len(files), "lines": lines, "replay_crashes": bad}


def replay(name: str, files: list[str], render: bool = True, log: Path | None = None,
           hang_s: int | None = HANG_S * 2) -> int:
    """Run saved inputs through a harness without atheris (each under a ``hang_s`` alarm,
    none for None); non-zero if any crashes. With ``log``, one line per distinct crash
    signature goes there."""
    import signal

    from fuzz_harnesses import HARNESSES

    class Hang(Exception):
        pass

    def alarm(*_):
        raise Hang(f"over {HANG_S * 2} s")

    signal.signal(signal.SIGALRM, alarm)
    bad, sigs = 0, {}
    for f in files:
        signal.alarm(hang_s or 0)
        try:
            HARNESSES[name].run(Path(f).read_bytes(), render=render)
        except Exception as e:       # noqa: BLE001 - a replay reports every kind of crash
            bad += 1
            sigs.setdefault(signature(e), f)
            print(f"{f}: {type(e).__name__}: {e}")
        finally:
            signal.alarm(0)
    if log is not None:
        log.write_text("".join(f"{s}: {f}\n" for s, f in sigs.items()))
    return 1 if bad else 0


def report(rows: list[dict], out: Path) -> None:
    (out / "report.json").write_text(json.dumps(rows, indent=1))
    md = ["| harness | executions | edges | lines of pyafx (corpus replay) | seconds | corpus | crashes "
          "(distinct) | replay crashes |", "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        sigs = "; ".join(r.get("signatures", [])) or ", ".join(r["crashes"]) or "0"
        md.append(f"| {r['harness']} | {r['executions']:,} | {r['edges']} | {r.get('lines', '')} | {r['seconds']} | "
                  f"{r['corpus']} | {sigs} | {'; '.join(r.get('replay_crashes', [])) or 0} |")
    md.append(f"| **all** | {sum(r['executions'] for r in rows):,} | | | | | "
              f"{sum(len(r['crashes']) for r in rows)} | {sum(len(r.get('replay_crashes', [])) for r in rows)} |")
    (out / "report.md").write_text("\n".join(md) + "\n")
    print("\n".join(md))


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["--worker"]:
        own = argv[1:argv.index("--")] if "--" in argv else argv[1:]
        lf = argv[argv.index("--") + 1:] if "--" in argv else []
        opts = dict(a[2:].split("=", 1) for a in own if a.startswith("--") and "=" in a)
        worker(own[0], lf, "--render" in own, int(opts.get("sample", 1)),
               Path(opts["keep-going"]) if "keep-going" in opts else None)
        return 0
    if argv[:1] == ["--minimise"]:
        _minimise_saved(argv[1], Path(argv[2]))
        return 0
    if argv[:1] == ["--replay-list"]:
        name, lst, log = argv[1:4]
        return replay(name, Path(lst).read_text().split("\n") if Path(lst).read_text() else [], log=Path(log),
                      hang_s=None if "--no-alarm" in argv else HANG_S * 2)
    from fuzz_harnesses import HARNESSES

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--harness", action="append", choices=sorted(HARNESSES))
    ap.add_argument("--seconds", type=float, default=None, help="per harness")
    ap.add_argument("--runs", type=int, default=None, help="executions per harness")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--out", default=str(REPO / "fuzz-out"))
    ap.add_argument("--no-render", action="store_true", help="skip the 32x24 render of loaded scenes")
    ap.add_argument("--sample", type=int, default=1,
                    help="send 1 in N loaded inputs on through the writers and the render (default every one); "
                         "the final corpus is always replayed through all of them")
    ap.add_argument("--no-replay", action="store_true", help="skip the corpus replay (coverage, full pipeline)")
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
        rows = list(pool.map(lambda n: _campaign_one(n, out, a.seconds, a.runs, not a.no_render, a.sample,
                                                        not a.no_replay), names))
    report(rows, out)
    return 1 if any(r["crashes"] or r.get("replay_crashes") for r in rows) else 0


if __name__ == "__main__":
    sys.exit(main())
