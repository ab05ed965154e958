"""Independent referee for the gravity-spring analyzer: the potential energy U(u) of eqs. (1)–(3)
evaluated directly, its gradient and Hessian by finite differences, and random grasps in
equilibrium built from grasp forces. Imports nothing from graspcli.

Model (SI; docs/gravity-spring.md): p_ci = r_i [cos α_i, sin α_i, 0]; R_gi = R_z(α_i);
δ_i(u) = R_giᵀ((R_o(φ) − I) p_ci + p_o) + δ̄_i; p_g(u) = R_o(φ) p_g + p_o;
U(u) = ½ Σ δ_iᵀ K_i δ_i − p_g(u)ᵀ m [0, 0, −g]; u = (p_o, φ) with
R_o = R_z(yaw) R_y(pitch) R_x(roll).

U(u) − U(0) is evaluated without the O(1) constant (½ Σ δ̄ᵀKδ̄ − p_gᵀ m g) and with R_o − I
built from sin θ and −2 sin²(θ/2), so the second differences are not swamped by rounding; the
Hessian is a central second difference with Richardson extrapolation (steps h, 2h: O(h⁴)).
"""

from __future__ import annotations

import numpy as np

EZ = np.array([0.0, 0.0, 1.0])


def _rot_minus_identity(axis: int, t: np.ndarray) -> np.ndarray:
    """R_axis(t) − I for a batch of angles t (...,) → (..., 3, 3), accurate for small t."""
    s, v = np.sin(t), -2.0 * np.sin(t / 2) ** 2
    out = np.zeros(t.shape + (3, 3))
    i, j = [(1, 2), (2, 0), (0, 1)][axis]  # the plane the rotation turns
    out[..., i, i] = v
    out[..., j, j] = v
    out[..., i, j] = -s
    out[..., j, i] = s
    return out


def rpy_minus_identity(phi: np.ndarray) -> np.ndarray:
    """R_z(yaw) R_y(pitch) R_x(roll) − I from (I + Z)(I + Y)(I + X) − I, (..., 3) → (..., 3, 3)."""
    X = _rot_minus_identity(0, phi[..., 0])
    Y = _rot_minus_identity(1, phi[..., 1])
    Z = _rot_minus_identity(2, phi[..., 2])
    return X + Y + Z + Z @ Y + Z @ X + Y @ X + Z @ Y @ X


def rz(alpha: np.ndarray) -> np.ndarray:
    c, s = np.cos(alpha), np.sin(alpha)
    R = np.zeros(np.shape(alpha) + (3, 3))
    R[..., 0, 0], R[..., 0, 1], R[..., 1, 0], R[..., 1, 1], R[..., 2, 2] = c, -s, s, c, 1.0
    return R


def energy_increment(u: np.ndarray, grasp: dict) -> np.ndarray:
    """U(u) − U(0) (J) for perturbations u (..., 6) = (p_o m, roll pitch yaw rad), eqs. (1)–(3)."""
    u = np.asarray(u, float)
    p_o, phi = u[..., :3], u[..., 3:]
    D = rpy_minus_identity(phi)  # (..., 3, 3)
    r, alpha, k, delta = grasp["r"], grasp["alpha"], grasp["k"], grasp["delta"]
    p_c = np.stack([r * np.cos(alpha), r * np.sin(alpha), np.zeros_like(r)], -1)  # (n, 3)
    moved = np.einsum("...ij,nj->...ni", D, p_c) + p_o[..., None, :]  # (R_o − I) p_c + p_o
    change = np.einsum("nji,...nj->...ni", rz(alpha), moved)  # δ_i(u) − δ̄_i in the spring frame
    springs = np.sum(k * (delta * change + 0.5 * change**2), axis=(-1, -2))
    lift = (np.einsum("...ij,j->...i", D, grasp["p_g"]) + p_o) @ EZ  # height gained by the COG
    return springs + grasp["m"] * grasp["g"] * lift


def fd_gradient(grasp: dict, h: float = 1e-5, length: float = 0.05) -> np.ndarray:
    """∇U(0) (N, N·m) by central differences with Richardson extrapolation."""
    S = np.array([length] * 3 + [1.0] * 3)
    E = np.eye(6)

    def central(step):
        return (energy_increment(S * E * step, grasp) - energy_increment(-S * E * step, grasp)) / (2 * step)

    g1, g2 = central(h), central(2 * h)
    return (g1 + (g1 - g2) / 3) / S


