"""The commands as a user drives them: exit codes, one-line errors, no partial output."""

from __future__ import annotations

import io
import json
import subprocess
import sys

import h5py
import pytest
from rich.console import Console

from graspcli.cli import Environment, run
from conftest import SINGULAR, SPECS


def make_env(width: int = 120) -> Environment:
    return Environment(stdout=Console(file=io.StringIO(), width=width, color_system=None),
                       stderr=Console(file=io.StringIO(), width=width, color_system=None))


def call(*argv: str) -> tuple[int, str, str]:
    env = make_env()
    code = run(list(argv), env)
    return code, env.stdout.file.getvalue(), env.stderr.file.getvalue()


def test_analyze_prints_verdicts_and_writes_every_matrix_with_units(tmp_path):
    out = tmp_path / "ex1.h5"
    code, stdout, _ = call("analyze", str(SPECS / "example1.yaml"), "-o", str(out))
    assert code == 0
    assert "unstable" in stdout and "stable" in stdout
    with h5py.File(out) as f:
        assert f.attrs["format_version"] == 1
        assert "graspcli_version" in f.attrs
        H = f["sliding/grasp/stiffness"]
        assert H.shape == (3, 3) and "units" in H.attrs
        assert f["rolling/grasp"].attrs["verdict"] == "stable"
        for name in ("wrench", "stiffness", "contact_wrench", "joint_torque"):
            assert "units" in f[f"sliding/fingers/right/{name}"].attrs
        assert "provenance" in f

        def check_units(name, obj):
            if isinstance(obj, h5py.Dataset) and name != "spec":
                assert "units" in obj.attrs, name
        f.visititems(check_units)


def test_analyze_json_is_the_full_tree_at_full_precision():
    code, stdout, _ = call("analyze", str(SPECS / "example1.yaml"), "--format", "json", "--analyzer", "rolling")
    assert code == 0
    tree = json.loads(stdout)
    assert "rolling" in tree and "sliding" not in tree
    H = tree["rolling"]["grasp"]["stiffness"]
    assert H["units"][0] == ["N/m", "N/m", "N/rad"]
    assert H["data"][2][2] == pytest.approx(6.977714739083524, rel=1e-15)


def test_report_re_renders_a_stored_result(tmp_path):
    out = tmp_path / "r.h5"
    assert call("analyze", str(SPECS / "example1.yaml"), "-o", str(out))[0] == 0
    code, stdout, _ = call("report", str(out))
    assert code == 0 and "rolling" in stdout and "N/m" in stdout


