"""The planar sliding/rolling analyzers against the independent brute-force referee.

For every case of ``planar_cases`` and every contact model it is analyzed under (sliding only
where no tangential force acts), each finger's wrench G_i and stiffness H_i — from the kernel
(``reduce_finger(finger_inputs(...))``) and from the result tree (``fingers/<name>/...``) —
and the grasp's G and H (``grasp/...``) must equal the referee's (exact nonlinear energy
minimised per finger, finite-differenced) to 1e-6 of the largest |entry|.  The referee's own
accuracy is ~1e-8 (tests/referee), and with link masses S_g moves H by ≥ 1e-4 relative, so
1e-6 tells a missing or wrong gravity term apart.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

import planar_cases as pc
from graspcli.analyzers import planar as pl

RTOL = 1e-6
rel_dev, package = pc.rel_dev, pc.package


@functools.lru_cache(maxsize=None)
def referee_fingers(case: str, contact: str) -> dict:
    spec = pc.load_case(case)
    ref = pc.model_to_referee(spec)
    return {fd["name"]: pc.referee.referee_finger(fd, ref["object_pose"], contact, ref["gravity"])
            for fd in ref["fingers"]}


@functools.lru_cache(maxsize=None)
def referee_grasp(case: str, contact: str):
    spec = pc.load_case(case)
    return pc.referee.referee_planar(pc.model_to_referee(spec), contact)


CASE_CONTACTS = pc.case_contacts()


def _finger_params():
    out = []
    for case, contact in CASE_CONTACTS:
        for f in pc.load_case(case).planar.fingers:
            out.append(pytest.param(case, contact, f.name, id=f"{case}-{contact}-{f.name}"))
    return out


def test_cases_cover_the_brief():
    """The case set covers: three fingers, prismatic joints, flat and concave surfaces,
    link + object masses under gravity, a tangential force under rolling, fingers of exactly
    3, of 5 and of 2 joints (the 2-joint one under sliding), and Example 1."""
    specs = {name: pc.load_case(name) for name in pc.CASES}
    fingers = [(name, f) for name, s in specs.items() for f in s.planar.fingers]
    contacts: dict[str, set] = {}
    for case, contact in CASE_CONTACTS:
        contacts.setdefault(case, set()).add(contact)
    assert any(len(s.planar.fingers) == 3 for s in specs.values())
    assert any("prismatic" in f.kinds for _, f in fingers)
    assert any(f.contact.kappa_object == 0.0 for _, f in fingers)
    assert any(f.contact.kappa_object < 0.0 < f.contact.kappa_object + f.contact.kappa_finger for _, f in fingers)
    assert any(s.object.mass > 0 and np.any(s.gravity) and any(j.mass > 0 for f in s.planar.fingers for j in f.joints)
               for s in specs.values())
    assert any(f.contact.tangential_force != 0.0 and "rolling" in contacts[name] for name, f in fingers)
    assert any(len(f.joints) == 3 for _, f in fingers)
    assert any(len(f.joints) == 5 for _, f in fingers)
    assert any(len(f.joints) == 2 and "sliding" in contacts[name] for name, f in fingers)
    assert "example1" in contacts and contacts["example1"] == {"sliding", "rolling"}


def test_model_to_referee_format():
    """The converted dict has the referee's fields; forces are (−f_n, f_t); the chains close."""
    spec = pc.load_case("rolling_tangential")
    ref = pc.model_to_referee(spec)
    assert set(ref) >= {"fingers", "object_pose", "object_mass", "gravity"}
    assert ref["object_mass"] == spec.object.mass and ref["gravity"] == (0.0, -9.81)
    for f, fd in zip(spec.planar.fingers, ref["fingers"]):
        assert fd["force"] == (-f.contact.normal_force, f.contact.tangential_force)
        assert fd["force"][1] != 0.0
        assert [j["type"] for j in fd["joints"]] == list(f.kinds)
        np.testing.assert_array_equal(fd["object_frame"], f.contact.object_frame)
        # the referee's own closure check (1e-9) passes for the placed base
        pc.referee.FingerProblem(fd, ref["object_pose"], "rolling", ref["gravity"])


@pytest.mark.parametrize("case,contact,finger", _finger_params())
def test_finger_matches_referee(case, contact, finger):
    spec, res = package(case, contact)
    G_ref, H_ref = referee_fingers(case, contact)[finger]
    f = next(f for f in spec.planar.fingers if f.name == finger)
    red = pl.reduce_finger(pl.finger_inputs(f, spec.planar.object_pose, spec.gravity), contact)
    H_tree = res[f"fingers/{finger}/stiffness"].data
    G_tree = res[f"fingers/{finger}/wrench"].data
    assert rel_dev(red.H, H_ref) <= RTOL, (red.H, H_ref)
    assert rel_dev(H_tree, H_ref) <= RTOL
    assert rel_dev(red.G, G_ref) <= RTOL, (red.G, G_ref)
    assert rel_dev(G_tree, G_ref) <= RTOL
    # G_i is the push of the finger: magnitude of the contact force, no more
    np.testing.assert_allclose(np.linalg.norm(G_ref[:2]), np.hypot(f.contact.normal_force, f.contact.tangential_force),
                               rtol=1e-6)


