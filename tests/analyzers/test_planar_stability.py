"""The planar verdict: stable iff H ≻ 0 and every finger's own conditions hold (eqs. 34/46).

The independent check is the referee's exact finger energy with the object held still, moved
along the exact constraint manifold (the contact kept closed): its Hessian there is the
finger's internal stiffness, computed from nothing but the nonlinear mechanics.
"""

from __future__ import annotations

import copy

import numpy as np
import pytest

from graspcli import sweep
from graspcli.analyzers import rolling, sliding
from graspcli.spec.build import load_spec

from tests.analyzers import planar_cases as pc

ANALYZE = {"sliding": sliding.analyze, "rolling": rolling.analyze}


def reproducer(right_stiffness: float = 0.03):
    """Example 1 with the right finger's joint springs at ``right_stiffness`` N·m/rad (left 10)."""
    text = open(pc.EXAMPLE1_PATH).read()
    text = text.replace("joint_defaults: {stiffness: 10}", f"joint_defaults: {{stiffness: {right_stiffness}}}", 1)
    return load_spec("repro.yaml", text)


def test_schur_complement_below_zero_makes_the_grasp_unstable_though_H_is_positive_definite():
    spec = reproducer()
    res = rolling.analyze(spec, pc.options_of(spec, "rolling"))
    lam_H = res["grasp/eigenvalues"].data
    assert lam_H.min() > 0 and res.attrs["stiffness_verdict"] == "stable"
    np.testing.assert_allclose(lam_H, [1.11e4, 1.65e3, 1.19e-2], rtol=0.01)
    schur = res["fingers/right/conditions/schur_eigenvalues"].data
    np.testing.assert_allclose(schur.min(), -0.92, rtol=0.01)
    assert res.attrs["verdict"] == "unstable" and res.attrs["stable"] is False
    assert res.attrs["margin"] == pytest.approx(schur.min()) and res.attrs["margin"] < 0
    assert res.attrs["deciding"] == "right.schur"
    assert res.attrs["reason"] == "unstable: finger right, redundant-joint Schur complement -0.924 N·m/rad (eq. 46b)"
    assert res.attrs["fingers_conditions_verdict"] == "violated by right"


def test_energy_falls_both_ways_along_the_right_fingers_soft_internal_direction():
    """The referee's exact check: object fixed, contact kept exactly closed, the right finger's
    energy falls for both signs of a step along its softest internal direction; the left
    finger's internal stiffness is positive definite."""
    spec = reproducer()
    ref = pc.model_to_referee(spec)
    probs = {f["name"]: pc.referee.FingerProblem(f, ref["object_pose"], "rolling", ref["gravity"])
             for f in ref["fingers"]}
    M = probs["right"].manifold_hessian()
    lam, V = np.linalg.eigh(M)
    assert lam[0] < 0 < lam[1]
    U0 = probs["right"].manifold_energy(np.zeros(2))
    for sign in (1.0, -1.0):
        drop = probs["right"].manifold_energy(sign * 1e-4 * V[:, 0]) - U0
        assert drop < 0
        assert drop == pytest.approx(0.5 * lam[0] * 1e-8, rel=0.01)
    assert np.linalg.eigvalsh(probs["left"].manifold_hessian()).min() > 0


def _variants(seed: int, count: int):
    """(case, contact, data) with every joint spring of a random finger scaled by 10^U(-3, 1)."""
    rng = np.random.default_rng(seed)
    out = []
    for case, contact in pc.case_contacts():
        for _ in range(count):
            d = copy.deepcopy(pc.case_data(case)) if case != "example1" else None
            if d is None:
                continue
            fingers = d["planar"]["fingers"]
            f = fingers[rng.integers(len(fingers))]
            for j in f["joints"]:
                base = j.get("stiffness", f.get("joint_defaults", {}).get("stiffness"))
                j["stiffness"] = float(base) * 10.0 ** rng.uniform(-3, 1)
            out.append((case, contact, d))
    return out


@pytest.mark.parametrize("case,contact,data", _variants(seed=7, count=4),
                         ids=lambda v: v if isinstance(v, str) else "")
