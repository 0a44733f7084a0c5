"""``pyafx batch`` on a real Dask scheduler: ``dask scheduler`` and two ``dask worker``
processes on 127.0.0.1, started as subprocesses (bounded in time, always stopped).

Known answers: every batch output must be byte-identical to what the serial command
writes for the same input and options; a killed worker must not change that.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from click.testing import CliRunner

from tests.conftest import TESTDATA, require_data

distributed = pytest.importorskip("distributed", reason="pyafx batch needs dask[distributed] (test extra)")

REPO = Path(__file__).resolve().parents[2]
SCENES = TESTDATA / "gpac-bt"
#: Scenes with meshes, MultiTexture and a MorphShape; small renders keep the tests short.
NAMES = ("ifs.bt", "multitex.bt", "morph.bt")
SIZE = "40x40"
STEP_S = 120        # the longest any one command may take


def _env() -> dict:
    env = dict(os.environ, PYTHONPATH=str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    env.pop("DASK_SCHEDULER_ADDRESS", None)
    return env


def _serial(*args: str) -> None:
    """A serial ``pyafx`` command, in process (the reference outputs)."""
    from pyafx.cli.main import main

    res = CliRunner().invoke(main, list(args), catch_exceptions=False, standalone_mode=False)
    assert res.exit_code in (0, None), res.output


def _pyafx(*args: str, env=None, check=True) -> subprocess.CompletedProcess:
    proc = subprocess.run([sys.executable, "-m", "pyafx", *args], cwd=REPO, env=env or _env(),
                          capture_output=True, text=True, timeout=STEP_S)
    if check:
        assert proc.returncode == 0, proc.stdout + proc.stderr
    return proc


class Cluster:
    """A scheduler and worker subprocesses on 127.0.0.1."""

    def __init__(self, folder: Path, n_workers: int = 2):
        self.folder = folder
        self.file = folder / "scheduler.json"
        self.procs: list[subprocess.Popen] = []
        self.workers: list[subprocess.Popen] = []
        self.logs = []
        self.scheduler = self._start("scheduler", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
                                     "--port", "0", "--no-dashboard", "--scheduler-file", str(self.file))
        deadline = time.monotonic() + 60
        while not self.file.exists():
            if time.monotonic() > deadline or self.scheduler.poll() is not None:
                raise RuntimeError("the dask scheduler did not start: " + self.log())
            time.sleep(0.2)
        time.sleep(0.2)
        self.address = json.loads(self.file.read_text())["address"]
        for _ in range(n_workers):
            self.add_worker()
        self.wait_for(n_workers)

    def _start(self, name, module, *args) -> subprocess.Popen:
        log = open(self.folder / f"{name}-{len(self.procs)}.log", "w")
        self.logs.append(log)
        p = subprocess.Popen([sys.executable, "-m", module, *args], cwd=self.folder, env=_env(),
                             stdout=log, stderr=subprocess.STDOUT)
        self.procs.append(p)
        return p

    def add_worker(self) -> None:
        self.workers.append(self._start(
            "worker", "distributed.cli.dask_worker", self.address, "--nthreads", "1", "--no-nanny",
            "--no-dashboard", "--host", "127.0.0.1", "--death-timeout", "60"))

    def n_workers(self) -> int:
        with distributed.Client(self.address, timeout="20s") as c:
            return len(c.scheduler_info()["workers"])

    def wait_for(self, n: int) -> None:
        with distributed.Client(self.address, timeout="20s") as c:
            c.wait_for_workers(n, timeout=STEP_S)

    def kill_worker(self) -> None:
        w = self.workers.pop()
        w.send_signal(signal.SIGKILL)
        w.wait(10)

    def log(self) -> str:
        return "".join(p.read_text()[-2000:] for p in self.folder.glob("*.log"))

    def stop(self) -> None:
        for p in reversed(self.procs):
            if p.poll() is None:
                p.terminate()
        for p in self.procs:
            try:
                p.wait(15)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(5)
        for log in self.logs:
            log.close()


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    # a serial render first: it compiles (or loads) the kernels into the shared
    # cache, so the workers do not each compile them
    ref = tmp_path_factory.mktemp("warm")
    _serial("render", str(require_data(SCENES / "ifs.bt")), "-o", str(ref / "w.png"), "--size", "8x8")
    c = Cluster(tmp_path_factory.mktemp("dask"))
    try:
        yield c
    finally:
        c.stop()


@pytest.fixture(scope="module")
def inputs(tmp_path_factory) -> Path:
    """A few scenes (with the texture multitex.bt names) in a folder of their own."""
    d = tmp_path_factory.mktemp("in")
    for name in NAMES:
        shutil.copy(require_data(SCENES / name), d / name)
    for f in SCENES.glob("*.png"):
        shutil.copy(f, d / f.name)
    return d


def _journal(out: Path) -> dict[str, dict]:
    lines = (out / "pyafx-batch.jsonl").read_text().splitlines()
    recs = [json.loads(l) for l in lines]
    assert len(recs) == len({r["input"] for r in recs}), "one line per input"
    return {Path(r["input"]).name: r for r in recs}


def test_render_identical_to_serial(cluster, inputs, tmp_path):
    out = tmp_path / "out"
    proc = _pyafx("batch", "render", str(inputs / "*.bt"), "-o", str(out), "--size", SIZE,
                  "--scheduler", cluster.address)
    assert "3 ok, 0 failed" in proc.stdout
    assert "numba kernels compile once per worker" in proc.stderr
    recs = _journal(out)
    assert {r["status"] for r in recs.values()} == {"ok"}
    for name in NAMES:
        ref = tmp_path / f"serial-{name}.png"
        _serial("render", str(inputs / name), "-o", str(ref), "--size", SIZE)
        got = out / name.replace(".bt", ".png")
        assert got.read_bytes() == ref.read_bytes(), name
        assert recs[name]["output"] == str(got) and recs[name]["seconds"] > 0
        assert recs[name]["worker"].startswith("tcp://127.0.0.1:")


def test_convert_identical_to_serial_and_resume_does_nothing(cluster, inputs, tmp_path):
    out = tmp_path / "out"
    args = ("batch", "convert", str(inputs / "*.bt"), "-o", str(out), "--to", "x3dv",
            "--scheduler", cluster.address)
    proc = _pyafx(*args)
    assert "3 ok, 0 failed, 0 skipped" in proc.stdout
    for name in NAMES:
        ref = tmp_path / name.replace(".bt", ".x3dv")
        _serial("convert", str(inputs / name), str(ref))
        assert (out / ref.name).read_bytes() == ref.read_bytes(), name
    before = {p.name: p.stat().st_mtime_ns for p in out.iterdir()}
    journal = (out / "pyafx-batch.jsonl").read_text()
    # the second run: nothing to do, so no task runs and no cluster is contacted
    again = _pyafx(*args[:-2], "--scheduler", "tcp://127.0.0.1:9")     # nothing listens there
    assert "0 ok, 0 failed, 3 skipped" in again.stdout
    assert {p.name: p.stat().st_mtime_ns for p in out.iterdir() if p.name != "pyafx-batch.jsonl"} == \
        {k: v for k, v in before.items() if k != "pyafx-batch.jsonl"}
    assert (out / "pyafx-batch.jsonl").read_text() == journal
    # a changed option is new work
    third = _pyafx(*args[:-2], "--lossy", "--scheduler", cluster.address)
    assert "3 ok, 0 failed, 0 skipped" in third.stdout


def test_corrupt_input_recorded_failed_rest_complete(cluster, inputs, tmp_path):
    src = tmp_path / "in"
    shutil.copytree(inputs, src)
    (src / "broken.bt").write_text("Group { children [ Shape { geometry Box { size 1 2 } ")
    out = tmp_path / "out"
    proc = _pyafx("batch", "convert", str(src / "*.bt"), "-o", str(out), "--to", "wrl",
                  "--scheduler", cluster.address, check=False)
    assert proc.returncode == 1
    assert "3 ok, 1 failed" in proc.stdout
    recs = _journal(out)
    bad = recs["broken.bt"]
    assert bad["status"] == "failed" and bad["error"].startswith(str(src / "broken.bt") + ":")
    assert not (out / "broken.wrl").exists()
    assert all(recs[n]["status"] == "ok" and (out / n.replace(".bt", ".wrl")).is_file() for n in NAMES)
    assert not list(out.glob(".*part"))          # atomic writes leave no temporary files


def test_killed_worker_job_completes_identically(cluster, inputs, tmp_path):
    src = tmp_path / "in"
    src.mkdir()
    n = 10
    for k in range(n):                          # one scene, n names: n identical outputs
        shutil.copy(inputs / "morph.bt", src / f"m{k:02d}.bt")
    ref = tmp_path / "serial.png"
    _serial("render", str(src / "m00.bt"), "-o", str(ref), "--size", "96x96", "--supersample", "2")
    out = tmp_path / "out"
    job = subprocess.Popen([sys.executable, "-m", "pyafx", "batch", "render", str(src / "*.bt"), "-o", str(out),
                            "--size", "96x96", "--supersample", "2", "--scheduler", cluster.address],
                           cwd=REPO, env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        journal = out / "pyafx-batch.jsonl"
        deadline = time.monotonic() + STEP_S
        while not (journal.exists() and journal.read_text().count("\n") >= 1):
            assert job.poll() is None and time.monotonic() < deadline, "the job ended before any result"
            time.sleep(0.05)
        cluster.kill_worker()
        done_at_kill = journal.read_text().count("\n")
        stdout, stderr = job.communicate(timeout=STEP_S)
    finally:
        if job.poll() is None:
            job.kill()
            job.wait(10)
        cluster.add_worker()
    assert done_at_kill < n, "the worker was killed after the job had finished"
    assert job.returncode == 0, stdout + stderr
    assert f"{n} ok, 0 failed" in stdout
    for k in range(n):
        assert (out / f"m{k:02d}.png").read_bytes() == ref.read_bytes()
    cluster.wait_for(2)


def test_frames_on_cluster_identical_to_serial_animate(cluster, tmp_path):
    scene = require_data(SCENES / "morph_anim.bt")
    ref, got = tmp_path / "serial.gif", tmp_path / "cluster.gif"
    _serial("animate", str(scene), "-o", str(ref), "--size", "32x32", "--fps", "4", "--duration", "2")
    proc = _pyafx("animate", str(scene), "-o", str(got), "--size", "32x32", "--fps", "4", "--duration", "2",
                  "--frames-on-cluster", "--scheduler", cluster.address)
    assert "(8 frames)" in proc.stdout or "8 rendered" in proc.stdout
    assert got.read_bytes() == ref.read_bytes()


def test_worker_that_cannot_read_an_input_is_named(cluster):
    from pyafx.batch.cluster import BatchError, check_workers

    with distributed.Client(cluster.address, timeout="20s") as c:
        with pytest.raises(BatchError, match=r"worker tcp://127\.0\.0\.1:\d+: cannot read /nonexistent/a\.bt"):
            check_workers(c, ["/nonexistent/a.bt"], None)


def test_local_cluster_default(inputs, tmp_path):
    out = tmp_path / "out"
    proc = _pyafx("batch", "convert", str(inputs / "*.bt"), "-o", str(out), "--to", "wrl")
    assert "3 ok, 0 failed" in proc.stdout
    assert "of a LocalCluster" in proc.stderr
    assert f"on {os.cpu_count()} worker(s)" in proc.stderr
    for name in NAMES:
        ref = tmp_path / name.replace(".bt", ".wrl")
        _serial("convert", str(inputs / name), str(ref))
        assert (out / ref.name).read_bytes() == ref.read_bytes()


def test_dibr_make_and_validate_through_the_api(cluster, inputs, tmp_path):
    from pyafx.batch import run

    ref = tmp_path / "ref"
    ref.mkdir()
    # the serial command first (it also puts the capture kernels in the cache)
    # (the box layout: a .bt and its PNG maps, so the file set is compared too)
    _serial("dibr", "make", str(inputs / "ifs.bt"), "-o", str(ref / "ifs.bt"), "--resolution", "16",
            "--layout", "box")
    out = tmp_path / "out"
    res = run("dibr-make", str(inputs / "ifs.bt"), out, options={"resolution": 16, "layout": "box"},
              scheduler=cluster.address)
    assert res.counts == {"ok": 1}
    made = sorted(p.name for p in out.iterdir() if p.name != "pyafx-batch.jsonl")
    assert made == sorted(p.name for p in ref.iterdir()) and len(made) > 1
    for name in made:
        assert (out / name).read_bytes() == (ref / name).read_bytes(), name

    bad = require_data(TESTDATA / "bifs" / "bad_pointtexture.gpac.bt")
    res = run("validate", [str(bad), str(inputs / "ifs.bt")], tmp_path / "v", scheduler=cluster.address)
    by_name = {Path(r["input"]).name: r for r in res.records}
    assert res.counts == {"ok": 1, "failed": 1} and not res.ok
    assert by_name["ifs.bt"]["status"] == "ok"
    assert "depth array ends early" in by_name["bad_pointtexture.gpac.bt"]["error"]
