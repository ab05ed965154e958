"""Checks stated once: a sweep point that breaks a check gets the message, field path and value a
single spec with that value raises, vectorized and point by point — the planar section's own
checks, and the schema's bounds for every section."""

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


@pytest.mark.parametrize("spec_name,assignment,analyzer", [
    ("gravity_spring_cone.yaml", "object.mass=4,-1", "gravity-spring"),
    ("modal_three_finger_cylinder.yaml", "modal.contacts[*].finger.joint_defaults.stiffness=10,-1", "modal"),
    ("contact_dynamics_example5_ellipsoid.yaml", "contacts[*].rolling_resistance=0.001,-1", "contact-dynamics"),
])
def test_a_value_the_schema_refuses_reads_the_same_in_every_hook_and_point_by_point(spec_name, assignment,
                                                                                    analyzer, monkeypatch):
    """Whatever the section's hook would say, the schema speaks first, as in analyze."""
    from graspcli.analyzers import ANALYZERS

    spec = load_spec(spec_name, (SPECS / spec_name).read_text())
    axes = sweep.make_axes(spec, (), (assignment,))
    doc = sweep.parse_yaml(spec.text, spec.source)
    pts = axes[0].values[:, None]
    fast, was = sweep.evaluate(spec, doc, analyzer, axes, pts)
    assert was
    monkeypatch.delattr(ANALYZERS[analyzer], "sweep")
    slow, was = sweep.evaluate(spec, doc, analyzer, axes, pts)
    assert not was
    assert list(fast.verdict[1:]) == list(slow.verdict[1:]) == ["invalid"]
    assert fast.messages[1] == slow.messages[1] and ", got -1" in fast.messages[1]
    assert fast.verdict[0] == slow.verdict[0] != "invalid"
