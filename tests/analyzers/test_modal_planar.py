"""Planar modal analysis (source: planar): K is the sliding/rolling grasp stiffness H, C the
joint damping mapped through the same reduction, I the object's (plus its links') inertia.

The damping and the link inertia are checked against an independent argument: the brute-force
referee (tests/referee) minimises each finger's exact nonlinear energy under its contact
constraint for a displaced object, so its joint displacements q(ε), finite-differenced, give
∂q/∂ε without the paper's linearised matrices; then C = Σ (∂q/∂ε)ᵀ C_θ (∂q/∂ε) and the links'
kinetic energy follow from the exact forward kinematics.
"""

from __future__ import annotations

import copy
import functools

import numpy as np
import pytest

import planar_cases as pc
from graspcli.analyzers import modal as m
from graspcli.analyzers import rolling, sliding
from graspcli.spec import load_spec
from conftest import SPECS

SPEC = SPECS / "modal_planar_example1.yaml"
STEPS = np.array([1e-5, 1e-5, 1e-4])  # m, m, rad


@functools.lru_cache(maxsize=None)
def example(contact: str = "rolling"):
    spec = load_spec(str(SPEC))
    if contact != "rolling":
        text = SPEC.read_text().replace("contact_model: rolling", f"contact_model: {contact}")
        spec = load_spec("variant.yaml", text=text)
    return spec, m.analyze(spec, {})


def modal_case(name: str, contact: str):
    """A planar verification case with joint dampers, object inertia and a modal section."""
    d = copy.deepcopy(pc.case_data(name))
    for f in d["planar"]["fingers"]:
        for j, joint in enumerate(f["joints"]):
            joint["damping"] = 0.01 * (1 + 0.37 * j) * (100.0 if joint["type"] == "prismatic" else 1.0)
    d["object"]["mass"] = d["object"].get("mass") or 0.05
    d["object"]["inertia"] = 2e-5
    d["modal"] = {"source": "planar", "contact_model": contact}
    d["analyses"] = {"modal": {}}
    return pc.load_data(d, f"{name}-modal.yaml")


def richardson(fun, steps):
    """∂fun/∂ε at 0 by central differences with Richardson extrapolation (error O(h⁴))."""
    def once(hs):
        cols = []
        for k, h in enumerate(hs):
            e = np.zeros(3)
            e[k] = h
            cols.append((fun(e) - fun(-e)) / (2 * h))
        return np.stack(cols, axis=-1)
    return (4 * once(steps / 2) - once(steps)) / 3


def referee_fingers(spec, contact):
    """Per finger: (referee finger dict, ∂q/∂ε (N × 3) from the exact constrained minimum)."""
    ref = pc.model_to_referee(spec)
    out = []
    for fd in ref["fingers"]:
        prob = pc.referee.FingerProblem(fd, ref["object_pose"], contact, ref["gravity"])
        out.append((fd, prob, richardson(lambda e, p=prob: p.solve(e)[1][p.na:], STEPS)))
    return out


def test_K_is_exactly_the_rolling_and_sliding_grasp_stiffness():
    for contact, analyzer in (("rolling", rolling), ("sliding", sliding)):
        spec, res = example(contact)
        H = analyzer.analyze(spec, {})["grasp/stiffness"].data
        np.testing.assert_array_equal(res["matrices/K"].data, H)
        assert res.attrs["contact_model"] == contact


def test_a_stable_H_with_joint_damping_is_asymptotically_stable_and_an_unstable_H_is_unstable():
    _, roll = example("rolling")
    assert roll.attrs["stiffness"] == "positive definite"
    assert roll.attrs["classification"] == "asymptotically stable"
    _, slide = example("sliding")  # Example 1's sliding H is indefinite (Table 3: λ = −0.347, −1.41e3)
    assert slide.attrs["stiffness"] == "indefinite"
    assert slide.attrs["classification"] == "unstable"
    assert slide.attrs["verdict"].startswith("unstable") and not slide.attrs["stable"]
    assert np.max(slide["roots/eigenvalues"].data.real) > 0


def test_I_is_the_object_mass_and_inertia_on_x_y_zeta():
    _, res = example()
    np.testing.assert_array_equal(res["matrices/I"].data, np.diag([0.05, 0.05, 1.3333e-5]))
    assert "I_fingers" not in res["matrices"]


