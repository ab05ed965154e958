"""`graspcli diff` and `graspcli report` on batch folders: results.h5 entries paired by spec."""

from __future__ import annotations

import io
import json
import shutil

import h5py
import pytest
from rich.console import Console

from conftest import SPECS
from graspcli.cli import Environment, run


def call(*argv: str) -> tuple[int, str, str]:
    env = Environment(stdout=Console(file=io.StringIO(), width=200, color_system=None),
                      stderr=Console(file=io.StringIO(), width=200, color_system=None))
    code = run(list(argv), env)
    return code, env.stdout.file.getvalue(), env.stderr.file.getvalue()


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    base = tmp_path_factory.mktemp("batch-diff")
    specs = base / "specs"
    specs.mkdir()
    for name in ("example1.yaml", "gravity_spring_cone.yaml"):
        shutil.copy(SPECS / name, specs / name)
    for layout, extra in (("batch", ()), ("per-spec", ("--per-spec",))):
        code, _, err = call("batch", str(specs), "-o", str(base / layout), "--jobs", "1", *extra)
        assert code == 0, err
    return base


def test_a_batch_folder_compares_spec_by_spec_with_a_per_spec_folder(runs):
    code, out, _ = call("diff", str(runs / "batch"), str(runs / "per-spec"), "--format", "json")
    report = json.loads(out)
    # each spec's tree is the same; only the summary's output column says where results are
    assert report["files_compared"] == 3
    assert [(d["file"], d["path"]) for d in report["differences"]] == [("summary.h5", "/summary/output")]
    assert code == 1


def test_a_changed_number_in_one_entry_is_reported_under_that_specs_name(runs, tmp_path):
    changed = tmp_path / "changed"
    shutil.copytree(runs / "batch", changed)
    with h5py.File(changed / "results.h5", "r+") as f:
        k = int(f["specs/structure"][list(f["specs/result"].asstr()[()]).index("example1")])
        f[f"structures/{k}/rolling/grasp/stiffness"][0, 0, 0] *= 1.01
    code, out, _ = call("diff", str(changed / "results.h5"), str(runs / "batch" / "results.h5"), "--format", "json")
    assert code == 1
    paths = {(d["file"], d["path"]) for d in json.loads(out)["differences"]}
    assert ("example1.h5", "/rolling/grasp/stiffness") in paths
    assert not any(f == "gravity_spring_cone.h5" for f, _ in paths)
    code, out, _ = call("diff", str(runs / "batch" / "results.h5"), str(runs / "batch" / "results.h5"))
    assert code == 0 and "same: 2 file(s)" in out


def test_a_batch_file_against_a_single_result_is_an_error_naming_both(runs):
    code, _, err = call("diff", str(runs / "batch" / "results.h5"), str(runs / "per-spec" / "example1.h5"))
    assert code == 2 and "batch file" in err and "--spec" in err


def test_report_shows_one_spec_of_a_batch_as_analyze_does_and_the_index_without_spec(runs):
    code, one, _ = call("report", str(runs / "batch" / "results.h5"), "--spec", "example1")
    assert code == 0
    code, single, _ = call("report", str(runs / "per-spec" / "example1.h5"))
    assert one == single
    code, index, _ = call("report", str(runs / "batch" / "results.h5"))
    assert code == 0 and "example1" in index and "gravity_spring_cone" in index and "--spec NAME" in index
    code, _, err = call("report", str(runs / "batch" / "results.h5"), "--spec", "nope")
    assert code == 2 and "no spec named 'nope'" in err
    code, _, err = call("report", str(runs / "per-spec" / "example1.h5"), "--spec", "example1")
    assert code == 2 and "not one" in err
