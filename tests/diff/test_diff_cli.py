"""`graspcli diff` as a user drives it: files and folders, table and JSON, exit codes 0 / 1 / 2."""

from __future__ import annotations

import io
import json
import shutil

import h5py
import pytest
from rich.console import Console

from conftest import SPECS
from graspcli import diff as diffing
from graspcli.cli import Environment, run


def call(*argv: str) -> tuple[int, str, str]:
    env = Environment(stdout=Console(file=io.StringIO(), width=120, color_system=None),
                      stderr=Console(file=io.StringIO(), width=120, color_system=None))
    code = run(["diff", *argv], env)
    return code, env.stdout.file.getvalue(), env.stderr.file.getvalue()


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    """Two runs of example 1 and one of example 2, written by `graspcli analyze -o`."""
    folder = tmp_path_factory.mktemp("diff")
    quiet = Environment(stdout=Console(file=io.StringIO()), stderr=Console(file=io.StringIO()))
    for name, spec in [("a.h5", "example1"), ("b.h5", "example1"), ("c.h5", "example2")]:
        assert run(["analyze", str(SPECS / f"{spec}.yaml"), "-o", str(folder / name)], quiet) == 0
    return folder


def test_two_runs_of_one_spec_are_the_same_exit_0(results):
    code, stdout, _ = call(str(results / "a.h5"), str(results / "b.h5"))
    assert code == 0 and "same: 1 file(s) compared (rtol=1e-07, atol=1e-09)" in stdout


def test_different_results_exit_1_with_a_table_of_paths_differences_and_values(results):
    code, stdout, _ = call(str(results / "a.h5"), str(results / "c.h5"))
    assert code == 1
    assert "/sliding/grasp/stiffness" in stdout and "max abs" in stdout and "max rel" in stdout
    assert "'example-1'" in stdout and "'example-2'" in stdout
    assert "difference(s) in 1 of 1 file(s)" in stdout


def test_json_output_lists_every_difference_for_scripts(results):
    code, stdout, _ = call(str(results / "a.h5"), str(results / "c.h5"), "--format", "json")
    assert code == 1
    out = json.loads(stdout)
    assert out["same"] is False and out["rtol"] == 1e-7 and out["atol"] == 1e-9 and out["files_compared"] == 1
    by_path = {d["path"]: d for d in out["differences"]}
    eig = by_path["/sliding/grasp/eigenvalues"]
    assert eig["kind"] == "value" and eig["compared"] == "as a set" and eig["max_abs"] > 1
    assert set(eig) == {"file", "path", "kind", "a", "b", "max_abs", "max_rel", "count", "size", "compared"}
    code, stdout, _ = call(str(results / "a.h5"), str(results / "b.h5"), "--format", "json")
    assert code == 0 and json.loads(stdout) == {"same": True, "a": str(results / "a.h5"), "b": str(results / "b.h5"),
                                               "rtol": 1e-7, "atol": 1e-9, "files_compared": 1, "differences": []}


def test_folders_pair_files_by_relative_path_and_a_file_on_one_side_only_is_a_difference(results, tmp_path):
    left, right = tmp_path / "left", tmp_path / "right"
    for side, source in ((left, "a.h5"), (right, "b.h5")):
        (side / "sub").mkdir(parents=True)
        shutil.copy(results / source, side / "sub" / "ex1.h5")
        (side / "summary.csv").write_text(f"not compared {side.name}\n")
        (side / ".hidden.h5").write_text("ignored")
    assert call(str(left), str(right))[0] == 0
    shutil.copy(results / "c.h5", left / "extra.h5")
    code, stdout, _ = call(str(left), str(right), "--format", "json")
    assert code == 1
    (d,) = json.loads(stdout)["differences"]
    assert (d["file"], d["path"], d["kind"]) == ("extra.h5", "", "only in A")
    code, stdout, _ = call(str(right), str(left))
    assert code == 1 and "extra.h5" in stdout and "only in B" in stdout


def test_tolerances_from_the_command_line_decide(results, tmp_path):
    moved = tmp_path / "moved.h5"
    shutil.copy(results / "a.h5", moved)
    with h5py.File(moved, "r+") as f:
        f["rolling/grasp/stiffness"][0, 0] *= 1 + 1e-5
    assert call(str(moved), str(results / "a.h5"))[0] == 1
    assert call(str(moved), str(results / "a.h5"), "--rtol", "1e-4")[0] == 0
    code, _, stderr = call(str(moved), str(results / "a.h5"), "--atol", "-1")
    assert code == 2 and "--atol" in stderr


def test_unreadable_non_result_or_other_version_files_exit_2(results, tmp_path):
    junk = tmp_path / "junk.h5"
    junk.write_bytes(b"not hdf5 at all")
    foreign = tmp_path / "foreign.h5"
    with h5py.File(foreign, "w") as f:
        f["x"] = [1.0]
    newer = tmp_path / "newer.h5"
    shutil.copy(results / "a.h5", newer)
    with h5py.File(newer, "r+") as f:
        f.attrs["format_version"] = 99
    a = str(results / "a.h5")
    for other, message in [(junk, "not an HDF5 file"), (foreign, "not a graspcli result"),
                           (newer, "format version 99"), (tmp_path / "absent.h5", "no such file"),
                           (results, "cannot compare the folder")]:
        code, stdout, stderr = call(a, str(other))
        assert code == 2 and message in stderr and stdout == "", (other, stderr)
    empty_a, empty_b = tmp_path / "ea", tmp_path / "eb"
    empty_a.mkdir(), empty_b.mkdir()
    code, _, stderr = call(str(empty_a), str(empty_b))
    assert code == 2 and "no result files" in stderr


def test_help_states_the_default_tolerances_of_the_comparison(capsys):
    assert call("--help")[0] == 0
    text = " ".join(capsys.readouterr().out.split())  # click prints help itself
    assert f"[default: {diffing.DEFAULT_RTOL:g}]" in text and f"[default: {diffing.DEFAULT_ATOL:g}]" in text
    assert "Exit status: 0 same, 1 different, 2 error" in text
