"""The three-finger cylinder of the paper's Sec. 12 (geometry recovered in shared/notes/modal.md).

- The printed [J_A] is the D–H kinematics of Table I; the last link lies along the inward normal.
- Under grasp_map: printed the G matrix is W J⁻¹ and matches every printed non-zero entry
  (and the other entries are zero); eq. (17)'s W J⁻ᵀ differs.
- K = G diag(k) Gᵀ matches the 16 printed closed forms the notes confirm (K14, K16, K23, K26,
  K34 are misprinted; K14's k6 and k9 terms have the wrong sign).
- K from W K_c Wᵀ (eq. 27) equals G K_θ Gᵀ (eq. 28) when K_c = J⁻ᵀ K_θ J⁻¹.
- Finger link inertia (eq. 37): I_f = G M_θ Gᵀ equals the links' kinetic energy with the joint
  rates the rigid contacts impose (J θ̇ = Wᵀ V), by finite differences.
"""

from __future__ import annotations

import copy
import io
import json
import math

import numpy as np
import pytest
import yaml
from rich.console import Console

from graspcli.analyzers import modal as m
from graspcli.cli import Environment, run
from graspcli.spec import load_spec
from modal_cases import A, C_VALUES, EXAMPLE, K_VALUES, R, SQ2, cylinder_data


def analyze(d: dict):
    spec = load_spec("cylinder.yaml", text=yaml.safe_dump(d, sort_keys=False))
    return spec, m.analyze(spec, {})


def trig(alpha_b_deg, alpha_c_deg):
    b, c = math.radians(alpha_b_deg), math.radians(alpha_c_deg)
    return math.sin(b), math.cos(b), math.sin(c), math.cos(c)


def printed_G(alpha_b_deg, alpha_c_deg) -> dict:
    """The printed non-zero entries of G (Sec. 12), 1-based (row, column)."""
    sB, cB, sC, cC = trig(alpha_b_deg, alpha_c_deg)
    r, a = R, A
    return {
        (1, 3): SQ2 * r / a, (1, 4): -SQ2 * sB * cB * r / a, (1, 6): SQ2 * sB ** 2 * r / a,
        (1, 7): -SQ2 * sC * cC * r / a, (1, 9): SQ2 * sC ** 2 * r / a,
        (2, 1): (2 - SQ2) * r / a, (2, 4): ((2 - SQ2) - 3 * cB ** 2) * r / a, (2, 5): -cB * r / a,
        (2, 6): 3 * sB * cB * r / a, (2, 7): ((2 - SQ2) - 3 * cC ** 2) * r / a, (2, 8): -cC * r / a,
        (2, 9): 3 * sC * cC * r / a,
        (3, 4): -SQ2 * cB ** 2 * r / a, (3, 6): SQ2 * sB * cB * r / a, (3, 7): -SQ2 * cC ** 2 * r / a,
        (3, 9): SQ2 * sC * cC * r / a,
        (4, 1): -(2 - SQ2) / a, (4, 4): (2 - SQ2) * sB / a, (4, 6): (2 - SQ2) * cB / a,
        (4, 7): (2 - SQ2) * sC / a, (4, 9): (2 - SQ2) * cC / a,
        (5, 3): SQ2 / a, (5, 4): SQ2 * cB / a, (5, 6): -SQ2 * sB / a, (5, 7): SQ2 * cC / a,
        (5, 9): -SQ2 * sC / a,
        (6, 2): -1 / a, (6, 3): -(1 + SQ2) / a, (6, 4): -(1 + SQ2) * cB / a, (6, 5): -1 / a,
        (6, 6): (1 + SQ2) * sB / a, (6, 7): -(1 + SQ2) * cC / a, (6, 8): -1 / a, (6, 9): (1 + SQ2) * sC / a,
    }


