"""Cold and warm start of ``pyafx render``: a fresh numba cache, then the same command again.

For a small mesh scene (``ifs.bt``: an IndexedFaceSet) and a small DIBR scene
(``dibr_simple_sphere.bt``: one 64² SimpleTextureV2 with normals), each in its own
empty ``NUMBA_CACHE_DIR``: the first ``pyafx render`` compiles the kernels it uses
(cold), the second loads them from the cache (warm). Baseline measured in the same
run: ``python -c "import pyafx"`` (interpreter and package import, no kernels).

Targets (issue 9): cold ≤ 20 s on the 2-core machine, warm ≤ 1 s.

Warm figures (issue 25) are medians of ``--rounds`` alternating rounds of the
baseline, ``pyafx --help``, ``pyafx info`` of every bundled example (target ≤ 0.5 s)
and the two warm renders, wall and CPU (the CPU figure holds on a loaded machine).

    python -m benchmarks.bench_cold_start [--repeat N] [--rounds 7] [--skip-cold]
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from .common import print_load, record

REPO = Path(__file__).resolve().parents[1]
EXAMPLES = REPO / "pyafx" / "examples"
SCENES = {"mesh (ifs.bt)": EXAMPLES / "ifs.bt", "DIBR (dibr_simple_sphere.bt)": EXAMPLES / "dibr_simple_sphere.bt"}


def probe(scene: str) -> None:
    """Child-process mode (``--probe SCENE``): render ``SCENE`` at 128² in this process and
    print one JSON line of CPU seconds: ``import pyafx``, ``import numba``, numba's CPU
    target initialisation, each kernel's ``Dispatcher.compile`` (own time, without the
    kernels it compiles in turn: with a warm cache the look-up and load of its object
    code, with a cold one its compilation) and the rest of the render."""
    import json

    c0 = time.process_time()
    import pyafx  # noqa: F401
    from pyafx.cli.main import main as cli

    c1 = time.process_time()
    import numba
    from numba.core.dispatcher import Dispatcher
    from numba.core.registry import cpu_target

    c2 = time.process_time()
    cpu_target.target_context.refresh()     # what the first kernel call would pay
    c3 = time.process_time()
    own: dict[str, float] = {}
    stack: list[float] = []                 # children's time of the compiles in progress
    original = Dispatcher.compile

    def timed_compile(self, sig):
        name = f"{self.py_func.__module__.removeprefix('pyafx.')}.{self.py_func.__name__}"
        stack.append(0.0)
        t = time.process_time()
        try:
            return original(self, sig)
        finally:
            dt = time.process_time() - t
            children = stack.pop()
            own[name] = own.get(name, 0.0) + dt - children
            if stack:
                stack[-1] += dt
    Dispatcher.compile = timed_compile
    out = Path(tempfile.mkdtemp()) / "probe.png"
    try:
        cli(["render", scene, "-o", str(out), "--size", "128x128"], standalone_mode=False)
    finally:
        Dispatcher.compile = original
    c4 = time.process_time()
    print(json.dumps({"import pyafx (+ click, the commands)": c1 - c0, "import numba": c2 - c1,
                      "numba CPU target initialisation": c3 - c2, "kernels": own,
                      "rest of the render": (c4 - c3) - sum(own.values()),
                      "numba": numba.__version__}))


def _probe(scene: Path, env: dict) -> dict:
    import json

    r = subprocess.run([sys.executable, "-m", "benchmarks.bench_cold_start", "--probe", str(scene)],
                       cwd=REPO, env=env, capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(f"probe of {scene} failed:\n{r.stderr}")
    return json.loads(r.stdout.strip().splitlines()[-1])


def _print_probe(title: str, pr: dict) -> None:
    print(title)
    for k in ("import pyafx (+ click, the commands)", "import numba", "numba CPU target initialisation"):
        print(f"  {k:64s} {pr[k]:6.2f} s CPU")
    for k, v in sorted(pr["kernels"].items(), key=lambda kv: -kv[1]):
        print(f"  kernel {k:57s} {v:6.2f} s CPU")
    print(f"  {'rest of the render':64s} {pr['rest of the render']:6.2f} s CPU")


def _timed(args: list[str], env: dict) -> tuple[float, float]:
    """(wall seconds, CPU seconds of the child: user + system)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    r = subprocess.run(args, cwd=REPO, env=env, capture_output=True, text=True)
    dt = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if r.returncode != 0:
        raise SystemExit(f"{' '.join(args)} failed:\n{r.stderr}")
    return dt, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def _warm_medians(commands: dict[str, list[str]], env: dict, rounds: int) -> dict[str, tuple[float, float]]:
    """Median (wall, CPU) of each command over ``rounds`` rounds alternating their order."""
    names = list(commands)
    runs: dict[str, list[tuple[float, float]]] = {n: [] for n in names}
    for n in names:                       # warm-up: caches and the page cache
        _timed(commands[n], env)
    for r in range(rounds):
        for n in (names if r % 2 == 0 else names[::-1]):
            runs[n].append(_timed(commands[n], env))
    return {n: (float(np.median([w for w, _ in v])), float(np.median([c for _, c in v])))
            for n, v in runs.items()}


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=1, help="cold/warm pairs per scene (best kept)")
    ap.add_argument("--rounds", type=int, default=7, help="alternating rounds of the warm commands")
    ap.add_argument("--skip-cold", action="store_true", help="warm figures only (cold takes minutes)")
    ap.add_argument("--only", nargs="*", default=None, metavar="TEXT",
                    help="warm commands whose label contains one of these (the baseline always runs)")
    ap.add_argument("--before", metavar="TREE", help="a checkout of an earlier pyafx (the folder holding "
                    "its pyafx/): its warm info and render alternate with ours, as 'before: ...' rows")
    ap.add_argument("--probe", metavar="SCENE", help=argparse.SUPPRESS)  # child mode, see probe()
    ap.add_argument("--no-probe", action="store_true", help="leave out the per-kernel breakdown")
    opts = ap.parse_args(argv)
    if opts.probe:
        probe(opts.probe)
        return {}
    base_env = dict(os.environ, PYTHONPATH=str(REPO))
    la0 = print_load("start")
    res: dict = {}
    with tempfile.TemporaryDirectory() as tmp:
        if not opts.skip_cold:
            print(f"{'scene':32s} {'cold wall s':>11s} {'cold CPU s':>10s}")
            for label, scene in SCENES.items():
                cold = (float("inf"), float("inf"))
                for k in range(opts.repeat):
                    env = dict(base_env, NUMBA_CACHE_DIR=str(Path(tmp) / f"cache-{label[:4]}-{k}"))
                    cmd = [sys.executable, "-m", "pyafx.cli.main", "render", str(scene), "-o",
                           str(Path(tmp) / "out.png"), "--size", "128x128"]
                    cold = min(cold, _timed(cmd, env))
                print(f"{label:32s} {cold[0]:11.1f} {cold[1]:10.1f}")
                res[f"cold {label}"] = {"wall_s": cold[0], "cpu_s": cold[1]}
            if not opts.no_probe:       # where the cold seconds go: compile time per kernel
                for label, scene in SCENES.items():
                    env = dict(base_env, NUMBA_CACHE_DIR=str(Path(tmp) / f"probe-{label[:4]}"))
                    pr = _probe(scene, env)
                    _print_probe(f"cold {label}, in one process (kernel = its compilation):", pr)
                    res[f"cold stages {label}"] = pr
        # warm: the package's own cache (what a user's second run finds)
        py = [sys.executable, "-m", "pyafx.cli.main"]
        cmds = {"baseline: python -c 'import pyafx'": [sys.executable, "-c", "import pyafx"],
                "pyafx --help": py + ["--help"]}
        for label, scene in SCENES.items():
            cmds[f"render {label}"] = py + ["render", str(scene), "-o", str(Path(tmp) / "w.png"),
                                             "--size", "128x128"]
        for f in sorted(EXAMPLES.iterdir()):
            if f.suffix in (".bt", ".mp4", ".glb", ".x3dv", ".wrl", ".x3d"):
                cmds[f"info {f.name}"] = py + ["info", str(f)]
        if opts.only:
            cmds = {n: c for i, (n, c) in enumerate(cmds.items())
                    if i == 0 or any(t in n for t in opts.only)}
        if opts.before:             # the same commands on the earlier tree, in the same rounds
            before_env = [sys.executable, "-c", "import sys; sys.path.insert(0, sys.argv.pop(1)); "
                          "import runpy; sys.argv[0] = 'pyafx'; runpy.run_module('pyafx', run_name='__main__')",
                          str(Path(opts.before).resolve())]
            for n in [n for n in cmds if n.startswith(("render", "info"))]:
                cmds[f"before: {n}"] = before_env + cmds[n][3:]
        med = _warm_medians(cmds, base_env, opts.rounds)
        if not opts.no_probe:           # where the warm second goes (the package's cache)
            for label, scene in SCENES.items():
                runs = [_probe(scene, base_env) for _ in range(3)]
                pr = {k: float(np.median([r[k] for r in runs])) for k in runs[0]
                      if k not in ("kernels", "numba")}
                pr["kernels"] = {k: float(np.median([r["kernels"].get(k, 0.0) for r in runs]))
                                 for k in runs[0]["kernels"]}
                _print_probe(f"warm {label}, in one process (median of 3; kernel = cache look-up "
                             f"and load):", pr)
                res[f"warm stages {label}"] = pr
    base = med["baseline: python -c 'import pyafx'"]
    print(f"warm, median of {opts.rounds} alternating rounds (targets: render <= 1.0 s, info <= 0.5 s)")
    print(f"{'command':44s} {'wall s':>7s} {'CPU s':>6s} {'wall/baseline':>14s}")
    for n, (w, c) in med.items():
        print(f"{n:44s} {w:7.2f} {c:6.2f} {w / base[0]:13.2f}x")
        res[n] = {"wall_s": w, "cpu_s": c, "wall_vs_baseline": w / base[0]}
    print("targets: cold <= 20 s CPU (2 cores), warm render <= 1 s, warm info <= 0.5 s")
    res["load_average_start"], res["load_average_end"] = la0, print_load("end")
    return record("bench_cold_start", **res)


if __name__ == "__main__":
    main()
