"""`graspcli batch` driven in-process: layout, summary, failures, exit codes, resume, fail-fast."""

from __future__ import annotations

import csv
import io
import math
import os
import signal

import h5py
import numpy as np
import pytest
from rich.console import Console

from batch_helpers import EXAMPLE1, INVALID, SINGULAR, batch_results, example1_variant, write_variants
from graspcli import batch as batching
from graspcli.cli import Environment, run
from graspcli.diff import diff_paths
from graspcli.io.hdf5 import read_result, write_result
from graspcli.results import Group


def make_env(terminal: bool = False) -> Environment:
    return Environment(stdout=Console(file=io.StringIO(), width=120, color_system=None),
                       stderr=Console(file=io.StringIO(), width=120, color_system=None, force_terminal=terminal))


def call(*argv: str, terminal: bool = False) -> tuple[int, str, str]:
    env = make_env(terminal)
    code = run(["batch", *argv], env)
    return code, env.stdout.file.getvalue(), env.stderr.file.getvalue()


def read_summary(outdir) -> list[dict]:
    with open(outdir / "summary.csv", newline="") as fh:
        return list(csv.DictReader(fh))


def test_results_mirror_the_relative_paths_of_folders_files_and_globs(tmp_path):
    specs = tmp_path / "specs"
    (specs / "a" / "b").mkdir(parents=True)
    (specs / ".hidden").mkdir()
    (specs / "a" / "x.yaml").write_text(example1_variant(1))
    (specs / "a" / "b" / "y.yml").write_text(example1_variant(2))
    (specs / "z.yaml").write_text(example1_variant(3))
    (specs / ".hidden" / "skipped.yaml").write_text(example1_variant(4))
    (specs / "notes.txt").write_text("not a spec")
    code, _, stderr = call(str(specs), "-o", str(tmp_path / "out"), "--jobs", "2")
    assert code == 0, stderr
    found = sorted(p.relative_to(tmp_path / "out").as_posix() for p in (tmp_path / "out").rglob("*") if p.is_file())
    assert found == ["results.h5", "summary.csv", "summary.h5"]
    assert sorted(batch_results(tmp_path / "out")) == ["a/b/y.h5", "a/x.h5", "z.h5"]
    code, _, stderr = call(str(specs), "-o", str(tmp_path / "per-spec"), "--jobs", "2", "--per-spec")
    assert code == 0, stderr
    found = sorted(p.relative_to(tmp_path / "per-spec").as_posix()
                   for p in (tmp_path / "per-spec").rglob("*") if p.is_file())
    assert found == ["a/b/y.h5", "a/x.h5", "summary.csv", "summary.h5", "z.h5"]

    other = tmp_path / "more"
    other.mkdir()
    (other / "w.yaml").write_text(example1_variant(5))
    code, _, stderr = call(f"{specs}/a/**/*.y*ml", str(other / "w.yaml"), "-o", str(tmp_path / "out2"))
    assert code == 0, stderr
    rows = read_summary(tmp_path / "out2")
    assert sorted({(r["spec"], r["output"]) for r in rows}) == sorted({
        (f"{specs}/a/x.yaml", "results.h5#x"), (f"{specs}/a/b/y.yml", "results.h5#b/y"),
        (str(other / "w.yaml"), "results.h5#w")})
    assert sorted(batch_results(tmp_path / "out2")) == ["b/y.h5", "w.h5", "x.h5"]


