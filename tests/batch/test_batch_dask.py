"""`graspcli batch --scheduler` against a real `dask scheduler` and `dask worker`s on 127.0.0.1.

The cluster is started by the tests (free ports chosen by the scheduler, bounded waits) and
always stopped. CI installs `.[test]`, which includes dask[distributed]: there a missing dask
is a failure, not a skip.
"""

from __future__ import annotations

import io
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
from rich.console import Console

if os.environ.get("CI"):
    import distributed  # noqa: F401  (the test extra has it: fail loudly when missing)
else:
    pytest.importorskip("distributed")

from batch_helpers import Lines, graspcli_process, ok_lines, process_env, write_variants
from graspcli import batch as batching
from graspcli.cli import Environment, run
from graspcli.diff import diff_paths

N = 80  # enough that the batch is still running when the worker is killed
START_TIMEOUT = 60  # seconds for a scheduler or worker to come up


class Cluster:
    """A dask scheduler and workers as real processes, each with its log file."""

    def __init__(self, folder: Path):
        self.folder = folder
        self.procs: dict[str, subprocess.Popen] = {}
        self.address = ""

    def _start(self, name: str, *args: str) -> subprocess.Popen:
        log = open(self.folder / f"{name}.log", "w")
        proc = subprocess.Popen([sys.executable, "-m", "dask", *args], cwd=self.folder, env=process_env(),
                                stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
        log.close()
        self.procs[name] = proc
        return proc

    def log(self, name: str) -> str:
        return (self.folder / f"{name}.log").read_text()

    def start_scheduler(self) -> None:
        info = self.folder / "scheduler.json"
        proc = self._start("scheduler", "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                           "--scheduler-file", str(info), "--idle-timeout", "300s")
        self._wait(lambda: info.exists() and info.stat().st_size > 0, proc, "scheduler")
        time.sleep(0.2)  # the file is written in one go, but be sure it is complete
        self.address = json.loads(info.read_text())["address"]
        assert self.address.startswith("tcp://127.0.0.1:")

    def start_worker(self, name: str) -> None:
        proc = self._start(name, "worker", self.address, "--name", name, "--nthreads", "1", "--no-nanny",
                           "--no-dashboard", "--host", "127.0.0.1", "--local-directory", str(self.folder / name),
                           "--death-timeout", "60")
        self._wait(lambda: "Registered to:" in self.log(name), proc, name)

    def _wait(self, ready, proc: subprocess.Popen, name: str) -> None:
        deadline = time.monotonic() + START_TIMEOUT
        while not ready():
            if proc.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError(f"dask {name} did not start:\n{self.log(name)}")
            time.sleep(0.1)

    def kill(self, name: str) -> None:
        proc = self.procs.pop(name)
        proc.kill()
        proc.wait(timeout=10)

    def stop(self) -> None:
        for proc in self.procs.values():
            if proc.poll() is None:
                proc.terminate()
        for proc in self.procs.values():
            try:
                proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(timeout=10)
        self.procs.clear()


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    c = Cluster(tmp_path_factory.mktemp("dask"))
    try:
        c.start_scheduler()
        c.start_worker("steady")
        yield c
    finally:
        c.stop()


@pytest.fixture(scope="module")
def specs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("dask-specs") / "specs"
    write_variants(folder, N)
    return folder


@pytest.fixture(scope="module")
def local_reference(specs, tmp_path_factory):
    out = tmp_path_factory.mktemp("dask-ref") / "out"
    env = Environment(stdout=Console(file=io.StringIO()), stderr=Console(file=io.StringIO()))
    assert run(["batch", str(specs), "-o", str(out), "--jobs", "2"], env) == 0
    return out


def leftovers(folder) -> list[str]:
    return sorted(p.name for p in folder.rglob("*") if p.name.startswith(".") or p.name.endswith(".tmp"))


def test_a_batch_on_a_dask_cluster_writes_the_same_results_as_local_workers(cluster, specs, local_reference, tmp_path):
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "graspcli", "batch", str(specs), "-o", str(out),
                           "--scheduler", cluster.address], env=process_env(), capture_output=True, text=True,
                          timeout=180)
    assert proc.returncode == 0, proc.stderr
    assert f"on the Dask cluster at {cluster.address}" in proc.stdout
    assert ok_lines(proc.stderr.splitlines()) == N
    result = diff_paths(out, local_reference)
    assert result.same, result.differences[:5]
    assert len(result.files) == N + 1


def test_a_worker_killed_mid_batch_loses_nothing(cluster, specs, local_reference, tmp_path):
    cluster.start_worker("victim")
    out = tmp_path / "out"
    proc = graspcli_process("batch", str(specs), "-o", str(out), "--scheduler", cluster.address)
    try:
        err = Lines(proc.stderr)
        assert err.wait_for(lambda lines: ok_lines(lines) >= 6, timeout=120), err.lines
        cluster.kill("victim")  # SIGKILL: no goodbye to the scheduler
        at_kill = ok_lines(err.lines)
        lines = err.rest(timeout=120)
        code = proc.wait(timeout=120)
        stdout = proc.stdout.read()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert code == 0, "".join(lines) + stdout
    assert at_kill < N and ok_lines(lines) == N  # killed in the middle, and every spec done
    assert f"{N} specs: {N} ok" in stdout
    assert leftovers(out) == []
    result = diff_paths(out, local_reference)
    assert result.same, result.differences[:5]
    assert len(result.files) == N + 1


def test_an_unreachable_scheduler_is_an_error_before_anything_is_written(tmp_path):
    backend = batching.DaskBackend("tcp://127.0.0.1:9", timeout=1)  # port 9 (discard): nothing listens
    specs = write_variants(tmp_path / "specs", 1)
    with pytest.raises(batching.BatchSetupError, match="cannot reach the Dask scheduler"):
        batching.run_batch(batching.discover([str(specs[0])]), tmp_path / "out", backend)
    assert list((tmp_path / "out").iterdir()) == []


def test_a_point_by_point_sweep_on_the_cluster_equals_the_local_sweep(cluster, tmp_path):
    from conftest import SPECS

    vary = ["--vary", "planar.fingers[0].base[0].tx=0.0249:0.0251:3", "--vary",
            "fingers[*].contact.kappa_object=-50:100:4", "--analyzer", "rolling", "--no-boundary"]
    local, remote = tmp_path / "local.h5", tmp_path / "remote.h5"
    for out, extra in ((local, []), (remote, ["--scheduler", cluster.address])):
        proc = subprocess.run([sys.executable, "-m", "graspcli", "sweep", str(SPECS / "example1.yaml"), *vary,
                               "-o", str(out), *extra], env=process_env(), capture_output=True, text=True,
                              timeout=180)
        assert proc.returncode == 0, proc.stderr
    result = diff_paths(remote, local)
    assert result.same, result.differences[:5]
