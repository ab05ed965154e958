"""The modal kernels against independent computations: cross products, finite differences of
forward kinematics and kinetic energy, dense transcriptions of the stiffness formulas,
scipy's solve_ivp for the free response, closed forms of one degree of freedom."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
from scipy.integrate import solve_ivp

from graspcli.analyzers import modal as m

RNG_SEED = 20240607


def rng(k: int = 0) -> np.random.Generator:
    return np.random.default_rng(RNG_SEED + k)


def spd(g: np.random.Generator, n: int, cond: float = 10.0) -> np.ndarray:
    Q, _ = np.linalg.qr(g.normal(size=(n, n)))
    return Q @ np.diag(np.geomspace(1.0, cond, n)) @ Q.T


# --------------------------------------------------------------------------------------------
# geometry and kinematics

def test_cross_matrix_is_the_cross_product_on_stacks():
    g = rng()
    p, v = g.normal(size=(4, 5, 3)), g.normal(size=(4, 5, 3))
    np.testing.assert_allclose(np.einsum("...ij,...j->...i", m.cross_matrix(p), v), np.cross(p, v), atol=1e-14)


def test_grasp_matrix_maps_contact_forces_to_moment_and_force_and_back_to_rigid_motion():
    g = rng(1)
    P, f = g.normal(size=(4, 3)), g.normal(size=(4, 3))
    W = m.grasp_matrix(P)
    assert W.shape == (6, 12)
    wrench = W @ f.ravel()
    np.testing.assert_allclose(wrench[:3], np.cross(P, f).sum(0), atol=1e-14)  # M = Σ P × f (eq. 2)
    np.testing.assert_allclose(wrench[3:], f.sum(0), atol=1e-14)  # F = Σ f (eq. 1)
    q = g.normal(size=6)  # small rotation φ, translation x
    d = (W.T @ q).reshape(4, 3)
    np.testing.assert_allclose(d, np.cross(q[:3], P) + q[3:], atol=1e-14)  # eq. (7)


def _fk_point(finger_dh, base, tip, values, prismatic):
    dh = finger_dh.copy()
    dh[:, 3] = np.where(prismatic, dh[:, 3], values)
    dh[:, 2] = np.where(prismatic, values, dh[:, 2])
    F = m.dh_frames(base, dh[:, 0], dh[:, 1], dh[:, 2], dh[:, 3])
    return F


def random_chain(g, N=4):
    dh = np.column_stack([g.uniform(0.01, 0.05, N), g.uniform(-2, 2, N), g.uniform(-0.02, 0.02, N),
                          g.uniform(-2, 2, N)])
    prismatic = np.zeros(N, bool)
    prismatic[1] = True
    base = np.eye(4)
    base[:3, :3] = scipy.linalg.expm(m.cross_matrix(g.normal(size=3)))
    base[:3, 3] = g.normal(size=3) * 0.05
    return dh, prismatic, base


def test_contact_jacobian_equals_finite_differences_of_the_dh_forward_kinematics():
    g = rng(2)
    dh, prismatic, base = random_chain(g)
    tip = np.array([0.01, -0.005, 0.003])
    J = m.contact_jacobian(m.dh_frames(base, *dh.T), tip, prismatic)
    x0 = np.where(prismatic, dh[:, 2], dh[:, 3])
    h = 1e-6
    Jfd = np.zeros_like(J)
    for j in range(len(x0)):
        e = np.zeros(len(x0))
        e[j] = h
        Fp, Fm = _fk_point(dh, base, tip, x0 + e, prismatic), _fk_point(dh, base, tip, x0 - e, prismatic)
        Jfd[:, j] = ((Fp[-1, :3, :3] @ tip + Fp[-1, :3, 3]) - (Fm[-1, :3, :3] @ tip + Fm[-1, :3, 3])) / (2 * h)
    np.testing.assert_allclose(J, Jfd, atol=1e-9)


def test_joint_space_inertia_equals_the_kinetic_energy_of_the_links_by_finite_differences():
    g = rng(3)
    dh, prismatic, base = random_chain(g)
    N = len(dh)
    masses = g.uniform(0.01, 0.05, N)
    coms = g.normal(size=(N, 3)) * 0.01
    inertias = np.stack([spd(g, 3) * 1e-6 for _ in range(N)])
    M = m.joint_space_inertia(m.dh_frames(base, *dh.T), masses, coms, inertias, prismatic)
    x0 = np.where(prismatic, dh[:, 2], dh[:, 3])
    qd = g.normal(size=N)
    h = 1e-6
    Fp, Fm = _fk_point(dh, base, None, x0 + h * qd, prismatic), _fk_point(dh, base, None, x0 - h * qd, prismatic)
    T = 0.0
    for j in range(N):
        cp = Fp[j + 1, :3, :3] @ coms[j] + Fp[j + 1, :3, 3]
        cm = Fm[j + 1, :3, :3] @ coms[j] + Fm[j + 1, :3, 3]
        v = (cp - cm) / (2 * h)
        dR = (Fp[j + 1, :3, :3] - Fm[j + 1, :3, :3]) / (2 * h)
        R = _fk_point(dh, base, None, x0, prismatic)[j + 1, :3, :3]
        Wx = dR @ R.T  # [ω×]
        w = np.array([Wx[2, 1], Wx[0, 2], Wx[1, 0]])
        T += 0.5 * masses[j] * v @ v + 0.5 * w @ (R @ inertias[j] @ R.T) @ w
    assert 0.5 * qd @ M @ qd == pytest.approx(T, rel=1e-8)


# --------------------------------------------------------------------------------------------
# stiffness models

def plain_series(P, J_blocks, Kc_blocks, Kq_blocks):
    """A plain transcription of K = W (K_c⁻¹ + J K_q⁻¹ Jᵀ)⁻¹ Wᵀ with dense matrices."""
    k = len(P)
    W = np.zeros((6, 3 * k))
    for i, p in enumerate(P):
        W[:3, 3 * i:3 * i + 3] = np.array([[0, -p[2], p[1]], [p[2], 0, -p[0]], [-p[1], p[0], 0]])
        W[3:, 3 * i:3 * i + 3] = np.eye(3)
    J = scipy.linalg.block_diag(*J_blocks)
    Kc = scipy.linalg.block_diag(*Kc_blocks)
    Kq = scipy.linalg.block_diag(*Kq_blocks)
    return W @ np.linalg.inv(np.linalg.inv(Kc) + J @ np.linalg.inv(Kq) @ J.T) @ W.T


@pytest.mark.parametrize("k", [2, 3, 7])
def test_series_stiffness_on_blocks_equals_the_dense_formula_for_a_stack_of_grasps(k):
    g = rng(10 + k)
    B = 400  # large enough to take the cofactor-inverse path too
    P = g.normal(size=(B, k, 3)) * 0.05
    J = g.normal(size=(B, k, 3, 3)) * 0.05
    A = g.normal(size=(B, k, 3, 3))
    Kc = A @ np.swapaxes(A, -1, -2) * 100 + 50 * np.eye(3)
    kq = g.uniform(1, 10, size=(B, k, 3))
    K = m.series_stiffness(P, J, Kc, kq)
    for b in (0, 17, B - 1):
        ref = plain_series(P[b], J[b], Kc[b], [np.diag(v) for v in kq[b]])
        np.testing.assert_allclose(K[b], ref, rtol=1e-10, atol=1e-10 * np.abs(ref).max())
    Kfull = m.series_stiffness(P[:3], J[:3], Kc[:3], np.einsum("...i,ij->...ij", kq[:3], np.eye(3)))
    np.testing.assert_allclose(Kfull, K[:3], rtol=1e-11, atol=1e-11 * np.abs(K[:3]).max())
    W = m.grasp_matrix(P[:3])
    dense = m.series_stiffness_dense(W, np.stack([scipy.linalg.block_diag(*j) for j in J[:3]]),
                                     np.stack([scipy.linalg.block_diag(*c) for c in Kc[:3]]),
                                     np.stack([np.diag(v.ravel()) for v in kq[:3]]))
    np.testing.assert_allclose(dense, K[:3], rtol=1e-10, atol=1e-10 * np.abs(K[:3]).max())


def test_padded_fingers_with_fewer_joints_add_no_compliance():
    g = rng(20)
    Jb = [g.normal(size=(3, 2)), g.normal(size=(3, 4)), g.normal(size=(3, 3))]
    Kqb = [np.diag(g.uniform(1, 5, J.shape[1])) for J in Jb]
    Kcb = [spd(g, 3) * 100 for _ in Jb]
    P = g.normal(size=(3, 3))
    Jp, Kqp = m._padded(Jb, Kqb)
    np.testing.assert_allclose(m.series_stiffness(P, Jp, np.stack(Kcb), Kqp), plain_series(P, Jb, Kcb, Kqb),
                               rtol=1e-10, atol=1e-12)


def test_series_combination_is_the_inverse_compliance_sum_and_its_limit_for_singular_dampers():
    g = rng(21)
    A = spd(g, 6)
    J = g.normal(size=(6, 8))
    B = spd(g, 8)
    ref = np.linalg.inv(np.linalg.inv(A) + J @ np.linalg.inv(B) @ J.T)
    np.testing.assert_allclose(m.series_combination(A, J, B), ref, rtol=1e-10, atol=1e-12)
    Bs = np.diag([0.0, 1, 2, 0.0, 3, 1, 1, 2])  # two undamped joints
    eps = 1e-9
    limit = np.linalg.inv(np.linalg.inv(A) + J @ np.linalg.inv(Bs + eps * np.eye(8)) @ J.T)
    np.testing.assert_allclose(m.series_combination(A, J, Bs), limit, rtol=1e-6, atol=1e-7)
    np.testing.assert_allclose(m.series_combination(np.zeros((6, 6)), J, B), 0.0, atol=1e-15)


# --------------------------------------------------------------------------------------------
# the eigenproblem

def random_system(g, n, kind):
    I = spd(g, n, 5.0)
    K = spd(g, n, 20.0) * 100.0
    L = np.linalg.cholesky(I)
    Li = np.linalg.inv(L)
    Kt = Li @ K @ Li.T
    if kind == "critical":  # every mode critically damped: C̃ = 2 √K̃
        lam, V = np.linalg.eigh(Kt)
        C = L @ (V @ np.diag(2 * np.sqrt(lam)) @ V.T) @ L.T
    elif kind == "undamped":
        C = np.zeros((n, n))
    elif kind == "overdamped":
        C = spd(g, n, 3.0) * 200.0
    else:
        C = spd(g, n, 10.0) * 0.5
    return I, 0.5 * (C + C.T), K


@pytest.mark.parametrize("kind", ["light", "critical", "undamped", "overdamped"])
def test_roots_solve_the_quadratic_eigenproblem(kind):
    I, C, K = random_system(rng(30), 5, kind)
    lam, P, _ = m.quadratic_eigen(I, C, K)
    assert lam.shape == (10,) and P.shape == (5, 10)
    scale = np.abs(K).max()
    for i in range(10):
        r = (I * lam[i] ** 2 + C * lam[i] + K) @ P[:, i]
        assert np.abs(r).max() <= 1e-6 * scale * np.abs(P[:, i]).max()
        assert (P[:, i].conj() @ I @ P[:, i]).real == pytest.approx(1.0, rel=1e-12)
    ref = scipy.linalg.eigvals(np.block([[np.zeros((5, 5)), np.eye(5)], [-K, -C]]),
                               np.block([[np.eye(5), np.zeros((5, 5))], [np.zeros((5, 5)), I]]))
    tol = 1e-6 if kind == "critical" else 1e-9  # defective roots split by ~√ε
    dist = np.abs(lam[:, None] - ref[None, :])
    assert max(dist.min(0).max(), dist.min(1).max()) <= tol * np.abs(ref).max()


def test_one_degree_of_freedom_parameters_match_the_closed_forms():
    mass, k = 2.0, 800.0
    for zeta in (0.05, 0.5, 2.0):  # underdamped and overdamped
        c = 2 * zeta * np.sqrt(k * mass)
        lam, P, Y = m.quadratic_eigen(np.array([[mass]]), np.array([[c]]), np.array([[k]]))
        pairs = m.pair_roots(lam, Y)
        pp = m.pair_parameters(lam[pairs])
        wn = np.sqrt(k / mass)
        assert pp["omega_n"][0] == pytest.approx(wn, rel=1e-12)
        assert pp["zeta"][0] == pytest.approx(zeta, rel=1e-12)
        assert pp["s"][0] == pytest.approx(c / (2 * mass), rel=1e-12)
        rp = m.root_parameters(lam)
        if zeta < 1:
            assert rp["omega_d"] == pytest.approx([wn * np.sqrt(1 - zeta ** 2)] * 2, rel=1e-12)
            assert rp["zeta"] == pytest.approx([zeta] * 2, rel=1e-12)
            assert pp["omega"][0] == pytest.approx(wn * np.sqrt(1 - zeta ** 2), rel=1e-12)
        else:  # real roots −ω(ζ ∓ √(ζ²−1)); the slow one first, τ = 1/s per root
            slow = wn * (zeta - np.sqrt(zeta ** 2 - 1))
            assert -lam[pairs[0, 0]].real == pytest.approx(slow, rel=1e-10)
            assert rp["tau"][pairs[0, 0]] == pytest.approx(1 / slow, rel=1e-10)
            assert rp["zeta"][pairs[0, 0]] == pytest.approx(1.0)


def test_real_roots_are_paired_by_mode_under_proportional_overdamping():
    # two modes (ω = 1, 10) with ζ = 3 and 1.5: the four real roots interleave in value
    I = np.eye(2)
    Q, _ = np.linalg.qr(rng(31).normal(size=(2, 2)))
    w = np.array([1.0, 10.0])
    z = np.array([3.0, 1.5])
    K = Q @ np.diag(w ** 2) @ Q.T
    C = Q @ np.diag(2 * z * w) @ Q.T
    lam, _, Y = m.quadratic_eigen(I, C, K)
    pairs = m.pair_roots(lam, Y)
    pp = m.pair_parameters(lam[pairs])
    np.testing.assert_allclose(pp["omega_n"], w, rtol=1e-10)
    np.testing.assert_allclose(pp["zeta"], z, rtol=1e-10)


def test_objective_is_minus_the_weighted_sum_of_decay_rates():
    assert m.objective([1.0, 2.0, 3.0], [1.0, 0.5, 2.0]) == pytest.approx(-(1 + 1 + 6))


# --------------------------------------------------------------------------------------------
# classification

def classify(I, C, K):
    lam, _, _ = m.quadratic_eigen(I, C, K)
    return m.classify(lam, I, C, K)[0]


def test_classification_of_the_typical_cases():
    E = np.eye(3)
    K = np.diag([1.0, 4.0, 9.0])
    assert classify(E, 0.1 * E, K) == "asymptotically stable"
    assert classify(E, 0 * E, K) == "stable"  # undamped: every root on the axis, semisimple
    assert classify(E, np.diag([0.0, 1.0, 1.0]), K) == "stable"  # incomplete, mode 1 undamped
    assert classify(E, 0.1 * E, np.diag([1.0, -4.0, 9.0])) == "unstable"  # indefinite K
    assert classify(E, E, np.diag([1.0, 4.0, 0.0])) == "stable"  # zero root damped: a new rest position
    assert classify(E, np.diag([1.0, 1.0, 0.0]), np.diag([1.0, 4.0, 0.0])) == "unstable"  # free drift
    assert classify(E, 0 * E, 0 * E) == "unstable"


def test_incomplete_dissipation_can_still_be_asymptotically_stable():
    # a two-mass chain with one damper: C ⪰ 0 is singular, but no mode shape lies in its null space
    I = np.eye(2)
    K = np.array([[2.0, -1.0], [-1.0, 1.0]])
    C = np.diag([0.0, 0.1])
    assert m.definiteness(C)[0] == "positive semidefinite"
    assert classify(I, C, K) == "asymptotically stable"


def test_definiteness_labels_and_ranks_do_not_depend_on_unit_scaling():
    D = np.diag([1e-3, 1e-3, 1e3])
    assert m.definiteness(D @ np.diag([2.0, 1.0, 3.0]) @ D) == ("positive definite", 3)
    assert m.definiteness(D @ np.diag([2.0, 0.0, 3.0]) @ D) == ("positive semidefinite", 2)
    assert m.definiteness(np.diag([1.0, -1e-6, 1.0])) == ("indefinite", 3)
    assert m.definiteness(np.zeros((2, 2))) == ("zero", 0)
    assert m.numerical_rank(np.diag([1e-6, 1.0, 1e6])) == 3


# --------------------------------------------------------------------------------------------
# free response (eqs. 50–55) against direct integration

def integrate(I, C, K, q0, qd0, t):
    n = len(q0)
    Iinv = np.linalg.inv(I)

    def rhs(_, z):
        return np.concatenate([z[n:], -Iinv @ (C @ z[n:] + K @ z[:n])])

    scale = max(np.abs(q0).max(), np.abs(qd0).max() / np.sqrt(np.abs(np.linalg.eigvals(Iinv @ K)).max()))
    sol = solve_ivp(rhs, (t[0], t[-1]), np.concatenate([q0, qd0]), method="DOP853", t_eval=t,
                    rtol=1e-13, atol=1e-16 * scale)
    assert sol.success
    return sol.y[:n].T, sol.y[n:].T


@pytest.mark.parametrize("kind,method", [("light", "modal"), ("overdamped", "modal"), ("undamped", "modal"),
                                         ("critical", "matrix exponential")])
def test_free_response_matches_solve_ivp_to_1e_8(kind, method):
    g = rng(40)
    n = 4
    I, C, K = random_system(g, n, kind)
    q0, qd0 = g.normal(size=n) * 1e-3, g.normal(size=n) * 1e-2
    w_min = np.sqrt(np.linalg.eigvalsh(np.linalg.inv(np.linalg.cholesky(I)) @ K
                                       @ np.linalg.inv(np.linalg.cholesky(I)).T).min())
    t = np.linspace(0.0, 3 * 2 * np.pi / w_min, 301)
    q, qd, used, _ = m.free_response(I, C, K, q0, qd0, t)
    assert used == method
    q_ref, qd_ref = integrate(I, C, K, q0, qd0, t)
    assert np.abs(q - q_ref).max() <= 1e-8 * np.abs(q_ref).max()
    assert np.abs(qd - qd_ref).max() <= 1e-8 * np.abs(qd_ref).max()
    np.testing.assert_allclose(q[0], q0, rtol=0, atol=1e-12 * np.abs(q0).max())


def test_free_response_of_a_critically_damped_oscillator_is_the_closed_form():
    # q = (q0 + (q̇0 + ω q0) t) e^{−ωt}: a double (defective) root
    w = 30.0
    t = np.linspace(0, 0.5, 101)
    q, _, method, cond = m.free_response(np.eye(1), np.array([[2 * w]]), np.array([[w * w]]),
                                         [1e-3], [0.2], t)
    assert method == "matrix exponential" and cond > m.MODAL_COND_LIMIT
    np.testing.assert_allclose(q[:, 0], (1e-3 + (0.2 + w * 1e-3) * t) * np.exp(-w * t), rtol=1e-12, atol=1e-18)


def test_free_response_with_a_damped_zero_root_settles_at_a_displaced_position():
    I, C, K = np.eye(2), np.eye(2), np.diag([4.0, 0.0])
    t = np.linspace(0, 20, 201)
    q, _, _, _ = m.free_response(I, C, K, [0.0, 0.0], [0.0, 1.0], t)
    q_ref, _ = integrate(I, C, K, np.zeros(2), np.array([0.0, 1.0]), t)
    assert np.abs(q - q_ref).max() <= 1e-8 * np.abs(q_ref).max()
    assert q[-1, 1] == pytest.approx(1.0, rel=1e-8)  # x(∞) = v0 m / c


def test_a_lightly_damped_slow_mode_beside_a_very_stiff_one_stays_asymptotically_stable():
    # proportional system, frequencies 1 and 1e5 rad/s, ζ = 0.01 each, in rotated coordinates;
    # rounding K = Q Λ Qᵀ alone moves the unit eigenvalue by ~ε·1e10 ≈ 2e-6
    Q, _ = np.linalg.qr(rng(50).normal(size=(3, 3)))
    w = np.array([1.0, 3e3, 1e5])
    K = Q @ np.diag(w ** 2) @ Q.T
    C = Q @ np.diag(2 * 0.01 * w) @ Q.T
    lam, _, Y = m.quadratic_eigen(np.eye(3), C, K)
    slow = lam[np.argmin(np.abs(lam))]
    assert slow.real == pytest.approx(-0.01, rel=1e-6)
    assert abs(slow.imag) == pytest.approx(np.sqrt(1 - 1e-4), rel=1e-5)
    assert m.classify(lam, np.eye(3), C, K)[0] == "asymptotically stable"
    np.testing.assert_allclose(m.pair_parameters(lam[m.pair_roots(lam, Y)])["zeta"], 0.01, rtol=1e-5)


def test_energy_argument_decides_what_tiny_roots_cannot():
    from graspcli.analyzers import modal as m

    E = np.eye(2)
    # a growing root of 9e-5 1/s, far below root_rtol·max|λ|: K indefinite decides "unstable"
    K = np.diag([1e6, -9e-5])
    lam = m.quadratic_eigen(E, E, K)[0]
    kind, reason = m.energy_check(*m.classify(lam, E, E, K), m.stiffness_sign(K))
    assert kind == "unstable" and "negative stiffness" in reason
    # K ≻ 0 with a very soft undamped direction: simple roots ±3e-5 i, never "unstable"
    K, C = np.diag([1e6, 1e-9]), np.diag([1.0, 0.0])
    lam = m.quadratic_eigen(E, C, K)[0]
    kind, _ = m.energy_check(*m.classify(lam, E, C, K), m.stiffness_sign(K))
    assert kind == "stable"


def test_damping_left_out_of_one_finger_is_zero_there_not_for_the_whole_hand():
    from graspcli.pipeline import analyze
    from graspcli.spec import load_spec
    from conftest import SPECS

    text = (SPECS / "modal_three_finger_cylinder.yaml").read_text()
    last = text.rindex("joint_defaults: {stiffness: 10, damping: 0.02}")
    partial = text[:last] + "joint_defaults: {stiffness: 10}" + text[last + len("joint_defaults: {stiffness: 10, damping: 0.02}"):]
    full = analyze(load_spec("full.yaml", text=text))["modal"]
    part = analyze(load_spec("part.yaml", text=partial))["modal"]
    C_full, C_part = full["matrices/C"].data, part["matrices/C"].data
    assert np.abs(C_part).max() > 0
    # removing one finger's damping removes exactly its share G_3 C_θ,3 G_3ᵀ, a PSD matrix
    assert np.all(np.linalg.eigvalsh(C_full - C_part) > -1e-12 * np.abs(C_full).max())
    assert not np.allclose(C_full, C_part)


def test_objective_weights_follow_the_pair_order_of_eq_59():
    from graspcli.pipeline import analyze
    from graspcli.spec import load_spec
    from conftest import SPECS

    text = (SPECS / "modal_three_finger_cylinder.yaml").read_text()
    rho = [6.0, 5.0, 4.0, 3.0, 2.0, 1.0]
    g = analyze(load_spec("w.yaml", text=text.replace("weights: [1, 1, 1, 1, 1, 1]", f"weights: {rho}")))["modal"]
    s = g["pairs/s"].data
    assert g["pairs/weights"].data.tolist() == rho
    assert len(set(np.round(s, 12))) > 1  # distinct decay rates: a reordering would show
    assert g.attrs["F"] == pytest.approx(-float(np.dot(rho, s)), rel=1e-12)
    # pairs are in ascending natural frequency, as the spec's weights assume
    assert np.all(np.diff(g["pairs/omega_n"].data) >= 0)
