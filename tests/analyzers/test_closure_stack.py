"""The closure analyzer on stacks of specs: ``analyze_stack`` gives every spec the tree (or the
error) it gets alone, whatever else is in the stack — in closure, not in closure, the origin
outside the hull (LP infeasible), on its boundary, rank short, rejected, not computable — and
the stacked linear program (:func:`wrench_space.positive_span_many`) against a referee that
solves each grasp's LP on its own with scipy."""

from __future__ import annotations

import math
import os

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from graspcli import pipeline
from graspcli.analyzers import closure
from graspcli.analyzers import wrench_space as ws
from graspcli.diff import diff_trees
from graspcli.spec import load_spec
from tests.analyzers.closure_stack_cases import all_cases, planar_cases, spatial_cases

EXAMPLES = int(os.environ.get("GRASPCLI_HYPOTHESIS_EXAMPLES", "40"))
SETTINGS = settings(max_examples=EXAMPLES, deadline=None, database=None, print_blob=True,
                    derandomize="GRASPCLI_HYPOTHESIS_EXAMPLES" not in os.environ,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


def _alone(spec, options):
    try:
        return closure.analyze(spec, options)
    except Exception as exc:  # the spec's own error: the stack must return it in its place
        return exc


def _assert_same(stacked, alone, label):
    if isinstance(alone, Exception):
        assert type(stacked) is type(alone) and str(stacked) == str(alone), label
        return
    assert not isinstance(stacked, Exception), (label, stacked)
    assert stacked.attrs["verdict"] == alone.attrs["verdict"], label
    for key in ("force_closure", "form_closure", "wrench_rank", "reason", "epsilon_linf_note"):
        assert stacked.attrs[key] == alone.attrs[key], (label, key)
    assert diff_trees(stacked, alone) == [], label


def _lp_outcome(tree) -> str:
    t = tree.attrs["lp_min_weight"]
    return "infeasible" if math.isnan(t) else "zero" if abs(t) < 1e-6 else "positive"


@pytest.mark.parametrize("cases", [planar_cases(3), planar_cases(4), spatial_cases(3), spatial_cases(4)],
                         ids=["planar-3", "planar-4", "spatial-3", "spatial-4"])
def test_a_stack_of_varied_contact_sets_gives_every_spec_what_it_gets_alone(cases):
    specs = [load_spec("<case>", text) for _, text in cases]
    options = specs[0].analyses["closure"]
    same = [(label, s) for (label, _), s in zip(cases, specs) if s.analyses["closure"] == options]
    assert len({closure.stack_key(s) for _, s in same}) == 1  # one structure: one stack in a batch
    labels, members = zip(*same)
    alone = [_alone(s, options) for s in members]
    stacked = closure.analyze_stack(list(members), options)
    assert len(stacked) == len(members)
    for label, got, want in zip(labels, stacked, alone):
        _assert_same(got, want, label)
    # the stack held every kind of outcome, so each was checked next to the others
    trees = [a for a in alone if not isinstance(a, Exception)]
    verdicts = {t.attrs["verdict"].split(":")[0] for t in trees}
    assert {"stable", "unstable"} <= verdicts
    assert {"positive", "zero", "infeasible"} <= {_lp_outcome(t) for t in trees}
    assert any(t.attrs["wrench_rank"] < (3 if t.attrs["dimension"] == "planar" else 6) for t in trees)
    assert any(isinstance(a, Exception) for a in alone)


def test_a_batch_of_every_case_gives_each_spec_its_own_result_and_error():
    """Through pipeline.analyze_many, which stacks the specs by options and structure."""
    cases = all_cases()
    specs = [load_spec("<case>", text) for _, text in cases]
    many = pipeline.analyze_many(specs, ("closure",))
    kinds = set()
    for (label, _), spec, root in zip(cases, specs, many):
        try:
            alone = pipeline.analyze(spec, ("closure",))
        except Exception as exc:
            alone = exc
        if isinstance(alone, Exception):
            kinds.add(type(alone).__name__)
            assert type(root) is type(alone) and str(root) == str(alone), label
        else:
            _assert_same(root["closure"], alone["closure"], label)
    assert {"SpecError", "NumericalError"} <= kinds


def test_the_stack_key_separates_contact_counts_and_dimensions():
    keys = {label: closure.stack_key(load_spec("<case>", text)) for label, text in all_cases()}
    assert keys["planar3-disc-mu0.4"] == keys["planar3-one-side-frictionless"]
    assert len({keys["planar3-disc-mu0.4"], keys["planar4-disc-mu0.4"], keys["spatial3-ring-mu0.3"],
                keys["spatial4-ring-mu0.3"]}) == 4


# --- the stacked LP against one LP per grasp ---------------------------------------------------


def referee_lp(w) -> float:
    """t*·K of max t s.t. Σ λ_k w_k = 0, Σ λ_k = 1, λ_k ≥ 0, λ_k ≥ t, t ≤ 1/K on the wrenches divided
    by their largest entry — one grasp, its own HiGHS call; NaN when infeasible."""
    from scipy.optimize import linprog

    w = np.asarray(w, float)
    w = w / max(np.max(np.abs(w)), np.finfo(float).tiny)
    K, D = w.shape
    # variables (λ_1 … λ_K, t); minimise −t
    A_eq = np.zeros((D + 1, K + 1))
    A_eq[:D, :K] = w.T
    A_eq[D, :K] = 1.0
    A_ub = np.zeros((K, K + 1))
    A_ub[:, :K] = -np.eye(K)
    A_ub[:, K] = 1.0
    res = linprog(np.r_[np.zeros(K), -1.0], A_ub=A_ub, b_ub=np.zeros(K), A_eq=A_eq,
                  b_eq=np.r_[np.zeros(D), 1.0], bounds=[(0, None)] * K + [(None, 1.0 / K)], method="highs")
    return res.x[-1] * K if res.status == 0 else math.nan


@st.composite
def wrench_sets(draw):
    """A (K, D) wrench set of one of the kinds: random about the origin, shifted (origin often
    outside), flat (rank short), on the boundary (an opposed pair in a plane through the origin
    and points on one side of it), a single direction; times a magnitude."""
    K, D = draw(st.sampled_from([(3, 3), (4, 3), (6, 3), (8, 3), (6, 6), (12, 6), (24, 6)]))
    seed = draw(st.integers(0, 2**32 - 1))
    kind = draw(st.sampled_from(["random", "shifted", "flat", "boundary", "ray"]))
    g = np.random.default_rng(seed)
    w = g.normal(size=(K, D))
    if kind == "shifted":
        w += g.normal(size=D) * draw(st.floats(0.1, 3.0))
    elif kind == "flat":
        w[:, g.integers(D)] = 0.0
    elif kind == "boundary":
        u = g.normal(size=D)
        u /= np.linalg.norm(u)
        w -= np.outer(w @ u, u)
        w[2:] += np.outer(np.abs(g.normal(size=K - 2)), u)
        w[1] = -w[0]
    elif kind == "ray":
        w = np.outer(g.uniform(0.5, 2.0, size=K), g.normal(size=D))
    return w * draw(st.sampled_from([1e-3, 1.0, 1e4]))


@SETTINGS
@given(st.lists(wrench_sets(), min_size=1, max_size=14))
def test_the_stacked_lp_gives_each_grasp_the_t_star_of_its_own_lp(sets):
    by_shape: dict[tuple, list] = {}
    for w in sets:
        by_shape.setdefault(w.shape, []).append(w)
    stacks = [np.stack(v) for v in by_shape.values()]
    for W, (closed, t_star, rank) in zip(stacks, ws.positive_span_many(stacks)):
        want = np.array([referee_lp(w) for w in W])
        np.testing.assert_array_equal(np.isnan(t_star), np.isnan(want))
        ok = ~np.isnan(want)
        np.testing.assert_allclose(t_star[ok], want[ok], rtol=1e-7, atol=1e-9)
        full = np.array([np.linalg.matrix_rank(w / np.max(np.abs(w))) for w in W]) == W.shape[-1]
        np.testing.assert_array_equal(closed, full & (np.nan_to_num(want, nan=-1.0) > 1e-9))


def test_a_mixed_stack_costs_two_lps_and_one_per_boundary_grasp(monkeypatch):
    """Closed, open and infeasible grasps are decided by the two stacked LPs; only a grasp with the
    origin on its hull's boundary (t* = 0, decided by tolerances) gets an LP of its own."""
    import scipy.optimize

    calls = []
    real = scipy.optimize.linprog
    monkeypatch.setattr(scipy.optimize, "linprog", lambda *a, **k: calls.append(1) or real(*a, **k))
    g = np.random.default_rng(3)
    inside = g.normal(size=(30, 8, 3))
    inside -= inside.mean(axis=1, keepdims=True)  # the centroid at the origin: t* > 0
    outside = g.normal(size=(20, 8, 3)) + np.array([5.0, 0, 0])  # every wrench pushes along +x
    boundary = np.zeros((2, 8, 3))
    boundary[:, :, :2] = g.normal(size=(2, 8, 2))
    boundary[:, :, 2] = np.abs(g.normal(size=(2, 8)))  # one side of the plane z = 0 …
    boundary[:, 1, :] = -boundary[:, 0, :] * np.array([1, 1, -1])  # … with an opposed pair in it
    boundary[:, 0, 2] = boundary[:, 1, 2] = 0.0
    W = np.concatenate([inside, outside, boundary])
    closed, t_star, _ = ws.positive_span_many([W])[0]
    assert np.all(t_star[:30] > 0) and np.all(closed[:30])
    assert np.all(np.isnan(t_star[30:50]))
    np.testing.assert_allclose(t_star[50:], 0.0, atol=1e-9)
    assert len(calls) == 2 + 2
    want = np.array([referee_lp(w) for w in W])
    np.testing.assert_array_equal(np.isnan(t_star), np.isnan(want))
    np.testing.assert_allclose(t_star[~np.isnan(want)], want[~np.isnan(want)], rtol=1e-7, atol=1e-9)


def test_a_stack_larger_than_one_lp_is_solved_in_chunks_with_the_same_answers(monkeypatch):
    import scipy.optimize

    calls = []
    real = scipy.optimize.linprog
    monkeypatch.setattr(scipy.optimize, "linprog", lambda *a, **k: calls.append(1) or real(*a, **k))
    monkeypatch.setattr(ws, "_LP_CHUNK", 60)  # a few blocks per stacked LP
    g = np.random.default_rng(11)
    planar = g.normal(size=(25, 6, 3)) + g.normal(size=(25, 1, 3)) * 0.8  # origin inside or outside
    spatial = g.normal(size=(9, 12, 6)) + g.normal(size=(9, 1, 6)) * 0.5
    spatial[:4] -= spatial[:4].mean(axis=1, keepdims=True)  # these with the origin inside
    got = ws.positive_span_many([planar, spatial])
    assert len(calls) > 4  # several stacked LPs per stage
    for W, (_, t_star, _) in zip((planar, spatial), got):
        want = np.array([referee_lp(w) for w in W])
        assert 0 < np.isnan(want).sum() < len(W)
        np.testing.assert_array_equal(np.isnan(t_star), np.isnan(want))
        np.testing.assert_allclose(t_star[~np.isnan(want)], want[~np.isnan(want)], rtol=1e-7, atol=1e-9)