def test_summary_has_a_row_per_analyzer_with_the_smallest_eigenvalue_read_back_from_the_result(tmp_path):
    write_variants(tmp_path / "specs", 3)
    code, stdout, _ = call(str(tmp_path / "specs"), "-o", str(tmp_path / "out"))
    assert code == 0
    rows = read_summary(tmp_path / "out")
    assert list(rows[0]) == list(batching.SUMMARY_COLUMNS)
    assert [(r["output"], r["analyzer"]) for r in rows] == [
        (f"results.h5#v00{k}", a) for k in range(3) for a in ("sliding", "rolling")]
    results = batch_results(tmp_path / "out")
    for r in rows:
        root = results[r["output"].split("#")[1] + ".h5"]
        group = root[r["analyzer"]]
        assert r["status"] == "ok" and r["error"] == "" and r["resumed"] == "no"
        assert r["verdict"] == group.attrs["verdict"]
        assert r["key_figure_path"] == "@margin"  # the analyzer's margin: the smallest eigenvalue of H
        # independent: the smallest eigenvalue of the stored stiffness matrix
        assert float(r["key_figure"]) == pytest.approx(np.linalg.eigvalsh(group["grasp/stiffness"].data).min(),
                                                       rel=1e-12, abs=1e-9)
        assert r["spec_sha256"] == root.attrs["spec_sha256"] and len(r["spec_sha256"]) == 64
        assert float(r["wall_time_s"]) > 0
        assert root["provenance"].attrs["wall_time_s"] == pytest.approx(float(r["wall_time_s"]))
    assert "3 specs: 3 ok" in stdout

    summary = read_result(tmp_path / "out" / "summary.h5")
    assert summary.attrs["kind"] == "batch-summary" and summary.attrs["ok"] == 3
    assert summary["summary/analyzer"].data.tolist() == [r["analyzer"] for r in rows]
    np.testing.assert_array_equal(summary["summary/key_figure"].data, [float(r["key_figure"]) for r in rows])
    # the parts that change from run to run are under /provenance only
    assert "wall_time_s" in summary["provenance"].children and "wall_time_s" not in summary["summary"].children


def test_a_batch_result_equals_the_result_of_analyze(tmp_path):
    spec = tmp_path / "specs" / "ex1.yaml"
    spec.parent.mkdir()
    spec.write_text(EXAMPLE1)
    assert call(str(spec.parent), "-o", str(tmp_path / "out"))[0] == 0
    assert run(["analyze", str(spec), "-o", str(tmp_path / "single.h5")], make_env()) == 0
    result = diff_paths(tmp_path / "out" / "ex1.h5", tmp_path / "single.h5", rtol=0, atol=0) \
        if (tmp_path / "out" / "ex1.h5").exists() else None
    from graspcli.diff import diff_trees

    assert result is None  # the default layout: no per-spec file, the tree is in results.h5
    assert diff_trees(batch_results(tmp_path / "out")["ex1.h5"], read_result(tmp_path / "single.h5"),
                      rtol=0, atol=0) == []
    assert call(str(spec.parent), "-o", str(tmp_path / "per-spec"), "--per-spec")[0] == 0
    result = diff_paths(tmp_path / "per-spec" / "ex1.h5", tmp_path / "single.h5", rtol=0, atol=0)
    assert result.same, result.differences


def test_specs_analyzed_as_one_stack_get_exactly_the_results_of_analyze(tmp_path):
    """Eight variants of one structure go to the analyzers as one stack (--jobs 1: one chunk);
    every entry of results.h5 is what `graspcli analyze` writes for that spec, to the bit."""
    from graspcli import pipeline
    from graspcli.diff import diff_trees

    paths = write_variants(tmp_path / "specs", 8)
    sizes = []
    original = pipeline.analyze_many

    def counting(specs, names=()):
        sizes.append(len(specs))
        return original(specs, names)

    pipeline.analyze_many = counting
    try:
        batching.analyze_chunk([batching.SpecTask(i, str(p), p.read_text(), "test", p.stem)
                                for i, p in enumerate(paths)])
    finally:
        pipeline.analyze_many = original
    assert sizes == [8]
    assert call(str(tmp_path / "specs"), "-o", str(tmp_path / "out"), "--jobs", "1")[0] == 0
    results = batch_results(tmp_path / "out")
    for p in paths[::3]:
        assert run(["analyze", str(p), "-o", str(tmp_path / f"{p.stem}.h5")], make_env()) == 0
        assert diff_trees(results[f"{p.stem}.h5"], read_result(tmp_path / f"{p.stem}.h5"), rtol=0, atol=0) == []


