"""Checks stated once: a sweep point that breaks a check gets the message, field path and value a
single spec with that value raises, vectorized and point by point — the planar section's own
checks, and the schema's bounds for every section."""

from __future__ import annotations

import numpy as np
import pytest

from graspcli import sweep
from graspcli.analyzers import rolling, sliding
from graspcli.spec import load_spec

from tests.conftest import SPECS, analyze_message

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
    return analyze_message(TEXT, {path: value}, analyzer, "example1.yaml")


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


# --- contact dynamics: every check of the section, stacked in the hook and raised by the builder ---

def _contact_dynamics_spec(example: str = "example5_ellipsoid", contact0: dict | None = None, drop: str = "",
                           **section) -> str:
    """An example spec with contact 0's entries (``drop``: one removed) and the section's entries replaced."""
    import yaml

    data = yaml.safe_load((SPECS / f"contact_dynamics_{example}.yaml").read_text())
    sec = data["contact_dynamics"]
    sec.update(section)
    sec["contacts"][0].update(contact0 or {})
    sec["contacts"][0].pop(drop, None)
    data["analyses"] = {"contact-dynamics": {}}
    return yaml.safe_dump(data, sort_keys=False, allow_unicode=True)


_A = float(0.03 / np.sqrt(1 - (0.004 / 0.04) ** 2))  # semi-axis a that keeps (30 mm, 0, 0) on an ellipsoid moved by 4 mm in y
CD_CASES = {
    # spec, {field: (valid value, value that breaks the check)}
    "semi-axis > 0": (_contact_dynamics_spec(), {"contacts[0].object_curvature.ellipsoid[0]": (0.03, -0.03)}),
    "position on the ellipsoid": (_contact_dynamics_spec(), {"contacts[0].object_curvature.ellipsoid[0]": (0.03, 0.031)}),
    "normal of the ellipsoid": (
        _contact_dynamics_spec(contact0={"object_curvature": {"ellipsoid": [0.03, 0.04, 0.05], "center": [0, 0, 0]}}),
        {"contacts[0].object_curvature.ellipsoid[0]": (0.03, _A), "contacts[0].object_curvature.center[1]": (0.0, 0.004)}),
    "sphere radius nonzero": (_contact_dynamics_spec(contact0={"finger_curvature": {"sphere": 0.02}}),
                              {"contacts[0].finger_curvature.sphere": (0.02, 0.0)}),
    "cylinder radius nonzero": (_contact_dynamics_spec(contact0={"finger_curvature": {"cylinder": 0.02}}),
                                {"contacts[0].finger_curvature.cylinder": (0.02, 0.0)}),
    "curvature matrix symmetric": (_contact_dynamics_spec(contact0={"finger_curvature": {"matrix": [[10, 0], [0, 10]]}}),
                                   {"contacts[0].finger_curvature.matrix[0][1]": (0.0, 1.0)}),
    "relative curvature positive definite": (_contact_dynamics_spec(contact0={"finger_curvature": {"sphere": 0.02}}),
                                             {"contacts[0].finger_curvature.sphere": (0.02, -0.01)}),
    "principal curvatures, K_r definite": (
        _contact_dynamics_spec(contact0={"finger_curvature": {"principal": [5, 5], "direction": 0.3}}),
        {"contacts[0].finger_curvature.principal[1]": (5.0, -20.0)}),
    "force pushes": (_contact_dynamics_spec(contact0={"force": [0, 0, -5]}, drop="normal_force"),
                     {"contacts[0].force[2]": (-5.0, 1.0)}),
    "normal force > 0": (_contact_dynamics_spec(), {"contacts[0].normal_force": (5.0, -1.0)}),
    "normal force finite": (_contact_dynamics_spec(), {"contacts[0].normal_force": (5.0, np.inf)}),
    "equilibrium (forces)": (_contact_dynamics_spec(), {"contacts[0].normal_force": (5.0, 6.0)}),
    "equilibrium (tangential force)": (_contact_dynamics_spec(contact0={"tangential_force": [0, 0]}),
                                       {"contacts[0].tangential_force[1]": (0.0, 0.5)}),
    "solid inertia dimension > 0": (_contact_dynamics_spec(), {"inertia.ellipsoid[1]": (0.04, -0.04)}),
    "box inertia dimension > 0": (_contact_dynamics_spec("example6_cube"), {"inertia.box[2]": (0.05, 0.0)}),
    "inertia symmetric": (_contact_dynamics_spec(inertia=[[1e-4, 0, 0], [0, 1e-4, 0], [0, 0, 1e-4]]),
                          {"inertia[0][1]": (0.0, 1e-5)}),
    "inertia positive definite (full)": (_contact_dynamics_spec(inertia=[[1e-4, 0, 0], [0, 1e-4, 0], [0, 0, 1e-4]]),
                                         {"inertia[0][1]": (0.0, 2e-4), "inertia[1][0]": (0.0, 2e-4)}),
    "inertia positive definite (diagonal)": (_contact_dynamics_spec(inertia=[1e-4, 1e-4, 1e-4]),
                                             {"inertia[2]": (1e-4, -1e-4)}),
    "inertia positive definite (principal)": (_contact_dynamics_spec(inertia={"principal": [1e-4, 1e-4, 1e-4]}),
                                              {"inertia.principal[0]": (1e-4, 0.0)}),
}


