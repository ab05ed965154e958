"""A real SIGINT / SIGTERM sent to a real `python -m graspcli batch`: clean stop, then --resume."""

from __future__ import annotations

import csv
import io
import os
import signal
import subprocess
import sys

import pytest
from rich.console import Console

from batch_helpers import ROOT, Lines, batch_results, graspcli_process, ok_lines, process_env, write_variants
from graspcli.cli import Environment, run
from graspcli.diff import diff_paths
from graspcli.io.hdf5 import read_result

N = 120  # enough that a batch 250 specs/s fast is still running when the signal comes

pytestmark = pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")


@pytest.fixture(scope="module")
def specs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("signals") / "specs"
    write_variants(folder, N)
    return folder


@pytest.fixture(scope="module")
def uninterrupted(specs, tmp_path_factory):
    out = tmp_path_factory.mktemp("signals") / "reference"
    env = Environment(stdout=Console(file=io.StringIO()), stderr=Console(file=io.StringIO()))
    assert run(["batch", str(specs), "-o", str(out), "--jobs", "2"], env) == 0
    return out


def leftovers(folder) -> list[str]:
    """Temporary or hidden files: what an interrupted write would leave."""
    return sorted(p.name for p in folder.rglob("*") if p.name.startswith(".") or p.name.endswith(".tmp"))


@pytest.mark.parametrize("signum, whole_group, layout", [
    (signal.SIGINT, True, ()), (signal.SIGTERM, False, ()), (signal.SIGTERM, False, ("--per-spec",))],
    ids=["SIGINT to the process group, as Ctrl-C", "SIGTERM to the process, as kill",
         "SIGTERM, a result file per spec"])
def test_a_signal_keeps_finished_results_leaves_no_partial_file_and_resume_finishes_identically(
        specs, uninterrupted, tmp_path, signum, whole_group, layout):
    out = tmp_path / "out"
    proc = graspcli_process("batch", str(specs), "-o", str(out), "--jobs", "2", *layout, start_new_session=True)
    try:
        err = Lines(proc.stderr)
        assert err.wait_for(lambda lines: ok_lines(lines) >= 5, timeout=90), err.lines
        if whole_group:
            os.killpg(proc.pid, signum)  # the workers get it too, as from a terminal
        else:
            proc.send_signal(signum)
        rest = "".join(err.rest(timeout=90))
        code = proc.wait(timeout=90)
        stdout = proc.stdout.read()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert code == 128 + signum, (stdout, rest)
    assert f"interrupted by {signal.Signals(signum).name}" in rest and "--resume" in rest
    assert "Traceback" not in rest
    assert leftovers(out) == []
    if layout:
        done = sorted(p.name for p in out.glob("v*.h5"))
        trees = [read_result(out / name) for name in done]
    else:
        assert not list(out.glob("v*.h5"))
        results = batch_results(out)
        done, trees = sorted(results), [results[name] for name in sorted(results)]
    assert 5 <= len(done) < N  # stopped in the middle
    for tree in trees:
        assert tree.attrs["spec_sha256"]  # each one whole and readable
    with open(out / "summary.csv", newline="") as fh:
        status = {os.path.basename(r["spec"]): r["status"] for r in csv.DictReader(fh)}
    assert len(status) == N
    assert sorted(f"{k[:-5]}.h5" for k, s in status.items() if s == "ok") == done
    assert set(status.values()) == {"ok", "not run"}

    resumed = subprocess.run([sys.executable, "-m", "graspcli", "batch", str(specs), "-o", str(out), "--jobs", "2",
                              "--resume", *layout], cwd=ROOT, env=process_env(), capture_output=True, text=True, timeout=120)
    assert resumed.returncode == 0, resumed.stderr
    assert resumed.stderr.count(" skipped ") == len(done)
    assert f"({len(done)} up to date)" in resumed.stdout
    assert leftovers(out) == []
    reference = uninterrupted
    if layout:  # the summary's output column names per-spec files there
        reference = tmp_path / "reference"
        env = Environment(stdout=Console(file=io.StringIO()), stderr=Console(file=io.StringIO()))
        assert run(["batch", str(specs), "-o", str(reference), "--jobs", "2", *layout], env) == 0
    same = diff_paths(out, reference)
    assert same.same, same.differences[:5]
    assert len(same.files) == N + 1  # every result and summary.h5