def test_validate_reports_each_file_and_exits_2_when_one_is_invalid(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("format_version: 1\nname: x\nplanar: {fingers: []}\n")
    code, stdout, _ = call("validate", str(SPECS / "example1.yaml"), str(bad))
    assert code == 2
    assert "ok" in stdout and "invalid" in stdout and "planar.fingers" in stdout


def test_schema_prints_json_schema():
    code, stdout, _ = call("schema")
    assert code == 0 and json.loads(stdout)["$schema"].startswith("http://json-schema.org/draft-07")


def test_spec_from_stdin(monkeypatch):
    monkeypatch.setattr(sys, "stdin", io.StringIO((SPECS / "example1.yaml").read_text()))
    code, stdout, _ = call("analyze", "-", "--analyzer", "sliding")
    assert code == 0 and "unstable" in stdout


BAD_INPUTS = {
    "malformed YAML": "format_version: 1\nname: [x\n",
    "object-building tag": "format_version: 1\nname: !!python/object/apply:os.getcwd []\n",
    "unknown key": None,  # built from example 1 below
    "missing field": "format_version: 1\n",
    "wrong type": "format_version: 1\nname: 3\n",
    "nan": "format_version: 1\nname: x\ngravity: [.nan, 0]\n",
    "curvature sum": None,
    "chain misses contact": None,
}


def bad_text(kind: str) -> str:
    text = (SPECS / "example1.yaml").read_text()
    if kind == "unknown key":
        return text.replace("kappa_object: 100", "kapa_object: 100", 1)
    if kind == "curvature sum":
        return text.replace("kappa_finger: 200", "kappa_finger: -150", 1)
    if kind == "chain misses contact":
        return text.replace("base: [{tx: 0.025}]", "base: [{tx: 0.03}]", 1)
    return BAD_INPUTS[kind]


@pytest.mark.parametrize("kind", list(BAD_INPUTS))
def test_bad_input_gets_one_line_error_exit_2_and_no_output_file(tmp_path, kind):
    spec = tmp_path / "spec.yaml"
    spec.write_text(bad_text(kind))
    out = tmp_path / "out.h5"
    code, stdout, stderr = call("analyze", str(spec), "-o", str(out))
    assert code == 2, stderr
    assert stderr.startswith(f"error: {spec}"), stderr
    assert "Traceback" not in stderr and len(stderr.strip().splitlines()) <= 2
    assert not out.exists()
    assert list(tmp_path.iterdir()) == [spec]


@pytest.mark.parametrize("target, fragment", [("missing.yaml", "no such file"), (".", "is a directory")])
def test_missing_file_or_directory_spec_exits_2(tmp_path, target, fragment):
    code, _, stderr = call("analyze", str(tmp_path / target))
    assert code == 2 and fragment in stderr


def test_unknown_analyzer_and_unknown_option_exit_2():
    assert call("analyze", str(SPECS / "example1.yaml"), "--analyzer", "slidng")[0] == 2
    assert call("analyze", "--bogus")[0] == 2


def test_output_into_missing_folder_exits_2_before_analyzing(tmp_path):
    code, _, stderr = call("analyze", str(SPECS / "example1.yaml"), "-o", str(tmp_path / "no" / "x.h5"))
    assert code == 2 and "does not exist" in stderr


def test_report_of_a_file_that_is_not_a_result_exits_2(tmp_path):
    junk = tmp_path / "junk.h5"
    junk.write_bytes(b"not hdf5")
    code, _, stderr = call("report", str(junk))
    assert code == 2 and str(junk) in stderr


def test_python_m_graspcli_runs_as_a_real_process():
    proc = subprocess.run([sys.executable, "-m", "graspcli", "analyze", str(SPECS / "example1.yaml"),
                           "--analyzer", "rolling"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "stable" in proc.stdout
    assert "\x1b[" not in proc.stdout  # plain text when stdout is not a terminal
    version = subprocess.run([sys.executable, "-m", "graspcli", "--version"], capture_output=True, text=True)
    assert version.returncode == 0 and "graspcli" in version.stdout


def test_singular_finger_jacobian_exits_3_naming_the_finger(tmp_path):
    spec = tmp_path / "singular.yaml"
    spec.write_text(SINGULAR)
    out = tmp_path / "out.h5"
    code, _, stderr = call("analyze", str(spec), "-o", str(out))
    assert code == 3, stderr
    assert "'piston'" in stderr and "eq. (22)" in stderr and "Traceback" not in stderr
    assert not out.exists()


def test_unbalanced_forces_are_an_input_error_unless_allowed(tmp_path):
    text = (SPECS / "example1.yaml").read_text().replace("normal_force: 10", "normal_force: 12", 1)
    spec = tmp_path / "unbalanced.yaml"
    spec.write_text(text)
    code, _, stderr = call("analyze", str(spec))
    assert code == 2 and "not in wrench equilibrium" in stderr and "G = (2 N" in stderr
    spec.write_text(text.replace("  sliding: {}", "  sliding: {allow_unbalanced: true}"))
    code, stdout, _ = call("analyze", str(spec), "--analyzer", "sliding")
    assert code == 0 and "equilibrium" in stdout


def test_analyze_says_unstable_and_names_the_finger_whose_schur_complement_fails(tmp_path):
    """The verdict issue's reproducer: H ≻ 0 but the right finger's redundant-joint Schur
    complement is −0.92 N·m/rad: exit 0 (a result), stable false in JSON, the reason in the report."""
    import json

    spec = tmp_path / "repro.yaml"
    spec.write_text((SPECS / "example1.yaml").read_text().replace(
        "joint_defaults: {stiffness: 10}", "joint_defaults: {stiffness: 0.03}", 1))
    code, stdout, _ = call("analyze", str(spec), "--analyzer", "rolling", "--format", "json")
    assert code == 0
    attrs = json.loads(stdout)["rolling"]["attrs"]
    assert attrs["stable"] is False and attrs["verdict"] == "unstable" and attrs["margin"] < 0
    code, stdout, _ = call("analyze", str(spec), "--analyzer", "rolling")
    assert code == 0
    assert "verdict: unstable — finger right, redundant-joint Schur complement -0.924 N·m/rad" in " ".join(stdout.split())


def test_brief_works_on_a_stored_result_and_excludes_detail_and_json(tmp_path):
    out = tmp_path / "r.h5"
    assert call("analyze", str(SPECS / "example1.yaml"), "-o", str(out))[0] == 0
    code, stdout, _ = call("report", str(out), "--brief")
    assert code == 0 and [line.split("\t")[1:3] for line in stdout.splitlines()] == [
        ["sliding", "unstable"], ["rolling", "stable"]]
    assert call("analyze", str(SPECS / "example1.yaml"), "--brief", "--detail")[0] == 2
    assert call("report", str(out), "--brief", "--format", "json")[0] == 2
    code, _, stderr = call("report", str(SPECS.parent / "sample_runs" / "summary.h5"), "--brief")
    assert code == 2 and "--format csv" in stderr