def printed_K(alpha_b_deg, alpha_c_deg, k) -> dict:
    """The 16 printed closed forms of K (Sec. 12) that agree with G diag(k) Gᵀ, 1-based."""
    sB, cB, sC, cC = trig(alpha_b_deg, alpha_c_deg)
    k1, k2, k3, k4, k5, k6, k7, k8, k9 = k
    r2a2, ra2, a2 = R ** 2 / A ** 2, R / A ** 2, 1 / A ** 2
    base5 = k3 + cB ** 2 * k4 + sB ** 2 * k6 + cC ** 2 * k7 + sC ** 2 * k9
    cubes = cB ** 3 * k4 + sB ** 2 * cB * k6 + cC ** 3 * k7 + sC ** 2 * cC * k9
    sc = sB * cB * k4 - sB * cB * k6 + sC * cC * k7 - sC * cC * k9
    return {
        (1, 1): 2 * (k3 + sB ** 2 * cB ** 2 * k4 + sB ** 4 * k6 + sC ** 2 * cC ** 2 * k7 + sC ** 4 * k9) * r2a2,
        (1, 2): (sB * cB * (SQ2 + 2 - 3 * SQ2 * sB ** 2) * k4 + 3 * SQ2 * sB ** 3 * cB * k6
                 + (SQ2 + 2 - 3 * SQ2 * sC ** 2) * sC * cC * k7 + 3 * SQ2 * sC ** 3 * cC * k9) * r2a2,
        (1, 3): 2 * (sB * cB ** 3 * k4 + sB ** 3 * cB * k6 + sC * cC ** 3 * k7 + sC ** 3 * cC * k9) * r2a2,
        (1, 5): 2 * (k3 - sB * cB ** 2 * k4 - sB ** 3 * k6 - sC * cC ** 2 * k7 - sC ** 3 * k9) * ra2,
        (2, 2): (2 * (3 - 2 * SQ2) * k1 + (9 * sB ** 4 - 6 * (SQ2 + 1) * sB ** 2 + 3 + 2 * SQ2) * k4
                 + cB ** 2 * k5 + 9 * sB ** 2 * cB ** 2 * k6
                 + (9 * sC ** 4 - 6 * (SQ2 + 1) * sC ** 2 + 3 + 2 * SQ2) * k7 + cC ** 2 * k8
                 + 9 * sC ** 2 * cC ** 2 * k9) * r2a2,
        (2, 4): (2 * (2 * SQ2 - 3) * k1 + (3 * (2 - SQ2) * sB ** 2 - SQ2) * sB * k4
                 + 3 * (SQ2 * sB ** 2 - SQ2 + 2 * cB ** 2) * sB * k6
                 + (3 * (2 - SQ2) * sC ** 2 - SQ2) * sC * k7
                 + 3 * (SQ2 * sC ** 2 - SQ2 + 2 * cC ** 2) * sC * k9) * ra2,
        (2, 5): (cB * (3 * SQ2 * sB ** 2 - SQ2 - 2) * k4 - 3 * SQ2 * sB ** 2 * cB * k6
                 + cC * (3 * SQ2 * sC ** 2 - SQ2 - 2) * k7 - 3 * SQ2 * sC ** 2 * cC * k9) * ra2,
        (3, 3): 2 * (cB ** 4 * k4 + sB ** 2 * cB ** 2 * k6 + cC ** 4 * k7 + sC ** 2 * cC ** 2 * k9) * r2a2,
        (3, 5): -2 * cubes * ra2,
        (3, 6): (SQ2 + 2) * cubes * ra2,
        (4, 4): 2 * (3 - 2 * SQ2) * (k1 + sB ** 2 * k4 + cB ** 2 * k6 + sC ** 2 * k7 + cC ** 2 * k9) * a2,
        (4, 5): 2 * (SQ2 - 1) * sc * a2,
        (4, 6): -SQ2 * sc * a2,
        (5, 5): 2 * base5 * a2,
        (5, 6): -(2 + SQ2) * base5 * a2,
        (6, 6): (k2 + k5 + k8 + (2 * SQ2 + 3) * base5) * a2,
    }


ANGLES = [(30.0, 150.0), (20.0, 135.0), (45.0, 100.0)]


@pytest.fixture(scope="module")
def example():
    return m.analyze(load_spec(str(EXAMPLE)), {})


def test_the_printed_finger_jacobian_is_the_dh_kinematics_and_the_last_link_points_inward():
    spec, res = analyze(cylinder_data())
    a1 = a2 = a3 = A
    t1, t2, t3 = 0.0, math.pi / 4, math.pi / 4
    t23 = t2 + t3
    U = a3 * math.cos(t23) + a2 * math.cos(t2) + a1
    J_A = np.array([[-U * math.sin(t1), -(a3 * math.sin(t23) * math.cos(t1) + a2 * math.sin(t2) * math.cos(t1)),
                     -a3 * math.sin(t23) * math.cos(t1)],
                    [U * math.cos(t1), -(a3 * math.sin(t23) * math.sin(t1) + a2 * math.sin(t2) * math.sin(t1)),
                     -a3 * math.sin(t23) * math.sin(t1)],
                    [0.0, a3 * math.cos(t23) + a2 * math.cos(t2), a3 * math.cos(t23)]])
    J = res["grasp/J"].data
    for i, contact in enumerate(spec.sections["modal"].contacts):
        base = contact.finger.base
        np.testing.assert_allclose(J[3 * i:3 * i + 3, 3 * i:3 * i + 3], base[:3, :3] @ J_A, atol=1e-15)
        frames = m.finger_frames(contact.finger)
        last_link = frames[-1, :3, 3] - frames[-2, :3, 3]
        np.testing.assert_allclose(last_link / np.linalg.norm(last_link), -contact.position / R, atol=1e-14)
        np.testing.assert_allclose(frames[-1, :3, 3], contact.position, atol=1e-15)


