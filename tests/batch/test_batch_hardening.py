"""A batch on a hostile machine: the coordinator killed outright, symbolic link loops and
unreadable folders among the specs, an output folder that refuses writes, a full disk under
the summary, temporary files of killed runs. Real processes, signals and file systems."""

from __future__ import annotations

import csv
import io
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
from rich.console import Console

from batch_helpers import EXAMPLE1, INVALID, Lines, batch_results, graspcli_process, ok_lines, write_variants
from fs_helpers import as_unprivileged, fill, small_tmpfs
from proc_helpers import children, linux_only, running
from graspcli import batch as batching
from graspcli.cli import Environment, run
from graspcli.io import atomic


def call(*argv: str):
    env = Environment(stdout=Console(file=io.StringIO(), width=200, color_system=None),
                      stderr=Console(file=io.StringIO(), width=200, color_system=None))
    code = run(list(argv), env)
    return code, env.stdout.file.getvalue(), env.stderr.file.getvalue()


@linux_only
def test_workers_exit_by_themselves_when_the_coordinator_is_killed(tmp_path):
    specs = tmp_path / "specs"
    write_variants(specs, 200)  # still running when the coordinator is killed (batches are fast)
    proc = graspcli_process("batch", str(specs), "-o", str(tmp_path / "out"), "--jobs", "2",
                            start_new_session=True)
    workers: list[int] = []
    try:
        err = Lines(proc.stderr)
        assert err.wait_for(lambda lines: ok_lines(lines) >= 3, timeout=90), err.lines
        workers = children(proc.pid)
        assert len(workers) >= 2, workers
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
        deadline = time.monotonic() + 3.0
        while any(running(w) for w in workers) and time.monotonic() < deadline:
            time.sleep(0.05)
        left = [w for w in workers if running(w)]
        assert left == [], f"workers {left} outlived the coordinator by 3 s"
        # nobody holds the batch's output pipes any more: a reader sees their end at once
        t0 = time.monotonic()
        err.rest(timeout=5)
        proc.stdout.read()
        assert time.monotonic() - t0 < 5
    finally:
        for w in workers:  # only the workers this test's batch started
            if running(w):
                os.kill(w, signal.SIGKILL)
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_a_symbolic_link_loop_is_one_invalid_entry_and_the_others_are_analyzed(tmp_path):
    specs = tmp_path / "specs"
    write_variants(specs, 2)
    (specs / "self.yaml").symlink_to("self.yaml")
    code, out, err = call("batch", str(specs), "-o", str(tmp_path / "out"), "--jobs", "1")
    assert code == 2, out + err
    assert "internal error" not in out + err
    assert "self.yaml" in out and "symbolic links" in out
    assert sorted(batch_results(tmp_path / "out")) == ["v000.h5", "v001.h5"]
    with open(tmp_path / "out" / "summary.csv", newline="") as fh:
        status = {Path(r["spec"]).name: r["status"] for r in csv.DictReader(fh)}
    assert status == {"self.yaml": "invalid", "v000.yaml": "ok", "v001.yaml": "ok"}


def test_an_unreadable_subfolder_is_reported_with_its_reason_and_exit_2(tmp_path):
    specs = tmp_path / "specs"
    write_variants(specs, 1)
    hidden = specs / "locked"
    write_variants(hidden, 1, prefix="w")
    hidden.chmod(0)
    out = tmp_path / "out"
    out.mkdir()
    out.chmod(0o777)
    try:
        result = as_unprivileged(["batch", str(specs), "-o", str(out), "--jobs", "1"])
    finally:
        hidden.chmod(0o755)
    assert result.returncode == 2, result.stdout + result.stderr
    line = next(x for x in result.stderr.splitlines() if " invalid " in x)
    assert line.startswith("[1/2] invalid") and f"{hidden}: cannot read the folder: Permission denied" in line
    assert "internal error" not in result.stdout + result.stderr
    assert list(batch_results(out)) == ["v000.h5"]
    with open(out / "summary.csv", newline="") as fh:
        rows = {r["spec"]: (r["status"], r["error"]) for r in csv.DictReader(fh)}
    assert rows[str(hidden)][0] == "invalid" and "Permission denied" in rows[str(hidden)][1]


def test_an_output_folder_that_refuses_writes_is_an_error_naming_it_before_any_spec_runs(tmp_path):
    specs = tmp_path / "specs"
    write_variants(specs, 2)
    out = tmp_path / "out"
    out.mkdir()
    out.chmod(0o555)
    try:
        result = as_unprivileged(["batch", str(specs), "-o", str(out), "--jobs", "1"])
    finally:
        out.chmod(0o755)
    assert result.returncode == 2, result.stdout + result.stderr
    assert str(out) in result.stderr and "permission denied" in result.stderr
    assert "internal error" not in result.stderr and "[1/2]" not in result.stderr
    assert list(out.iterdir()) == []


