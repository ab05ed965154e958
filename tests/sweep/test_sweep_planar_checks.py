"""The planar section's checks are stated once: a sweep point that breaks one gets the message,
field path and value a single spec with that value raises (vectorized and point by point)."""

from __future__ import annotations

import numpy as np
import pytest

from graspcli import sweep
from graspcli.analyzers import rolling, sliding
from graspcli.errors import SpecError
from graspcli.spec import load_spec

from tests.conftest import SPECS

TEXT = (SPECS / "example1.yaml").read_text()
CASES = {
    # field varied, values (the second breaks a check), analyzer
    "curvature sum": ("fingers[0].contact.kappa_object", "100,-400", "sliding"),
    "normal force": ("fingers[1].contact.normal_force", "10,-2", "rolling"),
    "equilibrium": ("fingers[0].contact.normal_force", "10,20", "rolling"),
    "joint stiffness": ("fingers[0].joints[2].stiffness", "10,-1", "rolling"),
    "tangential force under sliding": ("fingers[0].contact.tangential_force", "0,1", "sliding"),
}


def _figures(assignment: str, analyzer: str, vectorized: bool, monkeypatch):
    spec = load_spec("example1.yaml", TEXT)
    axes = sweep.make_axes(spec, (), (assignment,))
    if not vectorized:
        monkeypatch.delattr({"sliding": sliding, "rolling": rolling}[analyzer], "sweep")
    figs, was = sweep.evaluate(spec, sweep.parse_yaml(spec.text, spec.source), analyzer, axes,
                               axes[0].values[:, None])
    assert was == vectorized
    return figs, axes[0]


def _single_spec_message(path: str, value: float, analyzer: str) -> str:
    """What analyze says of a spec with that value: "<field path>: <message>"."""
    from graspcli.spec.load import parse_yaml
    from graspcli.spec.build import spec_from_document

    doc = parse_yaml(TEXT, "example1.yaml")
    sweep.set_value(doc.data, path, value)
    try:
        spec = spec_from_document(doc, "example1.yaml", TEXT)
        {"sliding": sliding, "rolling": rolling}[analyzer].analyze(spec, dict(spec.analyses.get(analyzer, {})))
    except SpecError as exc:
        return f"{exc.path}: {exc.message}"
    raise AssertionError("the spec was accepted")


@pytest.mark.parametrize("case", CASES)
def test_a_broken_check_reads_the_same_in_the_sweep_and_in_analyze(case, monkeypatch):
    field, values, analyzer = CASES[case]
    fast, axis = _figures(f"{field}={values}", analyzer, True, monkeypatch)
    slow, _ = _figures(f"{field}={values}", analyzer, False, monkeypatch)
    expected = _single_spec_message(axis.targets[0], float(axis.values[1]), analyzer)
    assert list(fast.verdict) == list(slow.verdict) == [fast.verdict[0], "invalid"]
    assert fast.verdict[0] != "invalid"
    assert fast.messages[1] == slow.messages[1] == expected
    assert fast.messages[0] == slow.messages[0] == ""


def test_the_messages_carry_the_value_and_the_path():
    spec = load_spec("example1.yaml", TEXT)
    axes = sweep.make_axes(spec, (), ("fingers[0].contact.kappa_object=-300,-250",))
    figs, _ = sweep.evaluate(spec, sweep.parse_yaml(spec.text, spec.source), "sliding", axes, axes[0].values[:, None])
    assert figs.messages.tolist() == [
        f"planar.fingers[0].contact.kappa_finger: kappa_object + kappa_finger must be > 0 for a single-point "
        f"contact, got {v:g} + 200 = {v + 200:g} 1/m" for v in (-300, -250)]