def test_bad_and_numerically_failing_specs_are_recorded_and_the_rest_completes_with_exit_2(tmp_path):
    specs = tmp_path / "specs"
    write_variants(specs, 4)
    (specs / "bad.yaml").write_text(INVALID)
    (specs / "singular.yaml").write_text(SINGULAR)
    (specs / "binary.yaml").write_bytes(b"\xff\xfe not text")
    code, stdout, stderr = call(str(specs), "-o", str(tmp_path / "out"), "--jobs", "2")
    assert code == 2
    assert sorted(p.name for p in (tmp_path / "out").glob("*.h5")) == ["results.h5", "summary.h5"]
    assert sorted(batch_results(tmp_path / "out")) == ["v000.h5", "v001.h5", "v002.h5", "v003.h5"]
    by_spec = {os.path.basename(r["spec"]): r for r in read_summary(tmp_path / "out")}
    assert by_spec["bad.yaml"]["status"] == "invalid"
    assert "planar.fingers[0].contact.normal_force" in by_spec["bad.yaml"]["error"]
    assert by_spec["binary.yaml"]["status"] == "invalid" and "UTF-8" in by_spec["binary.yaml"]["error"]
    assert by_spec["singular.yaml"]["status"] == "numerical" and "'piston'" in by_spec["singular.yaml"]["error"]
    assert by_spec["singular.yaml"]["output"] == "" and by_spec["bad.yaml"]["spec_sha256"]
    assert "3 failed" in stdout and "normal_force" in stdout and "Traceback" not in stdout + stderr


def test_only_numerical_failures_exit_3(tmp_path):
    specs = tmp_path / "specs"
    write_variants(specs, 2)
    (specs / "singular.yaml").write_text(SINGULAR)
    code, stdout, _ = call(str(specs), "-o", str(tmp_path / "out"))
    assert code == 3
    assert "2 ok, 1 numerical" in stdout


def test_fail_fast_stops_at_the_first_failure_and_records_the_rest_as_not_run(tmp_path):
    specs = tmp_path / "specs"
    (specs).mkdir()
    (specs / "a_bad.yaml").write_text(INVALID)
    write_variants(specs, 12)
    code, _, stderr = call(str(specs), "-o", str(tmp_path / "out"), "--jobs", "1", "--fail-fast")
    assert code == 2
    statuses = [r["status"] for r in read_summary(tmp_path / "out") if r["analyzer"] in ("", "sliding")]
    assert len(statuses) == 13 and statuses[0] == "invalid"
    assert statuses.count("not run") >= 8  # at most the specs already handed to the worker ran
    assert len(batch_results(tmp_path / "out")) == statuses.count("ok") < 12
    assert "--fail-fast" in stderr


def test_resume_skips_up_to_date_results_and_redoes_changed_missing_or_other_version_ones(tmp_path):
    specs, out = tmp_path / "specs", tmp_path / "out"
    write_variants(specs, 5)
    assert call(str(specs), "-o", str(out), "--per-spec")[0] == 0
    stamps = {p.name: p.stat().st_mtime_ns for p in out.glob("v*.h5")}
    (specs / "v001.yaml").write_text(example1_variant(101))  # changed spec
    (out / "v002.h5").unlink()  # missing result
    with h5py.File(out / "v003.h5", "r+") as f:  # written by another graspcli version
        f.attrs["graspcli_version"] = "0.0.1"
    code, stdout, stderr = call(str(specs), "-o", str(out), "--resume", "--per-spec")
    assert code == 0, stderr
    skipped = sorted(line.split()[2] for line in stderr.splitlines() if "skipped" in line)
    assert skipped == [str(specs / "v000.yaml"), str(specs / "v004.yaml")]
    assert "(2 up to date)" in stdout
    assert (out / "v000.h5").stat().st_mtime_ns == stamps["v000.h5"]
    assert (out / "v001.h5").stat().st_mtime_ns != stamps["v001.h5"]
    assert read_result(out / "v001.h5").attrs["name"] == "example-1-variant-101"
    assert read_result(out / "v003.h5").attrs["graspcli_version"] == batching.__version__
    rows = read_summary(out)
    assert [r["resumed"] for r in rows if r["analyzer"] == "sliding"] == ["yes", "no", "no", "no", "yes"]
    # the rows of a skipped spec are those of its result file
    fresh = tmp_path / "fresh"
    assert call(str(specs), "-o", str(fresh), "--per-spec")[0] == 0
    assert diff_paths(out, fresh).same


