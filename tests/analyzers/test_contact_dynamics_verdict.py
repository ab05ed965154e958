"""The contact-dynamics verdict record over random two-fingered grasps, against computations that
share nothing with the analyzer but the documented model (docs/contact-dynamics.md).

- Special class (Sec. 4.4): ``stable`` is exactly the paper's closed-form condition
  1/k_x > r and 1/k_y > r and κ_f F_n > 0, evaluated from the generating parameters.
- General grasps (contacts not opposed, tangential forces, an off-centre centre of mass,
  anisotropic curvatures, full inertia): ``stable`` is exactly "every eigenvalue of A that is not
  a structural zero has Re λ < −band·max|λ|", with A assembled here from the documented formulas
  (eqs. 6, 8–17) and the structural zeros removed by a different route than the analyzer's:
  A is balanced by a diagonal similarity, the left generalized null space at 0 is taken from an SVD
  of (Ãᵖ)ᵀ (p = 2: Jordan blocks, coupled dissipation; p = 1 local) and A is restricted to its
  orthogonal complement, which is A-invariant.

Beside it: ``(margin > 0) == stable``, and ``reason`` is non-empty and starts with the verdict's
first word. Each test asserts the mix of verdicts it saw (stable, unstable and borderline).
"""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from contact_dynamics_specs import floats, run

J = np.array([[0.0, -1.0], [1.0, 0.0]])
BAND = 1e-7  # |max Re λ| / max|λ| within this decides nothing here (the analyzer's own band is 1e-9)
N_SPECIAL = 120
N_GENERAL = 120


def check_record(a: dict) -> None:
    assert isinstance(a["stable"], bool) and a["stable"] == (a["verdict"] == "stable")
    assert (a["margin"] > 0) == a["stable"], a
    first = a["verdict"].split()[0].rstrip(":;,")
    assert first in ("stable", "unstable", "borderline"), a["verdict"]
    assert a["reason"] and a["reason"].startswith(first), a
    assert a["margin_name"] and a["margin_units"] == "1/s"