@pytest.mark.parametrize("contact", ["rolling", "sliding"])
def test_damping_equals_the_joint_dampers_through_the_exact_constrained_motion(contact):
    spec, res = example(contact)
    C_ref = np.zeros((3, 3))
    for fd, _, D in referee_fingers(spec, contact):
        finger = next(f for f in spec.planar.fingers if f.name == fd["name"])
        c = np.array([j.damping for j in finger.joints])
        C_ref += D.T @ np.diag(c) @ D
        np.testing.assert_allclose(res[f"fingers/{fd['name']}/dq_de"].data, D, rtol=1e-6, atol=1e-6 * np.abs(D).max())
    C = res["matrices/C"].data
    np.testing.assert_allclose(C, C_ref, rtol=1e-6, atol=1e-6 * np.abs(C_ref).max())


@pytest.mark.parametrize("name,contact", [("gravity_concave_redundant", "rolling"), ("two_joint_gravity", "sliding"),
                                          ("prismatic_mixed_gravity", "rolling")])
def test_damping_and_link_inertia_match_the_referee_on_cases_with_masses_and_gravity(name, contact):
    spec = modal_case(name, contact)
    res = m.analyze(spec, {})
    C_ref = np.zeros((3, 3))
    I_ref = np.zeros((3, 3))
    for fd, prob, D in referee_fingers(spec, contact):
        finger = next(f for f in spec.planar.fingers if f.name == fd["name"])
        C_ref += D.T @ np.diag([j.damping for j in finger.joints]) @ D
        N = len(fd["joints"])
        for j, jd in enumerate(fd["joints"]):
            if jd["mass"] == 0:
                continue
            items = pc.referee._finger_items(fd, upto=j + 1, with_tip=False)
            com = np.array([*jd["com"], 1.0])

            def com_at(e, items=items, com=com):
                q = prob.solve(e)[1][prob.na:]
                return (pc.referee._chain_eval(items, q, N, order=0)[0] @ com)[:2]

            V = richardson(com_at, STEPS)  # (2, 3): link centre velocity per ε rate
            I_ref += jd["mass"] * V.T @ V
    np.testing.assert_allclose(res["matrices/C"].data, C_ref, rtol=1e-6, atol=1e-6 * np.abs(C_ref).max())
    I_f = res["matrices/I_fingers"].data
    np.testing.assert_allclose(I_f, I_ref, rtol=1e-6, atol=1e-6 * np.abs(I_ref).max())
    np.testing.assert_allclose(res["matrices/I"].data, res["matrices/I_object"].data + I_f)


def test_finger_inertia_can_be_left_out():
    d = copy.deepcopy(pc.case_data("two_joint_gravity"))
    d["object"]["inertia"] = 2e-5
    d["modal"] = {"source": "planar", "contact_model": "rolling", "finger_inertia": False}
    d["analyses"] = {"modal": {}}
    res = m.analyze(pc.load_data(d, "x.yaml"), {})
    assert "I_fingers" not in res["matrices"]
    np.testing.assert_array_equal(res["matrices/I"].data, np.diag([0.05, 0.05, 2e-5]))


def test_example_spec_free_response_starts_at_the_push_and_loses_energy_to_the_dampers():
    _, res = example()
    r = res["response"]
    q, qd, t = r["q"].data, r["qdot"].data, r["t"].data
    np.testing.assert_allclose(q[0], [1e-3, 0, 0], atol=1e-12 * 1e-3)
    K, C, I = (res[f"matrices/{k}"].data for k in "KCI")
    energy = 0.5 * np.einsum("ti,ij,tj->t", qd, I, qd) + 0.5 * np.einsum("ti,ij,tj->t", q, K, q)
    assert np.all(np.diff(energy) <= 1e-12 * energy[0])  # dE/dt = −q̇ᵀ C q̇ ≤ 0
    power = np.einsum("ti,ij,tj->t", qd, C, qd)
    dissipated = np.concatenate([[0.0], np.cumsum(0.5 * (power[1:] + power[:-1]) * np.diff(t))])
    np.testing.assert_allclose(energy[0] - energy, dissipated, rtol=0, atol=2e-3 * energy[0])
    assert energy[-1] < 0.1 * energy[0]
    assert t.shape == (501,) and r.attrs["method"] == "modal"
