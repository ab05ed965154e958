"""Start-up hygiene: each command imports what it needs and nothing heavier (no timing here;
the times are bench/startup.py's). Every case runs in a fresh interpreter and reads its
``sys.modules`` after the command."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from tests.conftest import ROOT

# third-party packages that cost start-up time, and graspcli's heavy layers
HEAVY = ("numpy", "scipy", "h5py", "jsonschema", "rich", "yaml", "matplotlib", "dask")
ANALYZER_MODULES = ("graspcli.analyzers.sliding", "graspcli.analyzers.rolling", "graspcli.analyzers.gravity_spring",
                    "graspcli.analyzers.contact_dynamics", "graspcli.analyzers.modal", "graspcli.analyzers.closure")

PROBE = """
import json, sys
from graspcli.cli import run
code = run(sys.argv[1:]) if len(sys.argv) > 1 else 0
sys.stdout.flush()
print("\\n@@MODULES@@" + json.dumps(sorted(sys.modules)) + "@@" + str(code))
"""


def loaded_after(*argv: str) -> tuple[int, set[str]]:
    """(exit code, modules in sys.modules) after ``graspcli ARGV`` in a new interpreter
    (no arguments: after importing graspcli.cli only)."""
    done = subprocess.run([sys.executable, "-c", PROBE, *argv], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert "@@MODULES@@" in done.stdout, done.stderr
    modules, code = done.stdout.rsplit("@@MODULES@@", 1)[1].strip().rsplit("@@", 1)
    return int(code), set(json.loads(modules))


def packages(modules: set[str]) -> set[str]:
    return {m.split(".")[0] for m in modules}


@pytest.mark.parametrize("argv", [(), ("--help",), ("--version",), ("analyze", "--help"), ("batch", "--help")],
                         ids=lambda a: " ".join(a) or "import")
def test_importing_the_cli_and_asking_for_help_loads_no_heavy_package(argv):
    code, modules = loaded_after(*argv)
    assert code == 0
    assert not packages(modules) & set(HEAVY), sorted(packages(modules) & set(HEAVY))
    graspcli = {m for m in modules if m.startswith("graspcli")}
    assert graspcli <= {"graspcli", "graspcli.cli", "graspcli.errors"}, sorted(graspcli)


def test_the_check_sees_a_heavy_import():
    """The probe reports what a command imported (the tests above can fail)."""
    code, modules = loaded_after("schema")
    assert code == 0 and "graspcli.spec.schema" in modules and "numpy" in modules


def test_analyzing_a_planar_spec_loads_only_its_analyzers_and_no_validator_or_hdf5():
    code, modules = loaded_after("analyze", str(ROOT / "specs" / "example1.yaml"))
    assert code == 0
    assert {"graspcli.analyzers.sliding", "graspcli.analyzers.rolling"} <= modules
    assert not modules & set(ANALYZER_MODULES[2:]), sorted(modules & set(ANALYZER_MODULES[2:]))
    assert not packages(modules) & {"jsonschema", "h5py", "scipy", "matplotlib", "dask"}


def test_json_output_makes_no_console():
    code, modules = loaded_after("analyze", str(ROOT / "specs" / "example1.yaml"), "--format", "json")
    assert code == 0 and "rich" not in packages(modules)


def test_validating_a_valid_spec_needs_no_jsonschema_and_an_invalid_one_gets_its_message(tmp_path):
    code, modules = loaded_after("validate", str(ROOT / "specs" / "example1.yaml"))
    assert code == 0 and "jsonschema" not in packages(modules)
    bad = tmp_path / "bad.yaml"
    bad.write_text((ROOT / "specs" / "example1.yaml").read_text().replace("format_version: 1", "format_version: 2"))
    code, modules = loaded_after("validate", str(bad))
    assert code == 2 and "jsonschema" in packages(modules)


def test_writing_hdf5_still_loads_h5py(tmp_path):
    code, modules = loaded_after("analyze", str(ROOT / "specs" / "example1.yaml"), "-o", str(tmp_path / "x.h5"))
    assert code == 0 and "h5py" in modules and (tmp_path / "x.h5").exists()
