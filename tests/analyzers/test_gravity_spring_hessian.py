"""The gravity-spring Hessian (eqs. 7–10) and equilibrium (eqs. 5–6) against the independent
referee: finite differences of the potential energy U(u) of eqs. (1)–(3)."""

from __future__ import annotations

import numpy as np
import pytest

import gravity_spring_referee as ref
from graspcli.analyzers import gravity_spring as gs
from graspcli.pipeline import analyze
from graspcli.spec import load_spec
from conftest import SPECS


def analytic_hessian(G: dict, beta_g: float | None = None) -> np.ndarray:
    sums = gs.stiffness_sums(G["r"], G["alpha"], G["k"], G["delta"])
    M = gs.gravity_effect(G["r_g"], G["m"], G["g"])
    return gs.grasp_hessian(sums, M, np.cos(G["beta_g"] if beta_g is None else beta_g))


def relative_error(H: np.ndarray, H_ref: np.ndarray) -> float:
    """max |ΔH_ij| / sqrt(|H_ii H_jj|): a relative error that does not depend on the units of u."""
    d = np.sqrt(np.abs(np.diag(H_ref)))
    return float(np.max(np.abs(H - H_ref) / np.outer(d, d)))


@pytest.mark.parametrize("n", [3, 4, 6])
def test_analytic_hessian_equals_finite_difference_hessian_of_the_energy_on_random_equilibria(n):
    rng = np.random.default_rng(100 + n)
    worst = 0.0
    for _ in range(8):
        G = ref.random_equilibrium_grasp(rng, n)
        assert np.max(np.abs(ref.fd_gradient(G))) < 1e-9 * G["m"] * G["g"]  # it is an equilibrium
        worst = max(worst, relative_error(analytic_hessian(G), ref.fd_hessian(G)))
    assert worst < 1e-8


def test_hessian_is_exact_off_equilibrium_too_with_roll_pitch_yaw():
    """With R_o = R_z R_y R_x eqs. (7)–(10) are the Hessian at u = 0 even when ∇U(0) ≠ 0 (notes)."""
    rng = np.random.default_rng(7)
    for n in (3, 5):
        G = ref.random_equilibrium_grasp(rng, n)
        G["delta"] = G["delta"] + rng.normal(0, 2e-3, G["delta"].shape)  # unbalanced now
        assert np.max(np.abs(ref.fd_gradient(G))) > 1e-3
        assert relative_error(analytic_hessian(G), ref.fd_hessian(G)) < 1e-8


def test_equilibrium_residual_is_minus_the_energy_gradient():
    """∇U(0) = −[Σ f_i + m g, Σ p_ci × f_i + p_g × m g] (eqs. 4–6), checked off equilibrium."""
    rng = np.random.default_rng(8)
    G = ref.random_equilibrium_grasp(rng, 4)
    G["delta"] = G["delta"] + rng.normal(0, 2e-3, G["delta"].shape)
    forces = gs.finger_forces(G["alpha"], G["k"], G["delta"])
    res = gs.equilibrium_residual(gs.contact_points(G["r"], G["alpha"]), forces, G["p_g"], G["m"], G["g"])
    np.testing.assert_allclose(-res, ref.fd_gradient(G), rtol=1e-8, atol=1e-10 * np.max(np.abs(res)))


def test_forces_and_displacements_convert_both_ways_and_match_the_referee():
    rng = np.random.default_rng(9)
    G = ref.random_equilibrium_grasp(rng, 5)
    np.testing.assert_allclose(gs.finger_forces(G["alpha"], G["k"], G["delta"]), G["forces"], rtol=1e-12,
                               atol=1e-12 * np.max(np.abs(G["forces"])))
    np.testing.assert_allclose(gs.displacements_from_forces(G["alpha"], G["k"], G["forces"]), G["delta"],
                               rtol=1e-12, atol=1e-15)


def test_delta_z_enters_neither_the_hessian_nor_the_in_plane_balance():
    rng = np.random.default_rng(10)
    G = ref.random_equilibrium_grasp(rng, 4)
    H0 = analytic_hessian(G)
    G2 = dict(G, delta=G["delta"] + np.array([0.0, 0.0, 1e-2]))
    assert relative_error(H0, ref.fd_hessian(G2)) < 1e-8
    np.testing.assert_array_equal(analytic_hessian(G2), H0)