def fd_hessian(grasp: dict, h: float = 3e-4, length: float = 0.05) -> np.ndarray:
    """∇²U(0) (6×6, N/m, N/rad, N·m/rad) by central second differences with Richardson extrapolation.

    Translations are stepped in units of ``length`` (m) so that both kinds of step are alike.
    """
    S = np.array([length] * 3 + [1.0] * 3)
    E = np.eye(6)

    def second(step):
        ei, ej = E[:, None, :] * step, E[None, :, :] * step
        f = lambda v: energy_increment(S * v, grasp)  # noqa: E731
        return (f(ei + ej) - f(ei - ej) - f(ej - ei) + f(-ei - ej)) / (4 * step * step)

    H1, H2 = second(h), second(2 * h)
    H = H1 + (H1 - H2) / 3
    H = (H + H.T) / 2
    return H / S[:, None] / S[None, :]


def cog(r_g: float, alpha_g: float, beta_g: float) -> np.ndarray:
    return r_g * np.array([np.sin(beta_g) * np.cos(alpha_g), np.sin(beta_g) * np.sin(alpha_g), np.cos(beta_g)])


def equilibrium_matrix(r: np.ndarray, alpha: np.ndarray) -> np.ndarray:
    """The 6×3n map from stacked finger forces (N) to [Σ f_i, Σ p_ci × f_i] (eqs. 5–6)."""
    n = len(r)
    A = np.zeros((6, 3 * n))
    for i in range(n):
        p = r[i] * np.array([np.cos(alpha[i]), np.sin(alpha[i]), 0.0])
        A[:3, 3 * i:3 * i + 3] = np.eye(3)
        A[3:, 3 * i:3 * i + 3] = np.array([[0, -p[2], p[1]], [p[2], 0, -p[0]], [-p[1], p[0], 0]])
    return A


def random_equilibrium_grasp(rng: np.random.Generator, n: int, *, beta_g: float | None = None,
                             mass: float | None = None, internal: float | None = None,
                             k_range=(100.0, 3000.0), r_range=(0.02, 0.1), g: float = 9.8) -> dict:
    """A random grasp of ``n`` fingers in equilibrium, built as in the notes: contacts, stiffness,
    COG and mass at random; grasp forces f_i solving eqs. (5)–(6) (least-norm particular solution
    plus a random internal force, components of std ``internal`` N, default 3 m g / n);
    δ̄_i = −K_i⁻¹ R_giᵀ f_i.
    """
    alpha = np.sort(rng.uniform(0, 2 * np.pi, n))
    r = rng.uniform(*r_range, n)
    k = rng.uniform(*k_range, (n, 3))
    m = float(np.exp(rng.uniform(np.log(0.05), np.log(20.0)))) if mass is None else mass
    r_g = float(rng.uniform(0.01, 0.15))
    a_g = float(rng.uniform(0, 2 * np.pi))
    b_g = float(rng.uniform(0, np.pi)) if beta_g is None else beta_g
    p_g = cog(r_g, a_g, b_g)
    w = m * g * np.array([0.0, 0.0, -1.0])
    A = equilibrium_matrix(r, alpha)
    rhs = -np.concatenate([w, np.cross(p_g, w)])
    f = np.linalg.lstsq(A, rhs, rcond=None)[0]
    null = np.linalg.svd(A)[2][6:]  # internal forces: A @ null.T = 0
    scale = 3 * m * g / n if internal is None else internal
    f = f + null.T @ rng.normal(0.0, scale, null.shape[0])
    forces = f.reshape(n, 3)
    assert np.allclose(A @ f, rhs, atol=1e-9 * max(1.0, m * g)), "not an equilibrium"
    delta = -np.einsum("nji,nj->ni", rz(alpha), forces) / k
    return {"r": r, "alpha": alpha, "k": k, "delta": delta, "forces": forces, "m": m, "g": g,
            "r_g": r_g, "alpha_g": a_g, "beta_g": b_g, "p_g": p_g}
