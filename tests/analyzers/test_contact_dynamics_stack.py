"""contact-dynamics on stacks of specs: analyze_stack gives, spec for spec, the tree (to the
bit) or the error analyze gives that spec alone — opposed contacts (4 structural zeros) and
not (2) in one stack, an unbalanced spec and an overflowing one in the middle of it."""

from __future__ import annotations

import copy

import numpy as np
import pytest
import yaml

from graspcli import pipeline
from graspcli.analyzers import contact_dynamics as cd
from graspcli.errors import NumericalError, SpecError
from graspcli.spec import load_spec
from contact_dynamics_specs import EXAMPLE5, EXAMPLE6, GeneralGrasp, load_example
from stack_helpers import assert_same_outcomes, outcome, tree_differences

NAME = "contact-dynamics"


def _load(data: dict, k: int):
    data = copy.deepcopy(data)
    data.setdefault("format_version", 1)
    data["name"] = f"variant-{k}"
    return load_spec(f"variant-{k}.yaml", text=yaml.safe_dump(data, sort_keys=False, allow_unicode=True))


def _scaled(data: dict, factor: float) -> dict:
    """The grip forces and rolling resistances scaled by ``factor`` (still in equilibrium)."""
    data = copy.deepcopy(data)
    section = data["contact_dynamics"]
    if "rolling_resistance" in section:
        section["rolling_resistance"] *= factor
    for c in section["contacts"]:
        for key in ("normal_force", "rolling_resistance"):
            if key in c:
                c[key] *= factor
        if "force" in c:
            c["force"] = [v * factor for v in c["force"]]
    return data


def _cube(radius: float) -> dict:
    """Example 6 with spherical fingertips of ``radius`` (m): stable iff it is above d/2 = 25 mm."""
    data = load_example(EXAMPLE6)
    for c in data["contact_dynamics"]["contacts"]:
        c["finger_curvature"] = {"sphere": radius}
    return data


def _stack() -> list:
    """Examples 5 and 6 (opposed contacts) and a general grasp (not opposed), varied; an
    unbalanced spec at index 3 and an overflowing one at index 6."""
    datas = [_scaled(load_example(EXAMPLE5), 0.8), _scaled(_cube(0.03), 1.1), GeneralGrasp().spec(),
             None, _scaled(_cube(0.02), 0.9), _scaled(GeneralGrasp().spec(), 1.2), None,
             _scaled(load_example(EXAMPLE5), 1.15)]
    unbalanced = load_example(EXAMPLE6)
    unbalanced["contact_dynamics"]["contacts"][0]["normal_force"] = 5
    overflowing = load_example(EXAMPLE6)
    for c in overflowing["contact_dynamics"]["contacts"]:
        c["normal_force"] = 1e308
    datas[3], datas[6] = unbalanced, overflowing
    for d in datas:
        d.pop("analyses", None)
    return [_load(d, k) for k, d in enumerate(datas)]


@pytest.mark.parametrize("options", [{}, {"dissipation": "local"}, {"allow_unbalanced": True}])
def test_a_stack_of_varied_specs_gives_each_spec_the_tree_or_error_of_analyze(options):
    specs = _stack()
    assert len({cd.stack_key(s) for s in specs}) == 1
    with np.errstate(over="ignore", invalid="ignore"):  # the overflowing spec: A is not finite
        stacked = cd.analyze_stack(specs, options)
        alone = [outcome(cd.analyze, s, options) for s in specs]
    assert_same_outcomes(stacked, alone)
    assert isinstance(stacked[6], NumericalError) and str(stacked[6]) == f"{NAME}: {cd.NOT_FINITE}"
    if options.get("allow_unbalanced"):
        assert stacked[3].attrs["equilibrium"] is False
    else:
        assert isinstance(stacked[3], SpecError) and stacked[3].path == "contact_dynamics.contacts"
        assert stacked[3].message.startswith("the contact forces are not in equilibrium")
    trees = [t for t in stacked if not isinstance(t, Exception)]
    assert {t.attrs["structural_zeros"] for t in trees} == ({1, 2} if options.get("dissipation") == "local" else {2, 4})
    assert {t.attrs["verdict"] for t in trees} == {"stable", "unstable"}
    assert any(t.attrs["special_class"] for t in trees) and not all(t.attrs["special_class"] for t in trees)


def test_analyze_many_stacks_the_specs_and_locates_the_error_as_analyze_does():
    specs = _stack()
    with np.errstate(over="ignore", invalid="ignore"):
        roots = pipeline.analyze_many(specs)
        for spec, root in zip(specs, roots):
            try:
                expected = pipeline.analyze(spec)
            except (SpecError, NumericalError) as exc:
                assert type(root) is type(exc) and str(root) == str(exc)
                assert getattr(root, "line", None) == getattr(exc, "line", None)
                continue
            assert tree_differences(root, expected) == []
    assert [i for i, r in enumerate(roots) if isinstance(r, Exception)] == [3, 6]
    assert roots[3].line is not None  # at the contacts in the spec's text
