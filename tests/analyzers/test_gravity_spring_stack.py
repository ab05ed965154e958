"""gravity-spring on stacks of specs: analyze_stack gives, spec for spec, the tree (to the bit)
or the error analyze gives that spec alone; one spec's error leaves the others' results."""

from __future__ import annotations

import math

import pytest
import yaml

from graspcli import pipeline
from graspcli.analyzers import gravity_spring as gs
from graspcli.errors import NumericalError, SpecError
from graspcli.spec import load_spec
from conftest import SPECS
from stack_helpers import assert_same_outcomes, outcome, tree_differences

NAME = "gravity-spring"
CONE = "gravity_spring_cone"  # forces in the spring frame, 2 items, solve_delta_z
ALWAYS = "gravity_spring_always_stable"  # displacements, contacts and COG as points, gravity given
FACTORS = (0.8, 0.93, 1.0, 1.07, 1.19, 0.85, 1.12)


def _load(name: str, data: dict, k: int):
    return load_spec(f"{name}-{k}.yaml", text=yaml.safe_dump(data, sort_keys=False, allow_unicode=True))


def _varied(name: str, k: int, factor: float):
    """Example ``name`` with its springs and mass scaled by ``factor`` (still in equilibrium)
    and its COG (CONE) or radial squeeze and gravity (ALWAYS) varied, so that the stack holds
    stable and unstable grasps of different g."""
    data = yaml.safe_load((SPECS / f"{name}.yaml").read_text())
    section = data["gravity_spring"]
    for finger in section["fingers"]:
        finger["stiffness"] = [v * factor for v in finger["stiffness"]]
    if name == CONE:
        data["object"]["mass"] *= factor
        section["cog"]["beta"] = f"{20 + 150 * ((k * 0.618) % 1.0):.3f} deg"  # across β_g*
    else:
        h = 0.5 + k / 4  # g = 9.81 h m/s²: m g scaled with k_z keeps the vertical balance
        data["gravity"] = [0, 0, -9.81 * h]
        data["object"]["mass"] = 3 * factor / h
        for finger in section["fingers"]:
            finger["displacement"][0] = 0.004 + 0.004 * k  # the squeeze takes from the tilt stiffness
    return _load(name, data, k)


def _unbalanced(name: str):
    """Example ``name`` whose in-plane forces do not balance: analyze's SpecError."""
    data = yaml.safe_load((SPECS / f"{name}.yaml").read_text())
    finger = data["gravity_spring"]["fingers"][1]
    if name == CONE:
        finger["force"][0] = -7
    else:
        finger["displacement"][0] = "6 mm"
    return _load(name, data, 99)


@pytest.mark.parametrize("name", [CONE, ALWAYS])
def test_a_stack_of_varied_specs_gives_each_spec_the_tree_or_error_of_analyze(name):
    specs = [_varied(name, k, f) for k, f in enumerate(FACTORS)]
    specs[3] = _unbalanced(name)  # in the middle of the stack
    options = dict(specs[0].analyses.get(NAME, {}))
    assert len({gs.stack_key(s) for s in specs}) == 1
    stacked = gs.analyze_stack(specs, options)
    assert isinstance(stacked[3], SpecError) and stacked[3].path == "gravity_spring.fingers"
    assert str(stacked[3].message).startswith("the grasp is not in equilibrium (eqs. 5–6)")
    alone = [outcome(gs.analyze, s, options) for s in specs]
    assert_same_outcomes(stacked, alone)
    verdicts = {t.attrs["verdict"] for t in stacked if not isinstance(t, Exception)}
    assert verdicts == {"stable", "unstable"}  # the stack crosses the boundary


def test_a_breakdown_in_a_stack_is_that_specs_numerical_error_and_off_balance_specs_are_analyzed():
    specs = [_varied(ALWAYS, k, f) for k, f in enumerate(FACTORS[:5])]
    data = yaml.safe_load(specs[2].text)
    data["gravity_spring"]["fingers"][0]["stiffness"][2] = 1e300  # the Hessian overflows
    specs[2] = _load(ALWAYS, data, 2)
    specs[4] = _unbalanced(ALWAYS)
    options = {"allow_unbalanced": True}
    with pytest.warns(RuntimeWarning):  # the overflow, as analyze alone warns of it
        stacked = gs.analyze_stack(specs, options)
    assert isinstance(stacked[2], NumericalError) and str(stacked[2]) == f"{NAME}: {gs.NOT_FINITE}"
    assert stacked[4].attrs["verdict"] == "not an equilibrium"
    with pytest.warns(RuntimeWarning):
        alone = [outcome(gs.analyze, s, options) for s in specs]
    assert_same_outcomes(stacked, alone)


def test_analyze_many_stacks_the_specs_and_locates_the_error_as_analyze_does():
    specs = [_varied(n, k, f) for n in (CONE, ALWAYS) for k, f in enumerate(FACTORS[:4])]
    specs[5] = _unbalanced(ALWAYS)
    roots = pipeline.analyze_many(specs)
    for spec, root in zip(specs, roots):
        try:
            expected = pipeline.analyze(spec)
        except SpecError as exc:
            assert isinstance(root, SpecError) and (root.path, root.line, str(root)) == (exc.path, exc.line, str(exc))
            assert root.line is not None  # at the fingers in the spec's text
            continue
        assert tree_differences(root, expected) == []
    assert sum(isinstance(r, Exception) for r in roots) == 1


def test_the_stack_key_tells_finger_counts_and_solved_delta_z_apart():
    cone, always = _varied(CONE, 0, 1.0), _varied(ALWAYS, 0, 1.0)
    assert gs.stack_key(cone) == (3, True) and gs.stack_key(always) == (4, False)
    assert math.isfinite(gs.analyze(cone, {})["hessian/eigenvalues"].data[0])