def test_resume_of_a_batch_file_keeps_up_to_date_specs_and_redoes_changed_new_or_failed_ones(tmp_path):
    specs, out = tmp_path / "specs", tmp_path / "out"
    write_variants(specs, 4)
    (specs / "v004.yaml").write_text(INVALID)
    assert call(str(specs), "-o", str(out))[0] == 2
    before = batch_results(out)
    (specs / "v001.yaml").write_text(example1_variant(101))  # changed spec
    (specs / "v004.yaml").write_text(example1_variant(4))  # fixed spec
    write_variants(tmp_path / "more", 6)
    (specs / "v005.yaml").write_text((tmp_path / "more" / "v005.yaml").read_text())  # new spec
    code, stdout, stderr = call(str(specs), "-o", str(out), "--resume")
    assert code == 0, stderr
    skipped = sorted(line.split()[2] for line in stderr.splitlines() if "skipped" in line)
    assert skipped == [str(specs / f"v00{k}.yaml") for k in (0, 2, 3)]
    after = batch_results(out)
    assert sorted(after) == [f"v00{k}.h5" for k in range(6)]
    assert after["v001.h5"].attrs["name"] == "example-1-variant-101"
    from graspcli.diff import diff_trees

    for kept in ("v000.h5", "v002.h5", "v003.h5"):  # carried over whole, provenance included
        assert diff_trees(after[kept], before[kept], rtol=0, atol=0) == []
        assert after[kept]["provenance"].attrs == before[kept]["provenance"].attrs
    rows = read_summary(out)
    assert [r["resumed"] for r in rows if r["analyzer"] == "sliding"] == ["yes", "no", "yes", "yes", "no", "no"]
    fresh = tmp_path / "fresh"
    assert call(str(specs), "-o", str(fresh))[0] == 0
    result = diff_paths(out, fresh)
    assert result.same, result.differences[:3]


@pytest.mark.parametrize("layout", [(), ("--per-spec",)], ids=["results.h5", "per-spec files"])
def test_resume_redoes_a_spec_whose_urdf_changed_and_the_result_keeps_the_urdf(tmp_path, layout):
    import shutil

    from conftest import SPECS

    specs, out = tmp_path / "specs", tmp_path / "out"
    shutil.copytree(SPECS / "hands", specs / "hands")
    shutil.copy(SPECS / "example1_urdf.yaml", specs / "e.yaml")
    shutil.copy(SPECS / "modal_urdf_three_finger_cylinder.yaml", specs / "m.yaml")
    assert call(str(specs), "-o", str(out), *layout)[0] == 0
    urdf = (specs / "hands" / "example1_two_fingers.urdf").read_text()
    tree = read_result(out / "e.h5") if layout else batch_results(out)["e.h5"]
    assert str(tree["spec/urdf"].data[()]) == urdf
    assert tree["spec"].attrs["urdf_file"] == "hands/example1_two_fingers.urdf"  # as hand.urdf: relative
    urdf_path = specs / "hands" / "example1_two_fingers.urdf"
    urdf_path.write_text(urdf.replace('<origin xyz="0.025 0 0" rpy="0 0 0"/>', '<origin xyz="0.026 0 0" rpy="0 0 0"/>'))
    code, _, stderr = call(str(specs), "-o", str(out), "--resume", *layout)
    skipped = [line.split()[2] for line in stderr.splitlines() if "skipped" in line]
    assert skipped == [str(specs / "m.yaml")], stderr  # e.yaml's hand changed: analyzed again
    assert code == 0, stderr  # the moved base is placed by the chain: the contact frame moves with it


def test_plain_log_lines_when_not_a_terminal(tmp_path):
    write_variants(tmp_path / "specs", 2)
    _, _, stderr = call(str(tmp_path / "specs"), "-o", str(tmp_path / "out"))
    lines = stderr.splitlines()
    assert len(lines) == 2 and all(line.startswith(("[1/2] ok", "[2/2] ok")) for line in lines)
    assert "sliding unstable (margin " in lines[0] and "rolling stable (margin " in lines[0]
    assert "\x1b[" not in stderr


