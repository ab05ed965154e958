"""Shared fixtures: paths of the example specs and a builder of spec variants."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
SPECS = ROOT / "specs"


@pytest.fixture
def example1_path() -> Path:
    return SPECS / "example1.yaml"


@pytest.fixture
def example1_text(example1_path) -> str:
    return example1_path.read_text()


@pytest.fixture
def example1_data(example1_text) -> dict:
    return yaml.safe_load(example1_text)


def mutate(data: dict, path: list, value):
    """Set (or, with ``value`` KeyError, delete) the field at ``path`` of plain spec data; for
    building one bad spec per test case from a good one."""
    node = data
    for key in path[:-1]:
        node = node[key]
    if value is KeyError:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return data


# A spec that fails numerically: a finger of three parallel prismatic joints (its Jacobian
# has rank < 3: exit 3, naming the finger).
SINGULAR = """format_version: 1
name: singular
planar:
  fingers:
    - name: piston
      joint_defaults: {stiffness: 100}
      joints:
        - {type: prismatic}
        - {type: prismatic, transform: [{tx: 0.01}]}
        - {type: prismatic, transform: [{tx: 0.01}]}
      tip: [{tx: 0.01}]
      contact: {object_frame: [{tx: 0.02}, {rz: pi}], kappa_object: 100, kappa_finger: 0, normal_force: 1}
analyses:
  sliding: {allow_unbalanced: true}
"""


def validate_text(tmp_path, text: str) -> tuple[int, str]:
    """``graspcli validate`` on ``text`` written to a file: (exit code, stdout + stderr)."""
    import io

    from rich.console import Console

    from graspcli.cli import Environment, run

    spec = tmp_path / "s.yaml"
    spec.write_text(text)
    env = Environment(stdout=Console(file=io.StringIO(), width=300), stderr=Console(file=io.StringIO(), width=300))
    code = run(["validate", str(spec)], env)
    return code, env.stdout.file.getvalue() + env.stderr.file.getvalue()


def analyze_message(text: str, values: dict, analyzer: str, source: str = "case.yaml") -> str:
    """What ``graspcli analyze`` says of the spec ``text`` with the fields at concrete paths set to
    ``values``: "<field path>: <message>" of the SpecError the build or the analyzer raises (the
    referee of the sweeps' per-point messages)."""
    from graspcli import sweep
    from graspcli.analyzers import ANALYZERS
    from graspcli.errors import SpecError
    from graspcli.spec.build import spec_from_document
    from graspcli.spec.load import parse_yaml

    doc = parse_yaml(text, source)
    for path, value in values.items():
        sweep.set_value(doc.data, path, value)
    try:
        spec = spec_from_document(doc, source, text)
        ANALYZERS[analyzer].analyze(spec, dict(spec.analyses.get(analyzer, {})))
    except SpecError as exc:
        return f"{exc.path}: {exc.message}"
    raise AssertionError("the spec was accepted")
