"""Theorem 1 against the definiteness of the full 6×6 Hessian, the exact forms of conditions
(31)–(32), the decoupled case (eqs. 33–41) and the β_g sweep's boundary at β_g*."""

from __future__ import annotations

import math

import numpy as np
import pytest

import gravity_spring_referee as ref
from graspcli.analyzers import gravity_spring as gs

BETA = np.linspace(0.0, np.pi, 181)


def parameters(G: dict):
    sums = gs.stiffness_sums(G["r"], G["alpha"], G["k"], G["delta"])
    M = gs.gravity_effect(G["r_g"], G["m"], G["g"])
    params = gs.normalised_parameters(sums, M)
    tilde = gs.schur_parameters(params)
    e2, e2p = gs.quadratic_roots(tilde[0], tilde[1], tilde[3])
    return sums, M, params, tilde, float(e2), float(e2p)


@pytest.fixture(scope="module")
def random_grasps():
    rng = np.random.default_rng(2024)
    out = []
    for i in range(360):
        n = (3, 4, 5, 6)[i % 4]
        # larger internal forces now and then make c̃ ≤ 0 (a radial preload beating k_y r) likely
        internal = None if i % 3 else float(rng.uniform(20, 200))
        out.append(ref.random_equilibrium_grasp(rng, n, internal=internal))
    return out


def test_theorem1_agrees_with_positive_definiteness_of_the_hessian_over_a_beta_sweep(random_grasps):
    kinds, checked, skipped = set(), 0, 0
    for G in random_grasps:
        sums, M, params, tilde, e2, _ = parameters(G)
        x = np.cos(BETA)
        H = gs.grasp_hessian(sums[None, :], np.full(BETA.shape, M), x)
        lam = np.linalg.eigvalsh(H)
        # a point whose margin is within round-off of zero decides nothing: leave it out
        near = (np.abs(e2 - x) < 1e-9 * max(1.0, abs(e2))) | (abs(tilde[2]) < 1e-9)
        pd = lam[:, 0] > 0
        theorem = gs.theorem1_stable(tilde[2], e2, x)
        assert np.array_equal(pd[~near], theorem[~near]), (G, np.nonzero(pd != theorem))
        # Cholesky is a second, independent test of definiteness
        for j in np.nonzero(~near)[0][::30]:
            try:
                np.linalg.cholesky(H[j])
                chol = True
            except np.linalg.LinAlgError:
                chol = False
            assert chol == theorem[j]
        checked += int(np.sum(~near))
        skipped += int(np.sum(near))
        kinds.add(gs.region_kind(float(tilde[2]), e2) + ("/c" if tilde[2] <= 0 else ""))
    assert checked > 60_000 and skipped <= 5
    # every regime was exercised: a cone, always stable, never by c̃ ≤ 0 and never by ẽ2 ≤ −1
    assert {"cone", "always stable", "never/c", "never"} <= kinds, kinds


def test_stable_set_and_cone_angle_follow_theorem1_and_eq30(random_grasps):
    for G in random_grasps[:80]:
        _, _, _, tilde, e2, _ = parameters(G)
        ct = float(tilde[2])
        lo, hi = gs.stable_cos_interval(ct, e2)
        beta_star = float(gs.cone_half_angle(ct, e2))
        kind = gs.region_kind(ct, e2)
        x = np.cos(BETA)
        stable = gs.theorem1_stable(ct, e2, x)
        if kind == "never":
            assert math.isnan(lo) and math.isnan(beta_star) and not stable.any()
        elif kind == "always stable":
            assert (lo, hi, beta_star) == (-1.0, 1.0, 0.0) and stable[1:].all()
        else:
            assert lo == -1.0 and hi == pytest.approx(e2) and beta_star == pytest.approx(math.acos(e2))
            np.testing.assert_array_equal(stable, BETA > beta_star)


def test_sweep_sign_change_of_the_smallest_eigenvalue_falls_at_beta_star(random_grasps):
    spacing = BETA[1] - BETA[0]
    cones = 0
    for G in random_grasps:
        sums, M, _, tilde, e2, _ = parameters(G)
        if gs.region_kind(float(tilde[2]), e2) != "cone":
            continue
        lam = gs.min_eigenvalue_over_x(sums, M, np.cos(BETA))
        boundary = gs.sign_change(BETA, lam)
        assert abs(boundary - math.acos(e2)) < spacing
        assert np.all(lam[BETA > math.acos(e2) + 1e-9] > 0) and np.all(lam[BETA < math.acos(e2) - 1e-9] < 0)
        cones += 1
    assert cones > 50


# --- conditions (31)–(32): the exact forms (errata) ---------------------------------------------