def test_a_progress_bar_on_a_terminal(tmp_path):
    write_variants(tmp_path / "specs", 2)
    (tmp_path / "specs" / "bad.yaml").write_text(INVALID)
    code, _, stderr = call(str(tmp_path / "specs"), "-o", str(tmp_path / "out"), terminal=True)
    assert code == 2
    assert "3/3" in stderr and "2 done" in stderr and "1 failed" in stderr and "specs/s" in stderr
    assert "[1/3]" not in stderr  # no log lines under the bar; failures are printed above it
    assert "invalid" in stderr


@pytest.mark.parametrize("make, message", [
    (lambda d: None, "no such file or folder"),
    (lambda d: (d / "in").mkdir(), "no *.yaml or *.yml spec"),
    (lambda d: [(d / "in").mkdir(), (d / "in" / "x.yaml").write_text(EXAMPLE1),
                (d / "in" / "x.yml").write_text(EXAMPLE1)], "would both write x.h5"),
])
def test_nothing_to_do_or_clashing_outputs_exit_2_before_anything_runs(tmp_path, make, message):
    make(tmp_path)
    code, _, stderr = call(str(tmp_path / "in"), "-o", str(tmp_path / "out"))
    assert code == 2 and message in stderr
    assert not (tmp_path / "out").exists()


def test_jobs_and_scheduler_together_are_a_usage_error(tmp_path):
    write_variants(tmp_path / "specs", 1)
    code, _, stderr = call(str(tmp_path / "specs"), "-o", str(tmp_path / "out"), "--jobs", "2",
                           "--scheduler", "tcp://127.0.0.1:1")
    assert code == 2 and "--scheduler" in stderr


def test_a_killed_local_worker_loses_no_spec(tmp_path):
    specs = write_variants(tmp_path / "specs", 16)
    backend = batching.LocalBackend(2)
    killed = []
    notices = []

    def kill_one_worker(spec, outcome, done):
        if done == 3 and not killed:
            pid = next(iter(backend.executor._processes))  # a real worker process of the pool
            os.kill(pid, signal.SIGKILL)
            killed.append(pid)

    report = batching.run_batch(batching.discover([str(tmp_path / "specs")]), tmp_path / "out", backend,
                                on_outcome=kill_one_worker, on_notice=notices.append)
    assert killed and any("broke" in n for n in notices)
    assert report.exit_status == 0 and report.count("ok") == len(specs)
    assert len(batch_results(tmp_path / "out")) == len(specs)
    assert not [p for p in (tmp_path / "out").iterdir() if p.name.startswith(".")]


def test_key_figure_is_the_named_dataset_or_number_else_the_first_eigenvalues_real_part(tmp_path):
    g = Group(attrs={"verdict": "stable"})
    g.group("a").add("other", [1.0], "N")
    g.group("a").add("eigenvalues", np.array([3 + 1j, -2 + 5j, 4 - 1j]), "1/s")
    g.group("b").add("eigenvalues", [-100.0], "N/m")
    assert batching.key_figure(batching._GroupView(g)) == ("a/eigenvalues", -2.0, "1/s")
    g.attrs["key_figure"] = "b/eigenvalues"
    assert batching.key_figure(batching._GroupView(g)) == ("b/eigenvalues", -100.0, "N/m")
    g.attrs["key_figure"] = 0.25
    assert batching.key_figure(batching._GroupView(g)) == ("@key_figure", 0.25, "")
    path, value, _ = batching.key_figure(batching._GroupView(Group(attrs={"verdict": "x"})))
    assert path == "" and math.isnan(value)

    root = Group(attrs={"graspcli_version": "0", "spec_sha256": "0"})
    root.children["spec"] = Group()
    root.children["mine"] = g
    del g.attrs["key_figure"]
    root.children["plain"] = Group(attrs={"verdict": "stable"}, children={})
    root.children["plain"].add("eigenvalues", [[2.0, 7.0], [np.nan, 1.5]], np.array([["J", "J"], ["J", "J"]]))
    write_result(root, tmp_path / "r.h5")
    with h5py.File(tmp_path / "r.h5") as f:
        from_file = batching.file_rows(f)
    from_tree = batching.summary_rows(root)
    assert from_file == from_tree
    assert [(r.analyzer, r.key_figure, r.key_figure_path, r.key_figure_units) for r in from_tree] == [
        ("mine", -2.0, "mine/a/eigenvalues", "1/s"), ("plain", 1.5, "plain/eigenvalues", "J")]


