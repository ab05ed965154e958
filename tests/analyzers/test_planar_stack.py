"""The planar analyzers on stacks of specs: each spec's group exactly as ``analyze`` gives it.

A batch hands ``analyze_stack`` the specs of one structure (:func:`planar_result.stack_key`)
together; the stack must change nothing a spec's result says — values, verdict, reason, the
failure of an invalid spec (message and field path) — and one spec's failure must not touch
the others.
"""

from __future__ import annotations

import contextlib
import copy

import numpy as np
import pytest

from graspcli import pipeline
from graspcli.analyzers import ANALYZERS
from graspcli.errors import NumericalError, SpecError

from tests.analyzers import planar_cases as cases
from tests.io.result_trees import assert_same_tree


def _scaled(d: dict, factor: float) -> dict:
    """The case with every joint spring scaled by ``factor`` and both curvatures of every contact
    by 1/factor (forces kept: still in equilibrium; the verdict may change, which is the point)."""
    d = copy.deepcopy(d)
    for f in d["planar"]["fingers"]:
        for j in f.get("joints", []):
            if "stiffness" in j:
                j["stiffness"] = j["stiffness"] * factor
        if "stiffness" in f.get("joint_defaults", {}):
            f["joint_defaults"]["stiffness"] = f["joint_defaults"]["stiffness"] * factor
        c = f["contact"]
        for key in ("kappa_object", "kappa_finger"):
            if isinstance(c.get(key), (int, float)):
                c[key] = c[key] / factor
    return d


def _variants(name: str, factors=(1.0, 0.5, 2.0, 0.05, 7.0)) -> list:
    return [cases.load_data(_scaled(cases.case_data(name), k), f"{name}-{i}.yaml") for i, k in enumerate(factors)]


def _options(spec, analyzer: str) -> dict:
    return dict(spec.analyses.get(analyzer, {}))


def _each(analyzer: str, specs) -> list:
    out = []
    for spec in specs:
        try:
            out.append(ANALYZERS[analyzer].analyze(spec, _options(spec, analyzer)))
        except (SpecError, NumericalError) as exc:
            out.append(exc)
    return out


@contextlib.contextmanager
def _stack_calls(module):
    """The (stack, options) of every ``analyze_stack`` call of ``module`` inside the block
    (stacks of one included: ``analyze`` goes through it too)."""
    calls, original = [], module.analyze_stack

    def spy(stack, options):
        calls.append((list(stack), options))
        return original(stack, options)

    module.analyze_stack = spy
    try:
        yield calls
    finally:
        module.analyze_stack = original


def _assert_same_outcomes(stacked, single) -> None:
    assert len(stacked) == len(single)
    for a, b in zip(stacked, single):
        if isinstance(b, Exception):
            assert type(a) is type(b) and str(a) == str(b) and getattr(a, "path", None) == getattr(b, "path", None)
        else:
            assert_same_tree(a, b)


@pytest.mark.parametrize("analyzer", ["sliding", "rolling"])
@pytest.mark.parametrize("name", sorted(cases.CASES))
def test_a_stack_of_varied_specs_gives_each_spec_its_own_result(analyzer, name):
    specs = _variants(name)
    if analyzer not in specs[0].analyses:
        pytest.skip(f"{name} is not analyzed with {analyzer}")
    module = ANALYZERS[analyzer]
    assert len({module.stack_key(s) for s in specs}) == 1
    stacked = module.analyze_stack(specs, _options(specs[0], analyzer))
    single = _each(analyzer, specs)
    _assert_same_outcomes(stacked, single)
    verdicts = {g.attrs["verdict"] for g in single if not isinstance(g, Exception)}
    if name == "example1" and analyzer == "rolling":  # the scaling moves the grasp across the boundary
        assert verdicts == {"stable", "unstable"}


def test_an_unbalanced_spec_in_a_stack_fails_alone_with_its_own_message():
    good = _variants("example1", (1.0, 2.0))
    bad = cases.case_data("example1")
    bad["planar"]["fingers"][0]["contact"]["normal_force"] = 12.0
    specs = [good[0], cases.load_data(bad, "bad.yaml"), good[1]]
    stacked = ANALYZERS["sliding"].analyze_stack(specs, {})
    assert isinstance(stacked[1], SpecError)
    assert stacked[1].path == "planar.fingers" and "not in wrench equilibrium" in str(stacked[1])
    assert stacked[1].file == "bad.yaml"
    _assert_same_outcomes(stacked, _each("sliding", specs))


def test_a_tangential_force_under_sliding_fails_alone_before_the_reduction():
    good = _variants("example1", (1.0,))
    bad = cases.case_data("example1")
    bad["planar"]["fingers"][1]["contact"]["tangential_force"] = 1.0
    specs = [cases.load_data(bad, "bad.yaml"), good[0]]
    stacked = ANALYZERS["sliding"].analyze_stack(specs, {})
    assert isinstance(stacked[0], SpecError) and stacked[0].path == "planar.fingers[1].contact.tangential_force"
    _assert_same_outcomes(stacked, _each("sliding", specs))