def _summary_specs(folder: Path) -> tuple[list[str], list[str]]:
    with open(folder / "summary.csv", newline="") as fh:
        from_csv = [r["spec_sha256"] for r in csv.DictReader(fh)]
    with h5py.File(folder / "summary.h5") as f:
        from_h5 = [v.decode() for v in f["summary/spec_sha256"][()]]
    return from_csv, from_h5


def test_a_full_disk_under_the_summary_never_leaves_summary_csv_and_h5_disagreeing(tmp_path):
    specs = tmp_path / "specs"
    specs.mkdir()
    (specs / "a.yaml").write_text(EXAMPLE1)
    (specs / "b.yaml").write_text(INVALID)
    with small_tmpfs(tmp_path / "disk", "1m") as disk:
        out = disk / "out"
        code, stdout, err = call("batch", str(specs), "-o", str(out), "--jobs", "1", "--per-spec")
        assert code == 2, stdout + err
        first_csv, first_h5 = _summary_specs(out)
        assert first_csv == first_h5
        # the rerun's results fit, its summary.h5 does not: fill the disk after the results
        (specs / "b.yaml").write_text(EXAMPLE1.replace("normal_force: 10", "normal_force: 11"))
        real = batching.write_summary

        def fill_then_write(report, command, *rest):
            fill(disk, leave=8192)  # room for summary.csv, not for summary.h5
            real(report, command, *rest)

        batching.write_summary = fill_then_write
        try:
            code, stdout, err = call("batch", str(specs), "-o", str(out), "--jobs", "1", "--per-spec")
        finally:
            batching.write_summary = real
        assert code == 1, stdout + err
        assert "no space left on device" in err and str(out / "summary") in err
        assert "--resume" in err and "internal error" not in err
        # never one new and one old: the stale pair is gone and no temporary file is left
        assert not (out / "summary.csv").exists() and not (out / "summary.h5").exists()
        assert sorted(p.name for p in out.iterdir()) == ["a.h5", "b.h5"]
        (disk / "filler").unlink()
        code, stdout, err = call("batch", str(specs), "-o", str(out), "--jobs", "1", "--resume", "--per-spec")
        assert code == 0, stdout + err
        from_csv, from_h5 = _summary_specs(out)
        assert from_csv == from_h5 != first_csv
        with h5py.File(out / "b.h5") as f:
            assert f.attrs["spec_sha256"] == from_h5[-1]  # b's rows come last


def test_a_full_disk_under_results_h5_leaves_the_previous_results_and_summaries_as_they_were(tmp_path):
    specs = tmp_path / "specs"
    specs.mkdir()
    (specs / "a.yaml").write_text(EXAMPLE1)
    with small_tmpfs(tmp_path / "disk", "2m") as disk:
        out = disk / "out"
        code, stdout, err = call("batch", str(specs), "-o", str(out), "--jobs", "1")
        assert code == 0, stdout + err
        before = {p.name: p.read_bytes() for p in out.iterdir()}
        assert sorted(before) == ["results.h5", "summary.csv", "summary.h5"]
        (specs / "b.yaml").write_text(EXAMPLE1.replace("normal_force: 10", "normal_force: 11"))
        real = batching.write_summary

        def fill_then_write(report, command, *rest):
            fill(disk, leave=16384)  # room for the summaries, not for results.h5
            real(report, command, *rest)

        batching.write_summary = fill_then_write
        try:
            code, stdout, err = call("batch", str(specs), "-o", str(out), "--jobs", "1")
        finally:
            batching.write_summary = real
        assert code == 1, stdout + err
        assert "no space left on device" in err and str(out) in err and "internal error" not in err
        assert "previous run, unchanged" in err
        # the old trio whole and unchanged, no temporary file left
        assert {p.name: p.read_bytes() for p in out.iterdir()} == before
        (disk / "filler").unlink()
        code, stdout, err = call("batch", str(specs), "-o", str(out), "--jobs", "1", "--resume")
        assert code == 0, stdout + err
        assert "(1 up to date)" in stdout
        assert sorted(batch_results(out)) == ["a.h5", "b.h5"]


def test_the_next_batch_removes_temporaries_a_killed_run_left_but_not_a_live_ones(tmp_path):
    specs = tmp_path / "specs"
    write_variants(specs, 1)
    out = tmp_path / "out"
    out.mkdir()
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    dead_pid = int(dead.stdout)
    host = atomic._HOST
    stale = out / f".v000.h5.{dead_pid}@{host}.abcd1234.tmp"
    live = out / f".v000.h5.{os.getppid()}@{host}.efgh5678.tmp"  # the process running pytest's parent
    other_host = out / f".v000.h5.{dead_pid}@00000000.ijkl9012.tmp"
    for p in (stale, live, other_host):
        p.write_bytes(b"partial")
    atomic._cleaned.discard(os.path.abspath(out))
    code, stdout, err = call("batch", str(specs), "-o", str(out), "--jobs", "1")
    assert code == 0, stdout + err
    assert not stale.exists()
    assert live.exists() and other_host.exists()  # a live writer's, and one of another host too young to judge
