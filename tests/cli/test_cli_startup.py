"""Start-up hygiene: each command imports what it needs and nothing heavier (no timing here;
the times are bench/startup.py's). Every case runs in a fresh interpreter and reads its
``sys.modules`` after the command."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from tests.conftest import ROOT

# third-party packages that cost start-up time, and graspcli's heavy layers
HEAVY = ("numpy", "scipy", "h5py", "jsonschema", "rich", "yaml", "matplotlib", "dask")
ANALYZER_MODULES = ("graspcli.analyzers.sliding", "graspcli.analyzers.rolling", "graspcli.analyzers.gravity_spring",
                    "graspcli.analyzers.contact_dynamics", "graspcli.analyzers.modal", "graspcli.analyzers.closure")

PROBE = """
import sys
from graspcli.cli import run
code = run(sys.argv[1:]) if len(sys.argv) > 1 else 0
modules = sorted(sys.modules)
import json  # after the list: whether the command needed json is part of what is read
sys.stdout.flush()
print("\\n@@MODULES@@" + json.dumps(modules) + "@@" + str(code))
"""


def run_probe(probe: str, *argv: str, env: dict | None = None) -> subprocess.CompletedProcess:
    """``probe`` run in a new interpreter with ``argv``; standard output is a pipe, not a terminal.
    ``env``: variables set (a value None: removed) on top of this process's environment."""
    environ = dict(os.environ)
    for name, value in (env or {}).items():
        environ.pop(name, None) if value is None else environ.__setitem__(name, value)
    return subprocess.run([sys.executable, "-c", probe, *argv], cwd=ROOT, capture_output=True, text=True,
                          timeout=120, env=environ)


def loaded_after(*argv: str, env: dict | None = None) -> tuple[int, set[str]]:
    """(exit code, modules in sys.modules) after ``graspcli ARGV`` in a new interpreter
    (no arguments: after importing graspcli.cli only)."""
    done = run_probe(PROBE, *argv, env=env)
    assert "@@MODULES@@" in done.stdout, done.stderr
    modules, code = done.stdout.rsplit("@@MODULES@@", 1)[1].strip().rsplit("@@", 1)
    return int(code), set(json.loads(modules))


#: no colour forced, so that the probe's pipe is what rich would see: not a terminal
PLAIN = {"FORCE_COLOR": None, "TTY_COMPATIBLE": None, "TTY_INTERACTIVE": None}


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


@pytest.mark.parametrize("argv", [("analyze", "example1.yaml"), ("analyze", "example1.yaml", "--brief"),
                                  ("validate", "example1.yaml")],
                         ids=" ".join)
def test_text_for_a_pipe_is_written_without_rich(argv):
    """graspcli.layout writes these reports and lines as rich would write them to a pipe
    (tests/test_layout.py compares the texts), so rich's ~30 ms import is not paid."""
    argv = [str(ROOT / "specs" / a) if a.endswith(".yaml") else a for a in argv]
    code, modules = loaded_after(*argv, env=PLAIN)
    assert code == 0 and "rich" not in packages(modules), sorted(m for m in modules if m.startswith("rich"))


def test_a_terminal_still_gets_richs_coloured_report():
    """FORCE_COLOR makes rich treat the pipe as a terminal: the report is rich's, in colour (the
    test above sees rich when it is loaded)."""
    done = run_probe(PROBE, "analyze", str(ROOT / "specs" / "example1.yaml"), env={**PLAIN, "FORCE_COLOR": "1"})
    modules = set(json.loads(done.stdout.rsplit("@@MODULES@@", 1)[1].strip().rsplit("@@", 1)[0]))
    assert "rich.table" in modules and "\x1b[" in done.stdout


def test_reading_a_valid_spec_needs_neither_json_nor_difflib():
    """The schema is used as data (its JSON text is for `graspcli schema`) and a hint for a
    misspelt key only for an invalid spec."""
    code, modules = loaded_after("analyze", str(ROOT / "specs" / "example1.yaml"), env=PLAIN)
    assert code == 0 and not packages(modules) & {"json", "difflib"}, sorted(packages(modules) & {"json", "difflib"})
    code, modules = loaded_after("schema")
    assert code == 0 and "json" in modules


YAML_PROBE = """
import sys
from graspcli.cli import run
code = run(sys.argv[1:])
import yaml, re
pattern = yaml.reader.Reader.NON_PRINTABLE
print("@@" + type(pattern).__name__ + "@@" + str(code))
print("@@" + str(pattern.search("a\x07b") is not None) + "@@" + type(yaml.reader.Reader.NON_PRINTABLE._compiled).__name__)
"""


def test_reading_a_spec_leaves_pyyamls_reader_pattern_uncompiled_until_used():
    """libyaml's loader reads the spec; PyYAML's pure Python reader compiles its pattern (~7 ms)
    only when it is used, and then finds what it found before."""
    done = run_probe(YAML_PROBE, "analyze", str(ROOT / "specs" / "example1.yaml"), "--format", "json")
    first, second = [line for line in done.stdout.splitlines() if line.startswith("@@")]
    assert first == "@@_DeferredPattern@@0", done.stderr
    assert second == "@@True@@Pattern"


def test_a_spec_without_a_hand_does_not_load_the_urdf_reader():
    """The hand section (URDF, xml.etree) is loaded for specs that have one (and for messages)."""
    code, modules = loaded_after("analyze", str(ROOT / "specs" / "example1.yaml"), "--format", "json")
    assert code == 0 and not modules & {"graspcli.spec.hand", "graspcli.spec.urdf", "xml.etree.ElementTree"}
    code, modules = loaded_after("analyze", str(ROOT / "specs" / "example1_urdf.yaml"), "--format", "json")
    assert code == 0 and {"graspcli.spec.hand", "xml.etree.ElementTree"} <= modules


@pytest.mark.parametrize("argv", [("--help",), ("analyze", "--help"), ("bogus",)], ids=" ".join)
def test_help_and_usage_errors_do_not_load_shutil(argv):
    """click imports shutil (and with it zlib, bz2, lzma) for the terminal's width; graspcli's
    context finds the width as shutil would."""
    code, modules = loaded_after(*argv)
    assert code in (0, 2) and "shutil" not in modules


@pytest.mark.parametrize("columns, lines", [(None, None), ("100", None), ("57", "10"), ("abc", None), ("-5", "3"),
                                            ("0", None), (" 90", None), (None, "20")])
def test_the_help_width_is_the_one_shutil_gives(monkeypatch, columns, lines):
    import shutil

    from graspcli.cli import _terminal_columns

    for name, value in (("COLUMNS", columns), ("LINES", lines)):
        monkeypatch.delenv(name, raising=False) if value is None else monkeypatch.setenv(name, value)
    assert _terminal_columns() == shutil.get_terminal_size().columns


@pytest.mark.parametrize("argv, status", [(("analyze", "no-such-spec.yaml"), 2), (("analyze",), 2),
                                          (("analyze", "specs/example1.yaml", "--detail", "--brief"), 2)],
                         ids=lambda a: " ".join(a) if isinstance(a, tuple) else str(a))
def test_error_messages_are_written_without_rich(argv, status):
    """An error is one line of text: standard error gets it as rich would write it there."""
    code, modules = loaded_after(*argv, env=PLAIN)
    assert code == status and "rich" not in packages(modules)