def test_a_breakdown_at_one_spec_leaves_the_others_their_results():
    """A stretched finger (every joint angle 0: its Jacobian has rank 2) breaks the reduction
    down at that spec only: the stack is redone spec by spec, the broken spec gets analyze's
    NumericalError, the rest their groups."""
    bad = cases.case_data("example1")
    right = bad["planar"]["fingers"][0]
    for j in right["joints"]:
        j["transform"] = [t for t in j["transform"] if "rz" not in t]
    right["tip"] = [t for t in right["tip"] if "rz" not in t]
    del right["base"]  # placed so that the stretched chain meets its contact
    specs = _variants("example1", (1.0,)) + [cases.load_data(bad, "broken.yaml")] + _variants("example1", (3.0,))
    single = _each("rolling", specs)
    assert isinstance(single[1], NumericalError) and "singular" in str(single[1])
    _assert_same_outcomes(ANALYZERS["rolling"].analyze_stack(specs, _options(specs[0], "rolling")), single)


def test_analyze_many_stacks_specs_by_structure_and_keeps_their_order():
    """Specs of two structures interleaved: analyze_many groups each analyzer's specs by
    stack_key and options, and returns every root in the order given, equal to analyze's."""
    specs = []
    for a, b in zip(_variants("example1", (1.0, 0.5, 2.0)), _variants("gravity_concave_redundant", (1.0, 0.5, 2.0))):
        specs += [a, b]
    with _stack_calls(ANALYZERS["sliding"]) as calls:
        roots = pipeline.analyze_many(specs)
    assert sorted(len(stack) for stack, _ in calls) == [3, 3]
    for spec, root in zip(specs, roots):
        assert_same_tree(root, pipeline.analyze(spec))


def test_a_stacked_call_that_breaks_is_retried_spec_by_spec(monkeypatch):
    """A bug that only one spec triggers fails that spec alone (status "error" in a batch),
    even though it broke the stacked call of all of them."""
    specs = _variants("example1", (1.0, 2.0, 3.0))
    module = ANALYZERS["sliding"]
    original = module.analyze_stack

    def buggy(stack, options):
        if any(s.source == "example1-1.yaml" for s in stack):
            raise RuntimeError("a bug this spec triggers")
        return original(stack, options)

    monkeypatch.setattr(module, "analyze_stack", buggy)
    roots = pipeline.analyze_many(specs)
    assert isinstance(roots[1], RuntimeError)
    monkeypatch.undo()
    for i in (0, 2):
        assert_same_tree(roots[i], pipeline.analyze(specs[i]))


def test_each_grasp_of_a_stack_is_judged_in_equilibrium_by_its_own_reach():
    """The moment tolerance scales with each grasp's own contact distance, not the stack's
    largest: the balance of a small grasp stacked with a large one is its own."""
    from graspcli.analyzers import planar as pl

    small = _variants("example1", (1.0,))[0]
    fi_small = [pl.finger_inputs(f, small.planar.object_pose, small.gravity) for f in small.planar.fingers]
    G = np.array([[0.0, 0.0, 1e-9]])  # a residual moment within 1e-6 of 10 N × 0.02 m, not of 10 N × 20 m
    far = [dict(vars(fi)) for fi in fi_small]
    stacked = []
    for fi, f in zip(fi_small, far):
        tip = fi.tip_in_object.copy()
        tip[:2, 2] *= 1000.0
        stacked.append(pl.FingerInputs(**{**f, "tip_in_object": np.stack([fi.tip_in_object, tip]),
                                          "w": np.stack([fi.w, fi.w])}))
    alone = pl.balanced(G, fi_small, 1e-9)
    together = pl.balanced(np.repeat(G, 2, axis=0), stacked, 1e-9)
    assert together[0] == alone[0]
    assert not alone[0] and together[1]


def test_specs_with_other_options_are_not_stacked_together():
    """Equal structure, different analyzer options (rolling's weights): two stacks, each spec
    analyzed with its own options."""
    a, b = cases.case_data("example1"), cases.case_data("example1")
    b["analyses"]["rolling"]["weights"] = [0.002, 0.001, 0.01]
    specs = [cases.load_data(a, "a.yaml"), cases.load_data(b, "b.yaml"), cases.load_data(a, "c.yaml")]
    with _stack_calls(ANALYZERS["rolling"]) as calls:
        roots = pipeline.analyze_many(specs)
    assert sorted([s.source for s in stack] for stack, _ in calls) == [["a.yaml", "c.yaml"], ["b.yaml"]]
    for spec, root in zip(specs, roots):
        assert_same_tree(root, pipeline.analyze(spec))


def test_a_spec_whose_first_analyzer_fails_is_not_analyzed_further():
    """As analyze stops at a spec's first failing analyzer, analyze_many does not run the later
    ones for it (rolling never sees the spec that sliding refused); the error is sliding's."""
    bad = cases.case_data("example1")
    bad["planar"]["fingers"][1]["contact"]["tangential_force"] = 1.0
    specs = _variants("example1", (1.0, 2.0)) + [cases.load_data(bad, "bad.yaml")]
    with _stack_calls(ANALYZERS["rolling"]) as calls:
        roots = pipeline.analyze_many(specs)
    assert [s.source for stack, _ in calls for s in stack] == ["example1-0.yaml", "example1-1.yaml"]
    assert isinstance(roots[2], SpecError) and roots[2].path == "planar.fingers[1].contact.tangential_force"
    with pytest.raises(SpecError) as single:
        pipeline.analyze(specs[2])
    assert str(single.value) == str(roots[2])