@pytest.mark.parametrize("alpha_b,alpha_c", ANGLES)
def test_printed_variant_G_matches_every_printed_entry_and_is_W_J_inverse(alpha_b, alpha_c):
    _, res = analyze(cylinder_data(alpha_b, alpha_c, grasp_map="printed"))
    G = res["grasp/G"].data
    expected = np.zeros((6, 9))
    for (i, j), v in printed_G(alpha_b, alpha_c).items():
        expected[i - 1, j - 1] = v
    np.testing.assert_allclose(G, expected, rtol=0, atol=1e-12 * np.abs(expected).max())
    W, J = res["grasp/W"].data, res["grasp/J"].data
    np.testing.assert_allclose(G, W @ np.linalg.inv(J), atol=1e-12)
    assert "PRINTED" in res["grasp/G"].description


def test_theory_G_is_W_J_inverse_transpose_and_differs_from_the_print():
    _, th = analyze(cylinder_data())
    W, J = th["grasp/W"].data, th["grasp/J"].data
    np.testing.assert_allclose(th["grasp/G"].data, W @ np.linalg.inv(J).T, atol=1e-12)
    assert np.abs(th["grasp/G"].data - W @ np.linalg.inv(J)).max() > 1.0


@pytest.mark.parametrize("alpha_b,alpha_c", ANGLES)
def test_K_and_C_are_G_diag_G_transpose_and_match_the_16_confirmed_closed_forms(alpha_b, alpha_c):
    _, res = analyze(cylinder_data(alpha_b, alpha_c, grasp_map="printed"))
    G = res["grasp/G"].data
    K, C = res["matrices/K"].data, res["matrices/C"].data
    np.testing.assert_allclose(K, G @ np.diag(K_VALUES) @ G.T, rtol=1e-13, atol=1e-13 * np.abs(K).max())
    np.testing.assert_allclose(C, G @ np.diag(C_VALUES) @ G.T, rtol=1e-13, atol=1e-13 * np.abs(C).max())
    forms_k = printed_K(alpha_b, alpha_c, K_VALUES)
    forms_c = printed_K(alpha_b, alpha_c, C_VALUES)  # the paper prints C with K's forms, c for k
    assert len(forms_k) == 16
    for (i, j), v in forms_k.items():
        assert K[i - 1, j - 1] == pytest.approx(v, rel=1e-12, abs=1e-12 * np.abs(K).max()), (i, j)
        assert K[j - 1, i - 1] == pytest.approx(v, rel=1e-12, abs=1e-12 * np.abs(K).max()), (j, i)
        assert C[i - 1, j - 1] == pytest.approx(forms_c[i, j], rel=1e-12, abs=1e-12 * np.abs(C).max()), (i, j)


def test_printed_K14_is_a_misprint_with_the_wrong_sign_on_k6_and_k9():
    sB, cB, sC, cC = trig(30.0, 150.0)
    k1, k2, k3, k4, k5, k6, k7, k8, k9 = K_VALUES
    _, res = analyze(cylinder_data(grasp_map="printed"))
    K14 = res["matrices/K"].data[0, 3]
    printed = 2 * (1 - SQ2) * (sB ** 2 * cB * k4 + sB ** 2 * cB * k6 + sC ** 2 * cC * k7 + sC ** 2 * cC * k9) * R / A ** 2
    corrected = 2 * (1 - SQ2) * (sB ** 2 * cB * k4 - sB ** 2 * cB * k6 + sC ** 2 * cC * k7 - sC ** 2 * cC * k9) * R / A ** 2
    assert K14 == pytest.approx(corrected, rel=1e-12)
    assert abs(K14 - printed) > 0.1 * abs(K14)


def test_contact_stiffness_J_inv_T_K_theta_J_inv_gives_the_same_K(tmp_path):
    d = cylinder_data()
    spec, res = analyze(d)
    J = res["grasp/J"].data
    Ji = np.linalg.inv(J)
    Kc = Ji.T @ np.diag(K_VALUES) @ Ji
    Cc = Ji.T @ np.diag(C_VALUES) @ Ji
    d2 = copy.deepcopy(d)
    d2["modal"]["source"] = "contacts"
    for contact in d2["modal"]["contacts"]:
        for joint in contact["finger"]["joints"]:
            joint.pop("stiffness")
            joint.pop("damping")
    d2["modal"]["contact_stiffness"] = Kc.tolist()
    d2["modal"]["contact_damping"] = (0.5 * (Cc + Cc.T)).tolist()
    _, res2 = analyze(d2)
    K, K2 = res["matrices/K"].data, res2["matrices/K"].data
    np.testing.assert_allclose(K2, K, rtol=1e-10, atol=1e-10 * np.abs(K).max())
    np.testing.assert_allclose(res2["matrices/C"].data, res["matrices/C"].data, rtol=1e-10,
                               atol=1e-10 * np.abs(res["matrices/C"].data).max())
    np.testing.assert_allclose(res2["roots/eigenvalues"].data, res["roots/eigenvalues"].data, rtol=1e-8)