def test_stable_exactly_when_H_and_every_fingers_exact_internal_stiffness_are_positive_definite(case, contact, data):
    """Over random joint springs: the analyzer's ``stable`` equals (H ≻ 0) ∧ (each finger's
    internal stiffness on the exact constraint manifold ≻ 0), the margin is > 0 exactly there,
    and the verdict names a finger exactly when a finger's condition fails."""
    spec = pc.load_data(data, f"{case}.yaml")
    res = ANALYZE[contact](spec, pc.options_of(spec, contact))
    ref = pc.model_to_referee(spec)
    fingers_ok = []
    for f in ref["fingers"]:
        prob = pc.referee.FingerProblem(f, ref["object_pose"], contact, ref["gravity"])
        if prob.ny == 3:
            fingers_ok.append(True)
            continue
        lam = np.linalg.eigvalsh(prob.manifold_hessian())
        if np.min(np.abs(lam)) < 1e-6 * np.max(np.abs(lam)):
            pytest.skip("a finger's internal stiffness is too close to singular for finite differences")
        fingers_ok.append(bool(lam.min() > 0))
    lam_H = res["grasp/eigenvalues"].data
    H_ok = bool(lam_H.min() > 1e-9 * np.abs(lam_H).max())
    assert res.attrs["stable"] == (H_ok and all(fingers_ok))
    assert (res.attrs["margin"] > 0) == res.attrs["stable"]
    names_a_finger = res.attrs["reason"].startswith(("unstable: finger", "not guaranteed: finger"))
    assert names_a_finger == (not all(fingers_ok) and res.attrs["deciding"] != "H")


def test_the_random_variants_include_every_kind_of_verdict():
    """The property test above sees stable grasps, grasps unstable through H, and grasps with
    H ≻ 0 that a finger's own condition makes unstable (so it could fail)."""
    kinds = set()
    for case, contact, data in _variants(seed=7, count=4):
        spec = pc.load_data(data, f"{case}.yaml")
        res = ANALYZE[contact](spec, pc.options_of(spec, contact))
        kinds.add((res.attrs["stiffness_verdict"], res.attrs["verdict"]))
    assert {("stable", "stable"), ("unstable", "unstable"), ("stable", "unstable")} <= kinds


AXIS = "fingers[0].joints[*].stiffness"


def _sweep_figures(spec, contact, values, vectorized: bool, monkeypatch):
    doc_axes = sweep.make_axes(spec, (f"{AXIS}={values[0]}:{values[1]}:{values[2]}",))
    points = doc_axes[0].values[:, None]
    doc = sweep.parse_yaml(spec.text, spec.source)
    module = {"sliding": sliding, "rolling": rolling}[contact]
    if not vectorized:
        monkeypatch.delattr(module, "sweep")
    figs, was_vectorized = sweep.evaluate(spec, doc, contact, doc_axes, points)
    assert was_vectorized == vectorized
    return doc_axes, figs


@pytest.mark.parametrize("contact", ["rolling", "sliding"])
def test_sweep_over_one_fingers_springs_gives_the_same_verdict_in_both_paths(contact, monkeypatch):
    spec = reproducer(10.0)
    _, fast = _sweep_figures(spec, contact, (0.01, 1.0, 25), True, monkeypatch)
    _, slow = _sweep_figures(spec, contact, (0.01, 1.0, 25), False, monkeypatch)
    np.testing.assert_array_equal(fast.verdict, slow.verdict)
    np.testing.assert_array_equal(fast.stable, slow.stable)
    np.testing.assert_allclose(fast.margin, slow.margin, rtol=1e-9, atol=0)
    assert np.all((fast.margin > 0) == fast.stable)


def test_sweep_map_marks_points_with_positive_H_but_negative_schur_unstable():
    """Rolling, right finger's springs swept over 0.02…0.5 N·m/rad: near 0.03–0.04 H is positive
    definite while the right finger's Schur complement is negative (U_tt passes through
    singular at its zero, where H has a pole). Those points are unstable, decided by the Schur
    complement; the only located boundary is H's zero near 0.3294 where the fingers hold."""
    spec = reproducer(10.0)
    axes = sweep.make_axes(spec, (f"{AXIS}=0.02:0.5:49",))
    root = sweep.run_sweep(spec, axes, ("rolling",))
    g = root["sweep/rolling"]
    H_pd = g["eigenvalues"].data.min(axis=-1) > 0
    by_schur = g["deciding"].data == "right.schur"
    assert np.any(H_pd & by_schur)
    assert not np.any(g["stable"].data[by_schur])
    np.testing.assert_array_equal(g["stable"].data, H_pd & (axes[0].values > 0.1))
    s_star = g["boundary/axis_0"].data[:, 0]
    assert s_star.shape == (1,) and s_star[0] == pytest.approx(0.3294, abs=5e-4)
    below, above = (rolling.analyze(reproducer(s), {}) for s in (s_star[0] * (1 - 1e-6), s_star[0] * (1 + 1e-6)))
    assert below.attrs["deciding"] == "H" and not below.attrs["stable"] and above.attrs["stable"]
    assert min(r["fingers/right/conditions/schur_eigenvalues"].data.min() for r in (below, above)) > 0


def test_vectorized_planar_sweep_names_the_deciding_condition():
    spec = reproducer(10.0)
    inputs_over = {"planar.fingers[0].joints[0].stiffness": np.array([0.001, 10.0])}
    figs = rolling.sweep(spec, {}, inputs_over)
    assert figs.deciding.tolist()[1] == "H"
