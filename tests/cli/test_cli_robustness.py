"""User mistakes found in review: each gets a clean error (exit 2 or 3), never a crash, and
no output replaces an input or is left half-written."""

from __future__ import annotations

import io
import os
import signal
import subprocess
import sys
import time

import h5py
import pytest
from rich.console import Console

from graspcli.cli import Environment, run
from conftest import SPECS

EX1 = (SPECS / "example1.yaml").read_text()


def call(*argv: str, stdin: bytes | None = None, monkeypatch=None):
    env = Environment(stdout=Console(file=io.StringIO(), width=200, color_system=None),
                      stderr=Console(file=io.StringIO(), width=200, color_system=None))
    if stdin is not None:
        monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO(stdin)))
    code = run(list(argv), env)
    return code, env.stdout.file.getvalue(), env.stderr.file.getvalue()


def write(tmp_path, name: str, text: str):
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.mark.parametrize("text, fragment", [
    ("format_version: 1\nname: x\n? [a, b]\n: 2\n", "plain strings"),
    ("format_version: 1\nname: x\x01\n", "malformed YAML"),
    ("format_version: 1\nname: x\n", "no model section"),
    ("- a\n- b\n", "mapping at the top level"),
    (EX1.replace("normal_force: 10", "normal_force: " + "9" * 400, 1), "too large"),
    (EX1.replace("{rz: pi/6}", "{rz: \"" + "(" * 3000 + "1" + ")" * 3000 + "\"}", 1), "nested too deeply"),
    (EX1.replace("name: right", "name: ri/ght"), "not allowed here"),
    (EX1.replace("name: right", "name: attrs"), "not allowed here"),
])
def test_malformed_input_is_a_one_line_error_with_exit_2(tmp_path, text, fragment):
    spec = write(tmp_path, "s.yaml", text)
    code, _, err = call("analyze", str(spec))
    assert code == 2, err
    assert fragment in err and "internal error" not in err


def test_non_utf8_stdin_is_an_input_error(monkeypatch):
    code, _, err = call("analyze", "-", stdin=b"\xff\xfe", monkeypatch=monkeypatch)
    assert code == 2 and "UTF-8" in err


def test_absurd_magnitudes_are_a_numerical_failure_not_a_crash(tmp_path):
    spec = write(tmp_path, "s.yaml", EX1.replace("normal_force: 10", "normal_force: 1e308"))
    code, _, err = call("analyze", str(spec), "--analyzer", "rolling")
    assert code in (2, 3) and "internal error" not in err


@pytest.mark.parametrize("command", ["analyze", "sweep"])
def test_output_equal_to_the_input_is_refused_and_the_spec_kept(tmp_path, command):
    spec = write(tmp_path, "same.yaml", EX1)
    extra = ["--vary", "fingers[*].contact.kappa_object=0:1:2"] if command == "sweep" else []
    code, _, err = call(command, str(spec), *extra, "-o", str(spec))
    assert code == 2 and "replace the input" in err
    assert spec.read_text() == EX1


def test_an_unwritable_output_is_an_input_error(tmp_path):
    code, _, err = call("analyze", str(SPECS / "example1.yaml"), "-o", "/proc/graspcli-test.h5")
    assert code == 2 and "cannot write" in err


def test_json_that_cannot_be_encoded_leaves_no_result_file(tmp_path, monkeypatch):
    import graspcli.io.jsonio as jsonio

    def broken(root):
        raise ValueError("cannot encode")

    monkeypatch.setattr(jsonio, "result_to_json", broken)
    out = tmp_path / "r.h5"
    code, _, _ = call("analyze", str(SPECS / "example1.yaml"), "-o", str(out), "--format", "json")
    assert code == 1 and not out.exists()


def test_validate_checks_every_file_and_the_analyzers_input_checks(tmp_path):
    unbalanced = write(tmp_path, "unbalanced.yaml", EX1.replace("normal_force: 10", "normal_force: 12", 1))
    broken = write(tmp_path, "k.yaml", "format_version: 1\nname: x\n? [a, b]\n: 2\n")
    code, out, _ = call("validate", str(broken), str(unbalanced), str(SPECS / "example1.yaml"))
    assert code == 2
    lines = out.strip().splitlines()
    assert len(lines) == 3
    assert lines[0].startswith("invalid") and lines[1].startswith("invalid") and "equilibrium" in lines[1]
    assert lines[2].startswith("ok")


@pytest.mark.parametrize("vary, fragment", [
    ("fingers[*].contact=1:2:3", "not a number field"),
    ("fingers[*].contact.kappa_object=1:2:99999999999", "more than"),
])
def test_sweep_refuses_fields_that_are_not_numbers_and_absurd_grids(vary, fragment):
    code, _, err = call("sweep", str(SPECS / "example1.yaml"), "--vary", vary)
    assert code == 2 and fragment in err


def test_sweep_refuses_a_field_varied_twice_and_jobs_with_a_scheduler():
    code, _, err = call("sweep", str(SPECS / "example1.yaml"), "--values", "fingers[*].contact.kappa_object=1,2",
                        "--values", "fingers[0].contact.kappa_object=3,4")
    assert code == 2 and "varied twice" in err
    code, _, err = call("sweep", str(SPECS / "example1.yaml"), "--vary", "fingers[*].contact.kappa_object=1:2:2",
                        "--jobs", "2", "--scheduler", "tcp://127.0.0.1:1")
    assert code == 2


def test_sweep_values_may_carry_the_fields_units(tmp_path):
    out = tmp_path / "s.h5"
    code, _, err = call("sweep", str(SPECS / "example1.yaml"), "--values",
                        "planar.fingers[0].joints[0].transform[0].rz=30 deg,31 deg", "-o", str(out), "--no-boundary")
    assert code == 0, err
    with h5py.File(out) as f:
        assert f["sweep/axes/0"].attrs["units"] == "rad"
        assert f["sweep/axes/0"][0] == pytest.approx(0.5235987755982988)


def test_vectorized_planar_sweep_honours_wrench_equilibrium_like_analyze():
    code, out, err = call("sweep", str(SPECS / "example1.yaml"), "--values",
                          "fingers[0].contact.normal_force=10,20", "--analyzer", "rolling", "--no-boundary",
                          "--format", "json")
    assert code == 0, err
    import json

    tree = json.loads(out)
    assert tree["sweep"]["rolling"]["verdict"]["data"] == ["stable", "invalid"]
    assert "equilibrium" in tree["sweep"]["rolling"]["message"]["data"][1]


def test_weighted_eigenvalues_carry_the_weighted_units(tmp_path):
    out = tmp_path / "r.h5"
    assert call("analyze", str(SPECS / "example1.yaml"), "-o", str(out))[0] == 0
    with h5py.File(out) as f:
        assert "ε'" in f["rolling/grasp/weighted/eigenvalues"].attrs["units"]


def test_sigterm_leaves_no_temporary_file(tmp_path):
    """A real SIGTERM while a sweep runs: exit 143, no result, no temporary file."""
    out = tmp_path / "s.h5"
    proc = subprocess.Popen([sys.executable, "-m", "graspcli", "sweep", str(SPECS / "example1.yaml"),
                             "--vary", "planar.fingers[0].base[0].tx=0.02:0.03:4000", "-o", str(out)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)})
    time.sleep(2.0)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 143, err
    assert list(tmp_path.iterdir()) == []