@pytest.mark.parametrize("case,contact", [pytest.param(c, k, id=f"{c}-{k}") for c, k in CASE_CONTACTS])
def test_grasp_matches_referee(case, contact):
    spec, res = package(case, contact)
    G_ref, H_ref = referee_grasp(case, contact)
    H = res["grasp/stiffness"].data
    G = res["grasp/wrench"].data
    assert rel_dev(H, H_ref) <= RTOL, (H, H_ref)
    force_scale = max(np.hypot(f.contact.normal_force, f.contact.tangential_force) for f in spec.planar.fingers)
    assert rel_dev(G, G_ref, scale=force_scale) <= RTOL, (G, G_ref)
    balanced = bool(np.abs(G_ref).max() <= 1e-6 * force_scale)
    assert res["grasp"].attrs["equilibrium"] == balanced
    assert balanced == (not pc.options_of(spec, contact).get("allow_unbalanced", False))
    # H is the sum of the finger stiffnesses and the weight's H_o (zero unless the centre of
    # mass is off the object frame's origin: then the weight's moment changes with ζ)
    H_o = res["grasp/object_stiffness"].data if "grasp/object_stiffness" in res else 0.0
    H_sum = H_o + sum(res[f"fingers/{f.name}/stiffness"].data for f in spec.planar.fingers)
    assert rel_dev(H, H_sum) <= 1e-12


def test_example1_file_is_a_case():
    """Example 1 is analyzed from specs/example1.yaml itself."""
    spec = pc.load_case("example1")
    assert spec.source.endswith("example1.yaml") and spec.name == "example-1"
    _, res = package("example1", "rolling")
    G_ref, H_ref = referee_grasp("example1", "rolling")
    assert rel_dev(res["grasp/stiffness"].data, H_ref) <= RTOL


def _referee_lagrangian(prob):
    """At ε = 0: the referee's KKT solution y, the exact Hessian of its Lagrangian over y and
    the constraint Jacobian (y = (α_o, α_f, q) sliding, (α_o, q) rolling)."""
    _, yv, lam, _ = prob.solve(np.zeros(3))
    _, _, d2U = prob.energy_derivs(yv[prob.na:])
    _, Jc, Hc = prob.constraint_derivs(yv, prob._items(np.zeros(3)))
    W = np.zeros((prob.ny, prob.ny))
    W[prob.na:, prob.na:] = d2U
    W -= np.einsum("k,kij->ij", lam, Hc)
    return yv, W, Jc


@pytest.mark.parametrize("case,contact,finger", _finger_params())
def test_internal_stiffness_matches_referee_lagrangian(case, contact, finger):
    """U_tt (eq. 33b / 45b), on which the stability conditions rest, equals the referee's exact
    Lagrangian Hessian restricted to the package's internal directions T_t (same physical
    coordinates α, q), T_t spans the referee's constraint tangent space, and the conditions
    verdict is "stable" exactly when that reduced Hessian is positive definite."""
    spec, res = package(case, contact)
    ref = pc.model_to_referee(spec)
    k = next(i for i, f in enumerate(spec.planar.fingers) if f.name == finger)
    f, fd = spec.planar.fingers[k], ref["fingers"][k]
    fi = pl.finger_inputs(f, spec.planar.object_pose, spec.gravity)
    T, _ = pl.tangent_map(fi, contact)
    red = pl.reduce_finger(fi, contact)
    prob = pc.referee.FingerProblem(fd, ref["object_pose"], contact, ref["gravity"])
    yv, W, Jc = _referee_lagrangian(prob)
    assert np.abs(yv).max() <= 1e-12  # the initial state is the finger's equilibrium
    Utt = red.U[3:, 3:]
    n_t = Utt.shape[0]
    assert n_t == prob.ny - 3  # the internal freedom left: (2 or 1) + N − 3
    verdict = res[f"fingers/{finger}"].attrs["conditions_verdict"]
    if n_t == 0:
        assert verdict == "stable"
        return
    rows = ([3, 4] if contact == "sliding" else [3]) + list(range(5, T.shape[0]))
    Y = T[rows, 3:]
    assert np.abs(Jc @ Y).max() <= 1e-10 * np.abs(Jc).max() * np.abs(Y).max()
    M = Y.T @ W @ Y
    assert rel_dev(Utt, M) <= 1e-9, (Utt, M)
    lam = np.linalg.eigvalsh(M)
    assert (verdict == "stable") == bool(lam.min() > 1e-9 * np.abs(lam).max())


@pytest.mark.parametrize("case", ["example1", "gravity_concave_redundant", "rolling_tangential"])
def test_pipeline_runs_the_same_analyses(case):
    """graspcli.pipeline.analyze runs the spec's analyzers and files their results by name."""
    from graspcli import pipeline

    spec = pc.load_case(case)
    root = pipeline.analyze(spec)
    for contact in spec.analyses:
        _, res = package(case, contact)
        np.testing.assert_array_equal(root[f"{contact}/grasp/stiffness"].data, res["grasp/stiffness"].data)