def test_finger_link_inertia_is_the_kinetic_energy_of_the_links_moving_with_the_object():
    spec, res = analyze(cylinder_data(masses=True))
    I_f = res["matrices/I_fingers"].data
    W, J = res["grasp/W"].data, res["grasp/J"].data
    g = np.random.default_rng(5)
    V = g.normal(size=6)  # object velocity (ω, v)
    theta_dot = np.linalg.solve(J, W.T @ V)  # rigid contacts: J θ̇ = Wᵀ V (eqs. 5, 6)
    h = 1e-6
    T = 0.0
    for i, contact in enumerate(spec.sections["modal"].contacts):
        f = contact.finger
        rate = theta_dot[3 * i:3 * i + 3]
        Fp = m.dh_frames(f.base, f.dh[:, 0], f.dh[:, 1], f.dh[:, 2], f.dh[:, 3] + h * rate)
        Fm = m.dh_frames(f.base, f.dh[:, 0], f.dh[:, 1], f.dh[:, 2], f.dh[:, 3] - h * rate)
        F0 = m.finger_frames(f)
        for j in range(3):
            c = f.link_coms[j]
            v = ((Fp[j + 1, :3, :3] - Fm[j + 1, :3, :3]) @ c + Fp[j + 1, :3, 3] - Fm[j + 1, :3, 3]) / (2 * h)
            Wx = (Fp[j + 1, :3, :3] - Fm[j + 1, :3, :3]) / (2 * h) @ F0[j + 1, :3, :3].T
            w = np.array([Wx[2, 1], Wx[0, 2], Wx[1, 0]])
            Rj = F0[j + 1, :3, :3]
            T += 0.5 * f.link_masses[j] * v @ v + 0.5 * w @ Rj @ f.link_inertias[j] @ Rj.T @ w
    assert 0.5 * V @ I_f @ V == pytest.approx(T, rel=1e-8)
    np.testing.assert_allclose(res["matrices/I"].data, res["matrices/I_object"].data + I_f, atol=1e-18)
    assert res.attrs["classification"] == "asymptotically stable"


def test_example_spec_is_asymptotically_stable_with_a_free_response(example):
    assert example.attrs["classification"] == "asymptotically stable"
    assert example.attrs["dissipation"] == "complete"
    assert (example.attrs["rank_W"], example.attrs["rank_J"], example.attrs["rank_G"]) == (6, 9, 6)
    lam = example["roots/eigenvalues"].data
    assert lam.shape == (12,) and np.all(lam.real < 0)
    assert example["pairs/s"].data.shape == (6,)
    r = example["response"]
    t, q = r["t"].data, r["q"].data
    assert t[0] == 0 and t[-1] == pytest.approx(0.1) and q.shape == (501, 6)
    np.testing.assert_allclose(q[0], [0, 0, 0, 1e-3, 0, 0], atol=1e-15)
    assert np.abs(q[-1]).max() < 1e-3 * np.exp(-0.1 * example["pairs/s"].data.min()) * 5
    assert r.attrs["method"] == "modal"


def test_two_contacts_leave_G_rank_deficient_and_this_is_reported_not_a_crash(tmp_path):
    d = cylinder_data()
    d["modal"]["contacts"] = d["modal"]["contacts"][:2]
    d["modal"].pop("response")
    env = Environment(stdout=Console(file=io.StringIO(), width=200, color_system=None),
                      stderr=Console(file=io.StringIO(), width=200, color_system=None))
    path = tmp_path / "two.yaml"
    path.write_text(yaml.safe_dump(d, sort_keys=False))
    code = run(["analyze", str(path), "--format", "json"], env)
    assert code == 0, env.stderr.file.getvalue()
    tree = json.loads(env.stdout.file.getvalue())["modal"]
    assert tree["attrs"]["rank_W"] == 5 and tree["attrs"]["rank_G"] == 5
    assert "G has rank 5 < 6" in tree["grasp"]["attrs"]["rank_deficiency"]
    assert "G has rank 5" in tree["attrs"]["warnings"]
    # K and C share the null direction (rotation about the line AB): the object drifts freely
    assert tree["attrs"]["classification"] == "unstable"
    assert "defective" in tree["attrs"]["reason"]