def test_baselines_do_not_depend_on_how_the_spec_folder_is_written(tmp_path, monkeypatch):
    import shutil

    from conftest import SPECS

    write_variants(tmp_path / "specs", 2)
    shutil.copytree(SPECS / "hands", tmp_path / "specs" / "hands")  # a spec that reads a URDF too
    shutil.copy(SPECS / "example1_urdf.yaml", tmp_path / "specs" / "u.yaml")
    shutil.copy(SPECS / "modal_urdf_three_finger_cylinder.yaml", tmp_path / "specs" / "m.yaml")
    monkeypatch.chdir(tmp_path)
    assert call("specs", "-o", str(tmp_path / "relative"))[0] == 0
    assert call(str(tmp_path / "specs"), "-o", str(tmp_path / "absolute"))[0] == 0
    result = diff_paths(tmp_path / "relative", tmp_path / "absolute")
    assert result.same, result.differences[:3]


def test_a_finger_condition_that_fails_makes_the_batch_row_unstable_with_a_negative_key_figure(tmp_path):
    """The verdict issue's reproducer (right finger's springs 0.03 N·m/rad): H ≻ 0 under rolling,
    the right finger's Schur complement < 0, so the summary row says unstable, margin < 0."""
    folder = tmp_path / "specs"
    folder.mkdir()
    (folder / "repro.yaml").write_text(EXAMPLE1.replace("joint_defaults: {stiffness: 10}",
                                                        "joint_defaults: {stiffness: 0.03}", 1))
    code, _, err = call(str(folder), "-o", str(tmp_path / "out"))
    assert code == 0, err
    rolling = next(r for r in read_summary(tmp_path / "out") if r["analyzer"] == "rolling")
    assert rolling["verdict"] == "unstable" and float(rolling["key_figure"]) == pytest.approx(-0.924, rel=1e-3)
    group = batch_results(tmp_path / "out")["repro.h5"]["rolling"]
    assert group.attrs["stiffness_verdict"] == "stable" and group.attrs["deciding"] == "right.schur"


def test_a_coordinator_killed_before_results_h5_loses_only_what_came_after_its_last_checkpoint(tmp_path, monkeypatch):
    specs, out = tmp_path / "specs", tmp_path / "out"
    write_variants(specs, 12)
    monkeypatch.setattr(batching, "CHECKPOINT_S", 0.0)  # a part file after every completed task

    def killed(*args, **kwargs):  # the coordinator dies where it would write results.h5
        raise KeyboardInterrupt

    monkeypatch.setattr(batching, "write_summary", killed)
    with pytest.raises(KeyboardInterrupt):
        batching.run_batch(batching.discover([str(specs)]), out, batching.LocalBackend(1))
    parts = sorted((out / batching.PARTS_FOLDER).glob("part-*.h5"))
    assert parts and not (out / "results.h5").exists()
    from graspcli.io.batchfile import BatchFile

    checkpointed = {e.result for p in parts for e in BatchFile(p).entries}
    assert 0 < len(checkpointed) <= 12
    monkeypatch.undo()
    code, stdout, stderr = call(str(specs), "-o", str(out), "--resume")
    assert code == 0, stderr
    skipped = {os.path.basename(line.split("skipped", 1)[1].split()[0])[:-5]
               for line in stderr.splitlines() if " skipped " in line}
    assert skipped == checkpointed
    assert not (out / batching.PARTS_FOLDER).exists()  # merged into the complete results.h5
    fresh = tmp_path / "fresh"
    assert call(str(specs), "-o", str(fresh))[0] == 0
    result = diff_paths(out, fresh)
    assert result.same, result.differences[:3]