def test_exact_forms_of_conditions_31_and_32_equal_the_root_tests():
    rng = np.random.default_rng(31)
    a, b = rng.uniform(-6, 6, (2, 200_000))
    d = rng.uniform(-3, 3, 200_000)
    e2 = gs.quadratic_roots(a, b, d)[..., 0]
    clear_m1, clear_p1 = np.abs(e2 + 1) > 1e-9, np.abs(e2 - 1) > 1e-9
    np.testing.assert_array_equal(gs.root_above_minus_one(a, b, d)[clear_m1], (e2 > -1)[clear_m1])
    np.testing.assert_array_equal(gs.root_above_one(a, b, d)[clear_p1], (e2 > 1)[clear_p1])
    inside = gs.root_above_minus_one(a, b, d) & ~gs.root_above_one(a, b, d)
    ok = clear_m1 & clear_p1
    np.testing.assert_array_equal(inside[ok], ((e2 > -1) & (e2 < 1))[ok])
    # the printed forms alone are wrong on a good share of these points
    printed_31 = (a + 1) * (b + 1) > d**2
    printed_32 = (a - 1) * (b - 1) > d**2
    assert np.count_nonzero(printed_31 != (e2 > -1)) > 1000
    assert np.count_nonzero(printed_32 != (e2 > 1)) > 1000


@pytest.mark.parametrize("a, b, d, printed, exact_root", [
    (-3.0, -3.0, 0.0, "31", -3.0),  # (a+1)(b+1) = 4 > 0 = d², yet ẽ2 = −3 < −1
    (0.0, 0.0, 0.5, "32", -0.5),  # (a−1)(b−1) = 1 > 0.25 = d², yet ẽ2 = −0.5 < 1
])
def test_printed_conditions_fail_on_the_counterexamples_of_the_errata(a, b, d, printed, exact_root):
    e2 = float(gs.quadratic_roots(a, b, d)[0])
    assert e2 == pytest.approx(exact_root)
    if printed == "31":
        assert (a + 1) * (b + 1) > d**2 and not gs.root_above_minus_one(a, b, d) and e2 < -1
    else:
        assert (a - 1) * (b - 1) > d**2 and not gs.root_above_one(a, b, d) and e2 < 1


def test_roots_bracket_a_tilde_and_b_tilde_lemma2():
    rng = np.random.default_rng(25)
    a, b, d = rng.normal(0, 3, (3, 10_000))
    e, ep = np.moveaxis(gs.quadratic_roots(a, b, d), -1, 0)
    tol = 1e-12 * (1 + np.abs(a) + np.abs(b) + np.abs(d))
    assert np.all(e <= np.minimum(a, b) + tol) and np.all(ep >= np.maximum(a, b) - tol)
    np.testing.assert_allclose((e - a) * (e - b) - d**2, 0, atol=1e-9)


# --- the decoupled case (eqs. 33–41) -------------------------------------------------------------


def decoupled_grasp(rng: np.random.Generator, n: int) -> dict:
    """A random equilibrium grasp with Σ k_y r (S, C) = Σ k_z r (S, C) = 0: e = f = g = h = 0."""
    while True:
        k = rng.uniform(100, 3000, (n, 3))
        if n == 3:  # two constraints on 3 points need k_y ∝ k_z, else the points fall on a line
            k[:, 2] = k[:, 1] * rng.uniform(0.5, 3)
        pts = rng.normal(0, 0.05, (n, 2))
        Wc = np.stack([k[:, 1], k[:, 2]])  # Σ k_y p = Σ k_z p = 0
        P = np.eye(n) - np.linalg.pinv(Wc) @ Wc
        pts = P @ pts
        r = np.hypot(pts[:, 0], pts[:, 1])
        if r.min() > 0.01:
            break
    G = ref.random_equilibrium_grasp(rng, n)
    G["alpha"] = np.arctan2(pts[:, 1], pts[:, 0])
    G["r"], G["k"] = r, k
    # rebuild the equilibrium for the new contacts and stiffness
    w = G["m"] * G["g"] * np.array([0.0, 0.0, -1.0])
    A = ref.equilibrium_matrix(G["r"], G["alpha"])
    rhs = -np.concatenate([w, np.cross(G["p_g"], w)])
    f = np.linalg.lstsq(A, rhs, rcond=None)[0] + np.linalg.svd(A)[2][6:].T @ rng.normal(0, G["m"] * 9.8, 3 * n - 6)
    G["forces"] = f.reshape(n, 3)
    G["delta"] = -np.einsum("nji,nj->ni", ref.rz(G["alpha"]), G["forces"]) / k
    return G