def _cd_figures(text: str, fields: dict, vectorized: bool, monkeypatch, analyzer: str = "contact-dynamics"):
    """The two points of ``fields`` (field below the analyzer's section → (valid, broken) value),
    by the hook or point by point."""
    from graspcli.analyzers import ANALYZERS

    spec = load_spec("case.yaml", text)
    section = ANALYZERS[analyzer].SECTION
    # the axes name the fields; the points (which may hold what --values cannot spell, inf) are given
    axes = sweep.make_axes(spec, (), tuple(f"{section}.{f}={float(v[0])!r}" for f, v in fields.items()))
    pts = np.array([[v[0] for v in fields.values()], [v[1] for v in fields.values()]])
    with monkeypatch.context() as m:
        if not vectorized:
            m.delattr(ANALYZERS[analyzer], "sweep")
        figs, was = sweep.evaluate(spec, sweep.parse_yaml(spec.text, spec.source), analyzer, axes, pts)
    assert was == vectorized
    return figs


def _cd_single_spec_message(text: str, fields: dict, analyzer: str = "contact-dynamics") -> str:
    """What analyze says of the spec with the broken values (fields below the analyzer's section)."""
    from graspcli.analyzers import ANALYZERS

    section = ANALYZERS[analyzer].SECTION
    return analyze_message(text, {f"{section}.{f}": bad for f, (_, bad) in fields.items()}, analyzer)


@pytest.mark.parametrize("case", CD_CASES)
def test_every_contact_dynamics_check_reads_the_same_in_the_hook_and_in_analyze(case, monkeypatch):
    text, fields = CD_CASES[case]
    fast = _cd_figures(text, fields, True, monkeypatch)
    slow = _cd_figures(text, fields, False, monkeypatch)
    expected = _cd_single_spec_message(text, fields)
    assert list(fast.verdict) == list(slow.verdict)
    assert fast.verdict[0] != "invalid" and fast.verdict[1] == "invalid"
    assert fast.messages[1] == slow.messages[1] == expected
    assert fast.messages[0] == slow.messages[0] == ""
    np.testing.assert_allclose(fast.margin, slow.margin, rtol=1e-9, equal_nan=True)


def test_contact_dynamics_messages_carry_the_point_s_own_value():
    """Two broken points, two different values in their messages (not the first point's)."""
    text, _ = CD_CASES["relative curvature positive definite"]
    spec = load_spec("case.yaml", text)
    axes = sweep.make_axes(spec, (), ("contact_dynamics.contacts[0].finger_curvature.sphere=-0.01,-0.02",))
    figs, was = sweep.evaluate(spec, sweep.parse_yaml(spec.text, spec.source), "contact-dynamics", axes,
                               axes[0].values[:, None])
    assert was
    assert [f"eigenvalues are {12 - 100:.4g} and {18.75 - 100:.4g}" in figs.messages[0],
            f"eigenvalues are {12 - 50:.4g} and {18.75 - 50:.4g}" in figs.messages[1]] == [True, True]


GS_CASES = {
    # the gravity-spring hook's own checks: β_g, the equilibrium (with its residual)
    "cog polar angle": {"cog.beta": (2.0, 4.0)},
    "equilibrium": {"fingers[0].force[0]": (-5 * 2 ** 0.5, -7.5 * 2 ** 0.5)},
}


@pytest.mark.parametrize("case", GS_CASES)
def test_gravity_spring_checks_read_the_same_in_the_hook_and_in_analyze(case, monkeypatch):
    text = (SPECS / "gravity_spring_cone.yaml").read_text()
    fields = GS_CASES[case]
    fast = _cd_figures(text, fields, True, monkeypatch, "gravity-spring")
    slow = _cd_figures(text, fields, False, monkeypatch, "gravity-spring")
    expected = _cd_single_spec_message(text, fields, "gravity-spring")
    assert fast.verdict[0] == slow.verdict[0] != "invalid" and fast.verdict[1] == slow.verdict[1] == "invalid"
    assert fast.messages[1] == slow.messages[1] == expected
    assert fast.messages[0] == slow.messages[0] == ""