def rz(psi: float) -> np.ndarray:
    c, s = np.cos(psi), np.sin(psi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rows(M) -> list:
    return [floats(r) for r in np.asarray(M)]


# --- the special class: the closed-form condition -------------------------------------------


def special_case(rng: np.random.Generator, kind: str) -> tuple[dict, str]:
    """A random special-class spec and the verdict the paper's condition gives.

    ``kind``: "free" (curvatures either side of 1/k = r, κ_f > 0), "undamped" (κ_f = 0) or
    "boundary" (1/k_y = r exactly for one axis, the other inside).
    """
    C1 = Rotation.random(random_state=rng).as_matrix()
    C2 = C1 @ np.diag([1.0, -1.0, -1.0]) @ rz(rng.uniform(0, 2 * np.pi))  # z2 = −z1: opposed
    com = rng.normal(size=3) * 0.01
    r = float(rng.uniform(0.01, 0.08))
    th = rng.uniform(0, np.pi)
    qx = np.array([np.cos(th), np.sin(th)])
    Q = np.column_stack([qx, J @ qx])
    radii = rng.uniform(0.2, 2.0, 2) * r  # 1/k_x, 1/k_y on either side of r
    if kind == "boundary":
        radii = np.array([r, rng.uniform(1.2, 2.0) * r])[rng.permutation(2)]
    kx, ky = 1.0 / radii
    K1 = Q @ np.diag([kx, ky]) @ Q.T  # K_r,1 on C1's (x, y)
    R22 = (C1.T @ C2)[:2, :2]
    K2 = R22.T @ K1 @ R22  # K_r,1 = R22 K_r,2 R22ᵀ: the same relative curvature from both sides
    m1, m2, m3 = 10 ** rng.uniform(2, 4.5, 3)
    Minv = np.zeros((3, 3))  # inverse inertia in C1's axes; its xy block commutes with K_r,1
    Minv[:2, :2] = Q @ np.diag([m1, m2]) @ Q.T
    b = rng.normal(size=2) * 0.1 * min(m1, m2)  # the xz, yz couplings the model does not see
    Minv[:2, 2] = Minv[2, :2] = b
    Minv[2, 2] = m3 + b @ np.linalg.solve(Minv[:2, :2], b)
    inertia = C1 @ np.linalg.inv(Minv) @ C1.T
    F_n = float(rng.uniform(0.5, 30))
    kappa = 0.0 if kind == "undamped" else float(10 ** rng.uniform(-4, -2))
    share = rng.uniform(0, 1, 2)  # part of K_r on the object, the rest on the fingertip
    contacts = []
    for i, (C, K) in enumerate(((C1, K1), (C2, K2))):
        contacts.append({"name": f"c{i + 1}", "position": floats(com + r * C[:, 2]), "normal": floats(C[:, 2]),
                         "tangent": floats(C[:, 0]), "object_curvature": {"matrix": rows(share[i] * K)},
                         "finger_curvature": {"matrix": rows((1 - share[i]) * K)},
                         "normal_force": F_n, "rolling_resistance": kappa})
    data = {"contact_dynamics": {"inertia": rows(0.5 * (inertia + inertia.T)), "center_of_mass": floats(com),
                                 "contacts": contacts}}
    # the paper's condition, from the generating numbers (tolerances only for the exact boundary)
    margin = radii - r
    if np.any(margin < -1e-12 * r):
        expected = "unstable"
    elif np.all(margin > 1e-12 * r) and kappa * F_n > 0:
        expected = "stable"
    else:
        expected = "borderline"
    return data, expected


@pytest.mark.parametrize("dissipation", ["coupled", "local"])
def test_special_class_stable_is_exactly_the_papers_closed_form_condition(dissipation):
    rng = np.random.default_rng(1612 + (dissipation == "local"))
    kinds = ["free"] * 8 + ["undamped", "boundary"]
    seen = Counter()
    for i in range(N_SPECIAL // 2):
        data, expected = special_case(rng, kinds[i % len(kinds)])
        a = run(data, dissipation=dissipation).attrs
        check_record(a)
        assert a["special_class"] is True  # the spec is of the class: the closed form applies
        assert a["verdict"] == expected, (expected, a["reason"])
        assert a["stable"] == (expected == "stable")
        seen[expected] += 1
    assert seen["stable"] >= 10 and seen["unstable"] >= 10 and seen["borderline"] >= 6, seen


# --- general grasps: the spectrum of an independently assembled A ---------------------------


def unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def general_case(rng: np.random.Generator, undamped: bool) -> tuple[dict, dict]:
    """A random grasp that is not of the special class, in equilibrium, and its physical data."""
    p = rng.normal(size=(2, 3)) * 0.03
    u = unit(p[1] - p[0])  # the chord; the forces along it balance for any centre of mass
    normals = []
    for sign in (-1.0, 1.0):  # n1·u < 0, n2·u > 0: each finger pushes into the object
        while True:
            n = unit(rng.normal(size=3))
            if sign * (n @ u) > 0.3 and abs(n @ u) < 0.95:
                break
        normals.append(n)
    if abs(normals[0] @ normals[1]) > 1 - 1e-6:  # keep clear of opposed contacts
        normals[1] = unit(normals[1] + 0.1 * np.cross(normals[1], u))
    push = float(rng.uniform(0.5, 20))
    forces = [push * u, -push * u]  # object frame: finger 1 pushes towards contact 2, and back
    com = rng.normal(size=3) * 0.01
    X = rng.normal(size=(3, 3))
    inertia = (X @ X.T + 0.3 * np.eye(3)) * 10 ** rng.uniform(-5, -3)
    frames, K_r, contacts = [], [], []
    kappa = np.zeros(2) if undamped else 10 ** rng.uniform(-4, -2, 2)
    for i in range(2):
        n = normals[i]
        t = unit(np.cross(n, rng.normal(size=3)))
        C = np.column_stack([t, np.cross(n, t), n])
        Y = rng.normal(size=(2, 2))
        Kr = (Y @ Y.T + 0.2 * np.eye(2)) * 10 ** rng.uniform(-0.8, 1.8)  # ≻ 0, 1/m: radii either side of the arms
        Z = rng.normal(size=(2, 2)) * 20
        Ko = 0.5 * (Z + Z.T)  # the object's share (any sign); the fingertip has the rest
        frames.append(C)
        K_r.append(Kr)
        contacts.append({"name": f"c{i + 1}", "position": floats(p[i]), "normal": floats(n), "tangent": floats(t),
                         "object_curvature": {"matrix": rows(Ko)}, "finger_curvature": {"matrix": rows(Kr - Ko)},
                         "force": floats(C.T @ forces[i]), "rolling_resistance": float(kappa[i])})
    data = {"contact_dynamics": {"inertia": rows(0.5 * (inertia + inertia.T)), "center_of_mass": floats(com),
                                 "contacts": contacts}}
    phys = {"C": frames, "p": p, "com": com, "F": [C.T @ f for C, f in zip(frames, forces)], "K_r": K_r,
            "kappa": kappa, "inertia": inertia}
    return data, phys


def assemble_A(ph: dict, dissipation: str) -> np.ndarray:
    """The 8×8 A of eqs. (13)–(17) from the documented conventions, written out afresh."""
    C1, C2 = ph["C"]
    T, rate = [], []
    for C, p, F, Kr, kap in zip(ph["C"], ph["p"], ph["F"], ph["K_r"], ph["kappa"]):
        r = C.T @ (p - ph["com"])
        attractive = F[2] * J.T @ np.linalg.inv(Kr) @ J  # eq. (6)
        repulsive = -r[2] * F[2] * np.eye(2) + np.outer([r[1], -r[0]], [-F[1], F[0]])  # eq. (8)
        T.append(attractive + repulsive)
        rate.append(kap * -F[2])
    R0 = C1.T @ C2
    R22 = R0[:2, :2]
    Minv = np.linalg.inv(C1.T @ ph["inertia"] @ C1)
    M11, M22 = Minv[:2, :2], (R0.T @ Minv @ R0)[:2, :2]
    A1, A2, A3, A4 = M11 @ T[0], M22 @ T[1], -rate[0] * M11, -rate[1] * M22
    Z, I = np.zeros((2, 2)), np.eye(2)
    remote3, remote4 = (R22.T @ A3, R22 @ A4) if dissipation == "coupled" else (Z, Z)
    return np.block([[Z, Z, I, Z], [Z, Z, Z, I], [A1, R22 @ A2, A3, remote4], [R22.T @ A1, A2, remote3, A4]])


def remaining_spectrum(A: np.ndarray, zeros: int, power: int) -> np.ndarray:
    """The spectrum of A without its ``zeros`` structural zero eigenvalues (Jordan chains of
    length ``power``): balance the rad / rad/s blocks, take the left generalized null space at 0
    as the left singular vectors of Ãᵖ with the smallest singular values, restrict to its
    orthogonal complement (A-invariant) and check that it is."""
    w = np.sqrt(np.max(np.abs(A[4:, :4])))  # 1/s: makes both block rows of comparable size
    D = np.array([w] * 4 + [1.0] * 4)
    At = D[:, None] * A / D[None, :]
    U, sv, _ = np.linalg.svd(np.linalg.matrix_power(At, power))
    assert sv[-zeros] <= 1e-12 * sv[0] and sv[-zeros - 1] > 1e-9 * sv[0], sv  # exactly `zeros` null directions
    Q = U[:, :-zeros]  # orthonormal basis of the complement of the left null space
    B = Q.T @ At @ Q
    assert np.linalg.norm(At @ Q - Q @ B) <= 1e-10 * np.linalg.norm(At)  # invariant
    return np.linalg.eigvals(B)


@pytest.mark.parametrize("dissipation", ["coupled", "local"])
def test_general_grasp_stable_is_exactly_every_remaining_eigenvalue_decaying(dissipation):
    rng = np.random.default_rng(2412 + (dissipation == "local"))
    seen, skipped = Counter(), 0
    zeros, power = (2, 2) if dissipation == "coupled" else (1, 1)  # one null direction: not opposed
    for i in range(N_GENERAL // 2):
        data, ph = general_case(rng, undamped=(i % 5 == 4))
        res = run(data, dissipation=dissipation)
        a = res.attrs
        check_record(a)
        assert a["special_class"] is False and a["structural_zeros"] == zeros
        A = assemble_A(ph, dissipation)
        # the same matrix as the analyzer's (so the spectrum below is of the analyzer's model)
        np.testing.assert_allclose(res["A"].data, A, rtol=1e-9, atol=1e-12 * np.max(np.abs(A)))
        lam = remaining_spectrum(A, zeros, power)
        top = float(np.max(lam.real)) / float(np.max(np.abs(lam)))
        if ph["kappa"].max() == 0 and abs(top) < 1e-12:
            expected = "borderline"  # undamped and no mode grows: the spectrum is on the imaginary axis
        elif abs(top) <= BAND:
            skipped += 1
            continue
        else:
            expected = "stable" if top < 0 else "unstable"
        assert a["verdict"] == expected, (expected, top, a["reason"])
        assert a["stable"] == (expected == "stable")
        seen[expected] += 1
    assert skipped <= 1
    assert seen["stable"] >= 8 and seen["unstable"] >= 8 and seen["borderline"] >= 2, seen