@pytest.mark.parametrize("n", [3, 4, 6])
def test_decoupled_grasps_have_tilde_quantities_equal_to_the_plain_ones_eq39_40(n):
    rng = np.random.default_rng(40 + n)
    for _ in range(10):
        G = decoupled_grasp(rng, n)
        assert np.max(np.abs(ref.fd_gradient(G))) < 1e-8 * G["m"] * G["g"]
        sums, M, params, tilde, e2t, e2pt = parameters(G)
        assert gs.decoupling_holds(G["r"], G["alpha"], G["k"], 1e-9)
        H = gs.grasp_hessian(sums, M, 0.3)
        np.testing.assert_allclose(H[:3, 3:], 0, atol=1e-9 * np.max(np.abs(H)))  # K_pφ = 0 (eq. 33)
        a, b, c, d = params[:4]
        e2, e2p = gs.quadratic_roots(a, b, d)
        scale = 1 + abs(a) + abs(b) + abs(d)
        assert abs(e2t - e2) < 1e-9 * scale and abs(e2pt - e2p) < 1e-9 * scale  # first lines of (39), (40)
        assert tilde[2] == pytest.approx(c, rel=1e-9, abs=1e-9 * scale)  # c̃ = c (proof of Theorem 2)
        assert math.isnan(float(gs.e_y(a, b, d, params[6], params[7]))) or np.hypot(params[6], params[7]) < 1e-9


def test_coupled_grasps_order_the_roots_as_in_eqs_39_40_45(random_grasps):
    for G in random_grasps:
        _, _, params, tilde, e2t, e2pt = parameters(G)
        a, b, c, d, e, f, g, h = params[:8]
        if np.hypot(g, h) < 1e-6 * (abs(a) + abs(b)):
            continue
        e2, e2p = (float(v) for v in gs.quadratic_roots(a, b, d))
        ey = float(gs.e_y(a, b, d, g, h))
        scale = 1e-12 * (1 + abs(a) + abs(b) + abs(d))
        assert e2t < e2 + scale and e2pt < e2p + scale
        assert e2 - scale <= ey <= e2p + scale  # (45)
        assert e2t <= ey + scale <= e2pt + 2 * scale  # ẽ2 ∈ (−∞, e2), ẽ2' ∈ (e_y, e2') (Fig. 7)


def test_limits_of_eqs_39_40_as_p_varies_with_a_b_d_g_h_fixed(random_grasps):
    """The limits hold with a, b, d, g, h fixed and only p → ∞ or p → 0 (errata: ‖(g, h)‖)."""
    for G in random_grasps[:40]:
        _, _, params, _, _, _ = parameters(G)
        a, b, c, d, e, f, g, h = params[:8]
        e2, e2p = (float(v) for v in gs.quadratic_roots(a, b, d))
        ey = float(gs.e_y(a, b, d, g, h))

        def roots_at(p):
            pv = params.copy()
            pv[8] = p
            t = gs.schur_parameters(pv)
            return [float(v) for v in gs.quadratic_roots(t[0], t[1], t[3])]

        p0 = float(params[8])
        big = roots_at(p0 * 1e9)
        assert big[0] == pytest.approx(e2, abs=1e-6 * (1 + abs(e2))) and big[1] == pytest.approx(e2p, abs=1e-6 * (1 + abs(e2p)))
        small = roots_at(p0 * 1e-9)
        assert small[0] < -1e6 * (1 + abs(e2))
        assert small[1] == pytest.approx(ey, abs=1e-6 * (1 + abs(ey)))
        # and monotone in between: more vertical stiffness p only raises ẽ2
        ladder = [roots_at(p0 * s)[0] for s in (1e-3, 1e-1, 1.0, 10.0, 1e3)]
        assert all(x <= y + 1e-12 for x, y in zip(ladder, ladder[1:]))


def test_scaling_every_k_z_physically_does_not_give_the_limit_of_eq39(random_grasps):
    """Errata: k_z also enters A, B, D (k_z r terms), so ẽ2 does not tend to the e2 of the
    unscaled grasp — it grows without bound with the vertical stiffness."""
    G = next(G for G in random_grasps if gs.region_kind(float(parameters(G)[3][2]), parameters(G)[4]) == "cone")
    _, _, params, _, e2t, _ = parameters(G)
    e2 = float(gs.quadratic_roots(params[0], params[1], params[3])[0])
    G2 = dict(G, k=G["k"] * np.array([1.0, 1.0, 1e6]))
    _, _, _, _, e2t_big, _ = parameters(G2)
    assert abs(e2t_big - e2) > 1e3 * abs(e2t - e2)