def test_solved_delta_z_balances_the_grasp_and_is_the_least_change():
    rng = np.random.default_rng(11)
    for n in (3, 4, 6):
        G = ref.random_equilibrium_grasp(rng, n)
        start = G["delta"].copy()
        start[:, 2] += rng.normal(0, 1e-3, n)
        dz = gs.vertical_equilibrium_delta_z(G["r"], G["alpha"], G["k"], start, G["p_g"], G["m"], G["g"])
        solved = start.copy()
        solved[:, 2] = dz
        G2 = dict(G, delta=solved)
        assert np.max(np.abs(ref.fd_gradient(G2))) < 1e-9 * G["m"] * G["g"]
        change = dz - start[:, 2]
        if n == 3:  # unique: the given δ_z are recovered
            np.testing.assert_allclose(dz, G["delta"][:, 2], rtol=1e-9, atol=1e-14)
        else:  # least norm: orthogonal to every δ_z change that keeps the balance
            W = np.stack([np.ones(n), G["r"] * np.sin(G["alpha"]), G["r"] * np.cos(G["alpha"])]) * -G["k"][:, 2]
            keep = np.linalg.svd(W)[2][3:]
            assert np.max(np.abs(keep @ change)) < 1e-9 * np.max(np.abs(change))


def test_kernels_are_batched_one_case_equals_a_batch_of_one():
    rng = np.random.default_rng(12)
    grasps = [ref.random_equilibrium_grasp(rng, 4) for _ in range(3)]
    stack = {key: np.stack([G[key] for G in grasps]) for key in ("r", "alpha", "k", "delta", "m", "r_g", "beta_g")}
    sums = gs.stiffness_sums(stack["r"], stack["alpha"], stack["k"], stack["delta"])
    M = gs.gravity_effect(stack["r_g"], stack["m"], 9.8)
    H = gs.grasp_hessian(sums, M, np.cos(stack["beta_g"]))
    assert H.shape == (3, 6, 6)
    for i, G in enumerate(grasps):
        np.testing.assert_allclose(H[i], analytic_hessian(G), rtol=1e-14, atol=0)
    tilde = gs.schur_parameters(gs.normalised_parameters(sums, M))
    assert tilde.shape == (3, 4)


def test_schur_complement_over_M_equals_the_numeric_schur_complement_of_the_hessian():
    rng = np.random.default_rng(13)
    G = ref.random_equilibrium_grasp(rng, 5)
    sums = gs.stiffness_sums(G["r"], G["alpha"], G["k"], G["delta"])
    M = gs.gravity_effect(G["r_g"], G["m"], G["g"])
    x = np.cos(G["beta_g"])
    K_pp, K_pphi, K_phiphi = gs.hessian_blocks(gs.normalised_parameters(sums, M), M, x)
    numeric = K_phiphi - K_pphi.T @ np.linalg.solve(K_pp, K_pphi)
    tilde = gs.schur_parameters(gs.normalised_parameters(sums, M))
    np.testing.assert_allclose(M * gs.schur_complement(tilde, x), numeric, rtol=1e-12,
                               atol=1e-12 * np.max(np.abs(numeric)))
    minors = gs.principal_minors(tilde, x)
    S = numeric / M
    np.testing.assert_allclose(minors, [S[0, 0], np.linalg.det(S[:2, :2]), np.linalg.det(S)], rtol=1e-9,
                               atol=1e-12)


@pytest.mark.parametrize("name", ["gravity_spring_cone.yaml", "gravity_spring_always_stable.yaml"])
def test_example_spec_hessian_and_equilibrium_match_the_referee(name):
    spec = load_spec(str(SPECS / name))
    result = analyze(spec)["gravity-spring"]
    grasp = spec.sections["gravity_spring"]
    G = {"r": grasp.r, "alpha": grasp.alpha, "k": grasp.stiffness, "delta": result["grasp/displacement"].data,
         "m": grasp.mass, "g": grasp.g, "p_g": result["grasp/cog_point"].data}
    assert relative_error(result["hessian/full"].data, ref.fd_hessian(G)) < 1e-8
    assert np.max(np.abs(ref.fd_gradient(G))) < 1e-9 * grasp.mass * grasp.g
    assert result.attrs["equilibrium"] is True
