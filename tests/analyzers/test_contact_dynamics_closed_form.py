"""The general 8×8 A against the closed-form spectrum of the special class (Sec. 4.4, notes),
and the structure of its zero eigenvalues.

Random special-class grasps are generated from their physical description (random contact
frames, principal axes, curvatures, inverse inertias including the xz couplings the model
does not see, forces, rolling resistances) and pushed through the batched kernels; the closed
form is evaluated from the generating parameters, not from anything the analyzer derives.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from graspcli.analyzers import contact_dynamics as cd

N_CASES = 200


def rz(psi):
    c, s = np.cos(psi), np.sin(psi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def special_class_batch(rng, n=N_CASES):
    """Kernel inputs of ``n`` random special-class grasps and their generating parameters."""
    cases = []
    while len(cases) < n:
        C1 = Rotation.random(random_state=rng).as_matrix()
        C2 = C1 @ np.diag([1.0, -1.0, -1.0]) @ rz(rng.uniform(0, 2 * np.pi))  # z2 = −z1, any tangents
        com = rng.normal(size=3) * 0.01
        r = rng.uniform(0.01, 0.1)
        th = rng.uniform(0, np.pi)
        qx = np.array([np.cos(th), np.sin(th)])
        Q = np.column_stack([qx, cd.J @ qx])
        kx, ky = 1.0 / rng.uniform(0.005, 0.2, 2)  # either side of 1/k = r
        m1, m2, m3 = 10 ** rng.uniform(2, 5, 3)
        F_n, kappa = rng.uniform(0.5, 50), 10 ** rng.uniform(-4, -2)
        delta = 1.0 / np.array([ky, kx]) - r
        disc = kappa ** 2 - 2 * delta / (np.array([m1, m2]) * F_n)
        if np.any(np.abs(disc) < 1e-3 * kappa ** 2):
            continue  # critically damped pairs are defective: their eigenvalues are only √ε accurate
        R22 = (C1.T @ C2)[:2, :2]
        K1 = Q @ np.diag([kx, ky]) @ Q.T
        Minv = np.zeros((3, 3))
        Minv[:2, :2] = Q @ np.diag([m1, m2]) @ Q.T
        b = rng.normal(size=2) * 0.1 * min(m1, m2)
        Minv[:2, 2] = Minv[2, :2] = b
        Minv[2, 2] = m3 + b @ np.linalg.solve(Minv[:2, :2], b)
        cases.append(dict(C=np.stack([C1, C2]), pos=np.stack([com + r * C1[:, 2], com + r * C2[:, 2]]), com=com,
                          K_r=np.stack([K1, R22.T @ K1 @ R22]), M_obj=C1 @ np.linalg.inv(Minv) @ C1.T,
                          F=np.array([[0.0, 0.0, -F_n]] * 2), kappa=np.array([kappa, kappa]),
                          m=np.array([m1, m2]), k_perp=np.array([ky, kx]), r=r, F_n=F_n, kappa0=kappa))
    return {key: np.stack([c[key] for c in cases]) for key in cases[0]}


def general_matrix(b, dissipation):
    """A (batch, 8, 8), the structural complement S and the restricted A, from the kernels."""
    C, pos, F = b["C"], b["pos"], b["F"]
    r = cd.lever_arm(C, pos, b["com"][:, None, :])
    T = cd.attractive_torque_matrix(b["K_r"], F) + cd.repulsive_torque_matrix(r, F)
    rate = cd.rolling_resistance_rate(b["kappa"], F)
    R0, _ = cd.contact_frames_transform(C[:, 0], pos[:, 0], C[:, 1], pos[:, 1])
    R22 = R0[..., :2, :2]
    M11, M22 = cd.acceleration_maps(cd.inertia_in_contact_frame(b["M_obj"], C[:, 0]), R0)
    A = cd.dynamics_matrix(M11, M22, R22, T[:, 0], T[:, 1], rate[:, 0], rate[:, 1], dissipation)
    k = cd.structural_null_count(R22, 1e-9)
    assert np.all(k == 2)
    W = cd.structural_null_directions(R22, 2)
    S = cd.structural_complement(cd.rigid_rotation_basis(R0, 2), W, A, dissipation)
    L = cd.structural_left_subspace(W, A, dissipation)
    assert np.max(np.abs(np.swapaxes(L, -1, -2) @ S)) < 1e-12 * np.max(np.abs(S))  # S spans L^⊥
    assert S.shape[-1] == 8 - L.shape[-1]
    return A, S, cd.restrict(A, S)


@pytest.fixture(scope="module")
def batch():
    return special_class_batch(np.random.default_rng(20240607))


@pytest.mark.parametrize("dissipation", ["coupled", "local"])
def test_general_A_reproduces_the_closed_form_spectrum_to_1e_10(batch, dissipation):
    A, S, A_red = general_matrix(batch, dissipation)
    assert A_red.shape[-1] == (4 if dissipation == "coupled" else 6)
    numerical = np.linalg.eigvals(A_red)
    closed = cd.special_class_eigenvalues(batch["m"], batch["k_perp"], batch["r"], batch["F_n"], batch["kappa0"],
                                          dissipation)
    worst = 0.0
    for lam, ref in zip(numerical, closed):
        matched = cd.match_spectra(ref, lam)
        worst = max(worst, np.max(np.abs(matched - ref)) / np.max(np.abs(ref)))
    assert worst < 1e-10, worst
    assert np.max(cd.invariance_residual(A, S)) < 1e-14


def test_local_dissipation_gives_the_papers_printed_lambda3_and_lambda4(batch):
    """λ3 = −m1 F_n κ_f, λ4 = −m2 F_n κ_f (eq. 22) belong to the uncoupled-dissipation variant."""
    _, _, A_red = general_matrix(batch, "local")
    lam = np.linalg.eigvals(A_red)
    for j in range(2):
        printed = -batch["m"][:, j] * batch["F_n"] * batch["kappa0"]
        gap = np.min(np.abs(lam - printed[:, None]), axis=-1) / np.max(np.abs(lam), axis=-1)
        assert np.max(gap) < 1e-10


def test_coupled_A_has_four_structural_zeros_in_two_jordan_blocks_for_opposed_contacts(batch):
    """For each null direction w of P: (0, w)ᵀ A = 0 and (w, 0)ᵀ A = (0, w)ᵀ — a left Jordan
    chain of length 2 at 0 — so wᵀΔθ̇ is conserved and wᵀΔθ drifts; nothing else is at 0."""
    A, _, A_red = general_matrix(batch, "coupled")
    C = batch["C"]
    R22 = np.einsum("bji,bjk->bik", C[:, 0], C[:, 1])[:, :2, :2]
    W = cd.structural_null_directions(R22, 2)
    zero = np.zeros_like(W)
    eigvec = np.concatenate([zero, W], -2)
    partner = np.concatenate([W, zero], -2)
    norm = np.linalg.norm(A, axis=(-2, -1))[:, None, None]
    assert np.max(np.abs(np.swapaxes(eigvec, -1, -2) @ A) / norm) < 1e-15
    assert np.max(np.abs(np.swapaxes(partner, -1, -2) @ A - np.swapaxes(eigvec, -1, -2)) / norm) < 1e-15
    for a, ar in zip(A[:20], A_red[:20]):
        lam = np.sort(np.abs(np.linalg.eigvals(a)))
        # defective zeros come out near √ε, not ε: the hallmark of the Jordan blocks
        assert np.all(lam[:4] < 1e-7 * lam[-1]) and lam[4] > 1e-6 * lam[-1]
        assert np.min(np.abs(np.linalg.eigvals(ar))) > 1e-6 * lam[-1]  # none left after the reduction


def test_opposed_remaining_spectrum_is_the_rigid_rotation_of_the_object():
    """Diametrically opposed contacts, otherwise general (different curvatures on both sides,
    an off-centre centre of mass, different κ_f): restricted to states in which both Δθ_i are
    one rotation φ of the object (Δθ2 = R22ᵀ φ), the paper's model is φ̈ = M11 (τ1 + R22 τ2)."""
    rng = np.random.default_rng(7)
    for _ in range(25):
        C1 = Rotation.random(random_state=rng).as_matrix()
        C2 = C1 @ np.diag([1.0, -1.0, -1.0]) @ rz(rng.uniform(0, 2 * np.pi))
        com = rng.normal(size=3) * 0.01
        pos = np.stack([0.05 * C1[:, 2], -0.03 * C1[:, 2]])
        K = [(lambda X: X @ X.T + 5 * np.eye(2))(rng.normal(size=(2, 2)) * 20) for _ in range(2)]
        Fn = rng.uniform(1, 10)
        F = np.array([[0, 0, -Fn], [0, 0, -Fn]])
        kappa = rng.uniform(1e-4, 1e-2, 2)
        X = rng.normal(size=(3, 3))
        M_obj = X @ X.T * 1e-4 + 1e-4 * np.eye(3)
        C = np.stack([C1, C2])
        r = cd.lever_arm(C, pos, com)
        T = cd.attractive_torque_matrix(np.stack(K), F) + cd.repulsive_torque_matrix(r, F)
        rate = cd.rolling_resistance_rate(kappa, F)
        R0, _ = cd.contact_frames_transform(C1, pos[0], C2, pos[1])
        R22 = R0[:2, :2]
        M11, M22 = cd.acceleration_maps(cd.inertia_in_contact_frame(M_obj, C1), R0)
        A = cd.dynamics_matrix(M11, M22, R22, T[0], T[1], rate[0], rate[1])
        S = cd.structural_complement(cd.rigid_rotation_basis(R0, 2), cd.structural_null_directions(R22, 2), A)
        lam = np.linalg.eigvals(cd.restrict(A, S))
        stiff = M11 @ (T[0] + R22 @ T[1] @ R22.T)
        damp = -M11 * (rate[0] + rate[1])
        rigid = np.block([[np.zeros((2, 2)), np.eye(2)], [stiff, damp]])
        ref = np.linalg.eigvals(rigid)
        assert np.max(np.abs(cd.match_spectra(ref, lam) - ref)) < 1e-10 * np.max(np.abs(ref))


def test_non_opposed_contacts_have_two_structural_zeros():
    rng = np.random.default_rng(3)
    C1 = Rotation.random(random_state=rng).as_matrix()
    C2 = C1 @ Rotation.from_rotvec([2.5, 0.4, -0.3]).as_matrix()
    R22 = (C1.T @ C2)[:2, :2]
    assert cd.structural_null_count(R22, 1e-9) == 1
    W = cd.structural_null_directions(R22, 1)
    P = np.block([[np.eye(2), R22], [R22.T, np.eye(2)]])
    assert np.linalg.norm(P @ W) < 1e-15 and abs(np.linalg.norm(W) - 1) < 1e-15
