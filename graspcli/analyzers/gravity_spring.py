"""The ``gravity-spring`` analyzer: an object held in a horizontal plane by n ≥ 3 fingers, each a
3D virtual linear spring, under gravity; the stable region of the centre of gravity.

Paper: gravity-virtual-spring-stability (eqs. 1–41); reconstructed model and errata in
docs/gravity-spring.md. Conventions (SI): contact p_ci = r_i [C_i, S_i, 0] with C_i = cos α_i,
S_i = sin α_i; spring frame R_gi = R_z(α_i); δ̄_i > 0 compression, f_i = −R_gi K_i δ̄_i;
COG p_g = r_g [sin β_g cos α_g, sin β_g sin α_g, cos β_g], x := cos β_g; gravity [0, 0, −g];
perturbation u = [p_o, φ_o], φ_o = (roll, pitch, yaw), R_o = R_z(yaw) R_y(pitch) R_x(roll).
M = r_g m g (N·m) normalises the stiffness sums: a = A/M, …, s = S/M.

Kernels are pure numpy on stacks: leading batch shape ``(...)``, fingers on the last axis of
per-finger inputs (``r``, ``alpha`` ``(..., n)``; ``k``, ``delta`` ``(..., n, 3)``).
One stacked core, :func:`evaluate`, judges the grasp at P points: ``analyze`` is
``analyze_stack`` of one spec, ``analyze_stack`` takes P specs of one :func:`stack_key`, and
``sweep`` (end of the module), the vectorized hook of ``graspcli sweep``, takes the section as
the spec builder builds it once for all grid points (:func:`graspcli.spec.stack.build_stack`:
swept leaves as (P,) arrays, the builder's checks as per-point rejections) and reads its verdicts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from graspcli.analyzers import each_alone, outcomes, stack_of_one, stacked_sweep
from graspcli.analyzers import tolerance as tol
from graspcli.analyzers.eigen import definiteness_tolerance, definiteness_verdicts, sorted_eigh
from graspcli.figures import SweepFigures
from graspcli.spec.checks import Rejections
from graspcli.spec.leaves import full
from graspcli.results import Group, stiffness_units
from graspcli.verdict import Verdict, signed_margin

NAME = "gravity-spring"
SECTION = "gravity_spring"

#: Order of the stiffness sums (eq. 10) and of their normalised values a … s.
SUM_LABELS = ("A", "B", "C", "D", "E", "F", "G", "H", "P", "Q", "R", "S")
PARAM_LABELS = tuple(s.lower() for s in SUM_LABELS)
SUM_UNITS = np.array(["N·m/rad"] * 4 + ["N/rad"] * 4 + ["N/m"] * 4)
PARAM_UNITS = np.array(["1"] * 4 + ["1/m"] * 4 + ["1/m²"] * 4)
U_LABELS = ("x", "y", "z", "roll", "pitch", "yaw")
U_UNITS = np.array(["m", "m", "m", "rad", "rad", "rad"])
WRENCH_LABELS = ("F_x", "F_y", "F_z", "M_x", "M_y", "M_z")
WRENCH_UNITS = np.array(["N"] * 3 + ["N·m"] * 3)
EIGVAL_UNITS = "mixed (N/m, N/rad, N·m/rad)"


# --- geometry and forces ----------------------------------------------------------------------


def contact_points(r, alpha) -> np.ndarray:
    """p_ci = r_i [cos α_i, sin α_i, 0] in Σ_P (m); ``r`` m, ``alpha`` rad, shape (..., n) → (..., n, 3)."""
    r, alpha = np.asarray(r, float), np.asarray(alpha, float)
    return np.stack([r * np.cos(alpha), r * np.sin(alpha), np.zeros_like(r * alpha)], axis=-1)


def cog_point(r_g, alpha_g, beta_g) -> np.ndarray:
    """p_g = r_g [sin β_g cos α_g, sin β_g sin α_g, cos β_g] (m); angles in rad, shape (...) → (..., 3)."""
    r_g, alpha_g, beta_g = np.broadcast_arrays(*(np.asarray(v, float) for v in (r_g, alpha_g, beta_g)))
    sb = np.sin(beta_g)
    return r_g[..., None] * np.stack([sb * np.cos(alpha_g), sb * np.sin(alpha_g), np.cos(beta_g)], axis=-1)


def spring_rotations(alpha) -> np.ndarray:
    """R_gi = R_z(α_i): the spring frames in Σ_P; (..., n) rad → (..., n, 3, 3)."""
    alpha = np.asarray(alpha, float)
    c, s = np.cos(alpha), np.sin(alpha)
    z, o = np.zeros_like(c), np.ones_like(c)
    return np.stack([np.stack([c, -s, z], -1), np.stack([s, c, z], -1), np.stack([z, z, o], -1)], -2)


def finger_forces(alpha, k, delta) -> np.ndarray:
    """f_i = −R_gi K_i δ̄_i in Σ_P (N); ``k`` N/m and ``delta`` m of shape (..., n, 3)."""
    return -np.einsum("...ij,...j->...i", spring_rotations(alpha), np.asarray(k, float) * np.asarray(delta, float))


def displacements_from_forces(alpha, k, forces) -> np.ndarray:
    """δ̄_i = −K_i⁻¹ R_giᵀ f_i (m) from forces in Σ_P (N); inverse of :func:`finger_forces`."""
    return -np.einsum("...ji,...j->...i", spring_rotations(alpha), np.asarray(forces, float)) / np.asarray(k, float)


def equilibrium_residual(p_c, forces, p_g, m, g) -> np.ndarray:
    """Eqs. (5)–(6): [Σ f_i + m g, Σ p_ci × f_i + p_g × m g] with g = [0, 0, −g]; N and N·m, (..., 6).

    ``p_c`` (..., n, 3) m, ``forces`` (..., n, 3) N, ``p_g`` (..., 3) m, ``m`` kg, ``g`` m/s².
    """
    weight = np.asarray(m, float)[..., None] * np.asarray(g, float)[..., None] * np.array([0.0, 0.0, -1.0])
    force = forces.sum(axis=-2) + weight
    moment = np.cross(p_c, forces).sum(axis=-2) + np.cross(p_g, weight)
    return np.concatenate([force, moment], axis=-1)


def vertical_equilibrium_delta_z(r, alpha, k, delta, p_g, m, g) -> np.ndarray:
    """δ_z (m, (..., n)) closest to the given ones that balances the vertical force and the two
    tilting moments (the z-row of eq. 5 and the x, y rows of eq. 6).

    Only δ_z enters these three equations, through f_z,i = −k_z,i δ_z,i:
    Σ f_z,i = m g, Σ y_i f_z,i = m g y_g, Σ x_i f_z,i = m g x_g — the vertical forces must centre on
    the COG's projection. The correction is the least-norm one, exact for non-collinear contacts.
    """
    p_c = contact_points(r, alpha)
    kz = np.asarray(k, float)[..., 2]
    rows = np.stack([np.ones_like(p_c[..., 0]), p_c[..., 1], p_c[..., 0]], axis=-2)  # (..., 3, n)
    W = rows * -kz[..., None, :]  # f_z = −k_z δ_z
    mg = np.asarray(m, float) * np.asarray(g, float)
    target = mg[..., None] * np.stack([np.ones_like(p_g[..., 0]), p_g[..., 1], p_g[..., 0]], axis=-1)
    dz0 = np.asarray(delta, float)[..., 2]
    gap = target - np.einsum("...ij,...j->...i", W, dz0)
    y = np.linalg.solve(W @ np.swapaxes(W, -1, -2), gap[..., None])[..., 0]
    return dz0 + np.einsum("...ji,...j->...i", W, y)


# --- the Hessian (eqs. 7–10) ------------------------------------------------------------------


def stiffness_sums(r, alpha, k, delta) -> np.ndarray:
    """The capitals A … H, P … S of eq. (10) in the order of :data:`SUM_LABELS`, shape (..., 12).

    Units: A–D N·m/rad, E–H N/rad, P–S N/m, from ``r`` (m), ``alpha`` (rad), ``k`` (N/m),
    ``delta`` (m). δ_z does not enter (it only shifts the vertical force balance).
    """
    r, alpha, k, delta = (np.asarray(v, float) for v in (r, alpha, k, delta))
    C, S = np.cos(alpha), np.sin(alpha)
    kx, ky, kz = k[..., 0], k[..., 1], k[..., 2]
    dx, dy = delta[..., 0], delta[..., 1]
    vertical = kz * r - kx * dx  # the vertical spring's tilt stiffness less the radial preload's
    sums = [
        np.sum((vertical * S - ky * dy * C) * r * S, -1),  # A
        np.sum((vertical * C + ky * dy * S) * r * C, -1),  # B
        np.sum((ky * r - kx * dx) * r, -1),  # C
        np.sum((vertical * C + ky * dy * S) * r * S, -1),  # D
        np.sum(ky * r * S, -1), np.sum(ky * r * C, -1),  # E, F
        np.sum(kz * r * S, -1), np.sum(kz * r * C, -1),  # G, H
        np.sum(kz, -1),  # P
        np.sum(kx * C**2 + ky * S**2, -1),  # Q
        np.sum((kx - ky) * S * C, -1),  # R
        np.sum(kx * S**2 + ky * C**2, -1),  # S
    ]
    return np.stack(sums, axis=-1)


def gravity_effect(r_g, m, g) -> np.ndarray:
    """M = r_g m g (N·m) from r_g (m), m (kg), g (m/s²) (eq. 10)."""
    return np.asarray(r_g, float) * np.asarray(m, float) * np.asarray(g, float)


def normalised_parameters(sums, M) -> np.ndarray:
    """a … s = A/M … S/M (eq. 10): a–d 1, e–h 1/m, p–s 1/m²; shape (..., 12)."""
    return np.asarray(sums, float) / np.asarray(M, float)[..., None]


def _unpack(params):
    return tuple(np.asarray(params, float)[..., i] for i in range(12))


def hessian_blocks(params, M, x) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """K_pp (N/m), K_pφ (N/rad), K_φφ (N·m/rad) of eqs. (8)–(10), each (..., 3, 3).

    ``params`` a … s (..., 12), ``M`` N·m (...), ``x`` = cos β_g (...). The gravity term −M x
    sits on the roll and pitch diagonal of K_φφ only.
    """
    a, b, c, d, e, f, g, h, p, q, r, s = _unpack(params)
    x = np.asarray(x, float)
    a, b, c, d, e, f, g, h, p, q, r, s, x, M = np.broadcast_arrays(a, b, c, d, e, f, g, h, p, q, r, s, x,
                                                                   np.asarray(M, float))
    z = np.zeros_like(a)
    K_pp = np.stack([np.stack([q, r, z], -1), np.stack([r, s, z], -1), np.stack([z, z, p], -1)], -2)
    K_pphi = np.stack([np.stack([z, z, -e], -1), np.stack([z, z, f], -1), np.stack([g, -h, z], -1)], -2)
    K_phiphi = np.stack([np.stack([a - x, -d, z], -1), np.stack([-d, b - x, z], -1), np.stack([z, z, c], -1)], -2)
    Ms = M[..., None, None]
    return Ms * K_pp, Ms * K_pphi, Ms * K_phiphi


def hessian(K_pp, K_pphi, K_phiphi) -> np.ndarray:
    """∇²U(0) = [[K_pp, K_pφ], [K_pφᵀ, K_φφ]] (eq. 7), (..., 6, 6) over u = (p_o m, φ_o rad)."""
    top = np.concatenate([K_pp, K_pphi], axis=-1)
    bottom = np.concatenate([np.swapaxes(K_pphi, -1, -2), K_phiphi], axis=-1)
    return np.concatenate([top, bottom], axis=-2)


def grasp_hessian(sums, M, x) -> np.ndarray:
    """∇²U(0) (eq. 7) straight from the stiffness sums (eq. 10), M (N·m) and x = cos β_g."""
    return hessian(*hessian_blocks(normalised_parameters(sums, M), M, x))


# --- Schur complement and Theorem 1 (eqs. 11–30) ----------------------------------------------


def schur_terms(params) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """K̃ = [[q, r], [r, s]] (1/m²), ξ = [g, −h]ᵀ and η = [−e, f]ᵀ (1/m) of eq. (13)."""
    a, b, c, d, e, f, g, h, p, q, r, s = _unpack(params)
    K_t = np.stack([np.stack([q, r], -1), np.stack([r, s], -1)], -2)
    return K_t, np.stack([g, -h], -1), np.stack([-e, f], -1)


def coupling_term(params) -> np.ndarray:
    """ηᵀ K̃⁻¹ η (1, (...)): what the coupling K_pφ takes from the yaw stiffness c (eq. 15)."""
    K_t, _, eta = schur_terms(params)
    return np.einsum("...i,...i->...", eta, np.linalg.solve(K_t, eta[..., None])[..., 0])


def schur_parameters(params) -> np.ndarray:
    """(ã, b̃, c̃, d̃) of eq. (15), dimensionless, (..., 4).

    ã = a − g²/p, b̃ = b − h²/p, c̃ = c − ηᵀK̃⁻¹η, d̃ = d − g h/p (the paper prints d + gh/p: the same with
    h → −h; every result uses d̃² only).
    """
    a, b, c, d, e, f, g, h, p, q, r, s = _unpack(params)
    return np.stack([a - g**2 / p, b - h**2 / p, c - coupling_term(params), d - g * h / p], axis=-1)


def schur_complement(tilde, x) -> np.ndarray:
    """(K_φφ − K_pφᵀ K_pp⁻¹ K_pφ)/M = [[ã − x, −d̃, 0], [−d̃, b̃ − x, 0], [0, 0, c̃]] (eq. 14), (..., 3, 3).

    Multiply by M (N·m) for N·m/rad.
    """
    at, bt, ct, dt = (np.asarray(tilde, float)[..., i] for i in range(4))
    at, bt, ct, dt, x = np.broadcast_arrays(at, bt, ct, dt, np.asarray(x, float))
    z = np.zeros_like(at)
    return np.stack([np.stack([at - x, -dt, z], -1), np.stack([-dt, bt - x, z], -1), np.stack([z, z, ct], -1)], -2)


def principal_minors(tilde, x) -> np.ndarray:
    """f1 = ã − x, f2 = (x − ã)(x − b̃) − d̃², f3 = c̃ f2 (eqs. 16–18), dimensionless, (..., 3)."""
    at, bt, ct, dt = (np.asarray(tilde, float)[..., i] for i in range(4))
    x = np.asarray(x, float)
    f2 = (x - at) * (x - bt) - dt**2
    return np.stack(np.broadcast_arrays(at - x, f2, ct * f2), axis=-1)


def quadratic_roots(a, b, d) -> np.ndarray:
    """The roots (e, e') = (a + b ∓ √((a − b)² + 4d²))/2 of (x − a)(x − b) − d² (eqs. 23–24, 34–35), (..., 2).

    With ã, b̃, d̃: ẽ2 ≤ ẽ2'; with a, b, d: the decoupled e2 ≤ e2'. Dimensionless.
    """
    a, b, d = (np.asarray(v, float) for v in (a, b, d))
    half_sum, rad = (a + b) / 2, np.hypot((a - b) / 2, d)
    return np.stack([half_sum - rad, half_sum + rad], axis=-1)


def theorem1_stable(c_tilde, e2_tilde, x) -> np.ndarray:
    """Theorem 1 (eq. 28–29): ∇²U(0) ≻ 0 iff c̃ > 0 and x = cos β_g < ẽ2 (x ∈ [−1, 1]); bool, (...)."""
    return (np.asarray(c_tilde) > 0) & (np.asarray(x) < np.asarray(e2_tilde))


def stable_cos_interval(c_tilde, e2_tilde) -> np.ndarray:
    """The stable set of x = cos β_g (eq. 29) as [lo, hi] (..., 2): [−1, ẽ2) for −1 < ẽ2 < 1, [−1, 1]
    for ẽ2 ≥ 1, [nan, nan] when empty (c̃ ≤ 0 or ẽ2 ≤ −1). hi is excluded unless ẽ2 > 1."""
    c_tilde, e2 = np.broadcast_arrays(np.asarray(c_tilde, float), np.asarray(e2_tilde, float))
    empty = (c_tilde <= 0) | (e2 <= -1)
    lo = np.where(empty, np.nan, -1.0)
    hi = np.where(empty, np.nan, np.minimum(e2, 1.0))
    return np.stack([lo, hi], axis=-1)


def cone_half_angle(c_tilde, e2_tilde) -> np.ndarray:
    """β_g* = arccos ẽ2 (eq. 30), rad: 0 when ẽ2 ≥ 1 (always stable), nan when never stable.

    The grasp is stable for β_g > β_g*: the COG must stay outside the cone of half-angle β_g*
    about the upward vertical.
    """
    c_tilde, e2 = np.broadcast_arrays(np.asarray(c_tilde, float), np.asarray(e2_tilde, float))
    never = (c_tilde <= 0) | (e2 <= -1)
    return np.where(never, np.nan, np.arccos(np.clip(e2, -1.0, 1.0)))


def region_kind(c_tilde: float, e2_tilde: float) -> str:
    """"never" (c̃ ≤ 0 or ẽ2 ≤ −1), "always stable" (ẽ2 ≥ 1) or "cone" (Theorem 1, Remark 1)."""
    if not c_tilde > 0 or not e2_tilde > -1:
        return "never"
    return "always stable" if e2_tilde >= 1 else "cone"


def root_above_minus_one(a, b, d) -> np.ndarray:
    """The exact form of condition (31): e > −1 for the smaller root e of (x − a)(x − b) − d²
    ⇔ (a + 1)(b + 1) > d² and a + b > −2 (the printed (31) drops the second half)."""
    a, b, d = (np.asarray(v, float) for v in (a, b, d))
    return ((a + 1) * (b + 1) > d**2) & (a + b > -2)


def root_above_one(a, b, d) -> np.ndarray:
    """The exact form of condition (32): e > 1 ⇔ (a − 1)(b − 1) > d² and a + b > 2 (the printed
    (32) drops the second half); −1 < e < 1 is ``root_above_minus_one & ~root_above_one`` (up to e = 1)."""
    a, b, d = (np.asarray(v, float) for v in (a, b, d))
    return ((a - 1) * (b - 1) > d**2) & (a + b > 2)


# --- the decoupled case (eqs. 33–41) ----------------------------------------------------------


def decoupling_holds(r, alpha, k, rtol: float) -> np.ndarray:
    """Eq. (33): K_pφ = 0, i.e. e = f = g = h = 0: |(E, F)| within ``rtol`` of Σ k_y r and |(G, H)|
    within ``rtol`` of Σ k_z r (the largest they could be); inputs as :func:`stiffness_sums`, bool (...)."""
    r, alpha, k = (np.asarray(v, float) for v in (r, alpha, k))
    sums = stiffness_sums(r, alpha, k, np.zeros_like(k))
    ky_r, kz_r = np.sum(k[..., 1] * r, -1), np.sum(k[..., 2] * r, -1)
    return ((np.hypot(sums[..., 4], sums[..., 5]) <= rtol * ky_r)
            & (np.hypot(sums[..., 6], sums[..., 7]) <= rtol * kz_r))


def e_y(a, b, d, g, h) -> np.ndarray:
    """e_y = (g² b + h² a − 2 g h d)/(g² + h²) (eq. 41; printed "+2ghd" is h → −h), the root of
    ψ(x) = (g² + h²) x − (g² b + h² a − 2 g h d): the limit of ẽ2' as p → 0. nan when g = h = 0."""
    a, b, d, g, h = (np.asarray(v, float) for v in (a, b, d, g, h))
    n2 = g**2 + h**2
    return np.where(n2 > 0, (g**2 * b + h**2 * a - 2 * g * h * d) / np.where(n2 > 0, n2, 1.0), np.nan)


# --- sweeps -------------------------------------------------------------------------------------


def min_eigenvalue_over_x(sums, M, x) -> np.ndarray:
    """The smallest eigenvalue of ∇²U(0) (eq. 7) at each x = cos β_g; ``x`` (..., k) → (..., k), mixed units."""
    sums = np.asarray(sums, float)
    H = grasp_hessian(sums[..., None, :], np.asarray(M, float)[..., None], x)
    return np.linalg.eigvalsh(H)[..., 0]


def sign_change(beta, values) -> float:
    """β (rad) where ``values`` (1-D, over increasing ``beta``) first changes sign, by linear
    interpolation; nan when it keeps one sign."""
    v = np.asarray(values, float)
    sign = np.sign(v)
    idx = np.nonzero(sign[:-1] * sign[1:] <= 0)[0]
    idx = [i for i in idx if not (sign[i] == 0 and sign[i + 1] == 0)]
    if not idx:
        return math.nan
    i = idx[0]
    if v[i] == v[i + 1]:
        return float(beta[i])
    return float(beta[i] + (beta[i + 1] - beta[i]) * v[i] / (v[i] - v[i + 1]))


def scaled_definiteness(H: np.ndarray, rtol: float) -> tuple[np.ndarray, np.ndarray]:
    """Definiteness verdict and tolerance of each 6×6 Hessian (..., 6, 6) over (m, rad), decided
    on D H D with D = diag(s_p^(−1/2) I₃, s_φ^(−1/2) I₃): s_p = tr K_pp / 3 (N/m), s_φ = max |K_φφ
    entry| (N·m/rad).

    The congruence keeps the signs of the eigenvalues (Sylvester's law of inertia) and makes the
    tolerance rtol·max|λ| independent of the length unit; block scales rather than per-entry
    diagonals, because a diagonal entry of K_φφ may itself be zero up to round-off.
    """
    tiny = np.finfo(float).tiny
    s_p = np.maximum(np.trace(H[..., :3, :3], axis1=-2, axis2=-1) / 3, tiny)
    s_phi = np.maximum(np.max(np.abs(H[..., 3:, 3:]), axis=(-2, -1)), tiny)
    D = np.concatenate([np.repeat(s_p[..., None] ** -0.5, 3, -1), np.repeat(s_phi[..., None] ** -0.5, 3, -1)], -1)
    lam = np.linalg.eigvalsh(D[..., :, None] * H * D[..., None, :])
    return definiteness_verdicts(lam, rtol), definiteness_tolerance(lam, rtol)


# --- the analyzer -------------------------------------------------------------------------------
#
# One stacked core (:func:`evaluate`, below with the sweep's helpers) judges the grasp at P points:
# P specs of one structure (analyze_stack; analyze is its stack of one) or P points of a sweep
# (the ``sweep`` hook). analyze_stack turns its arrays into one result tree per spec; the figures
# only a tree shows (the β_g sweep, the Schur terms, the decoupled roots) are stacked too.


def stack_key(spec) -> tuple:
    """Specs with equal keys stack: the finger count fixes the arrays' shapes, solve_delta_z the
    result tree's layout."""
    grasp = spec.sections[SECTION]
    return len(grasp.fingers), bool(grasp.solve_delta_z)


def analyze(spec, options: dict) -> Group:
    """Analyze ``spec.sections["gravity_spring"]``; returns the ``/gravity-spring`` group
    (:func:`analyze_stack` of one spec; raises its SpecError or NumericalError)."""
    return stack_of_one(analyze_stack, spec, options)


def analyze_stack(specs, options: dict) -> list:
    """The ``/gravity-spring`` group of each spec of one :func:`stack_key` and one set of
    options, or the exception analyze raises for it: SpecError (no equilibrium, eqs. 5–6, with
    its field path) or NumericalError (non-finite Hessian, Theorem 1 against the eigenvalues)."""
    from graspcli.spec.gravity_spring import DEFAULT_OPTIONS

    opts = {**DEFAULT_OPTIONS, **options}
    grasps = [spec.sections[SECTION] for spec in specs]
    sg = stacked_grasp(grasps)
    try:
        ev = evaluate(sg, grasps[0].solve_delta_z, opts)
        ok = np.flatnonzero(ev.decided)
        figures = _tree_figures(sg.take(ok), ev.take(ok), grasps[0].solve_delta_z, opts)
    except np.linalg.LinAlgError:  # a singular system in the stack: each spec's own outcome
        if len(specs) == 1:
            raise
        return each_alone(analyze, specs, options)
    row = {int(i): j for j, i in enumerate(ok)}
    return outcomes(specs, ev.verdict, ev.error, ev.error_path, NAME,
                    lambda i: _tree(grasps[i], i, row[i], ev, figures, opts))



MARGIN_NAME = "smallest eigenvalue of ∇²U(0) where stable, else clipped to ≤ 0"


def _tree_figures(sg: SweptGrasp, ev: Evaluation, solve: bool, opts: dict) -> dict:
    """The figures of the result trees of Q decided grasps, stacked: the equilibrium tolerances,
    the sign-fixed eigenpairs, the Schur terms, the decoupled case and the β_g sweep of :func:`_sweep` (arrays (Q, ...))."""
    rtol = float(opts["eigen_rtol"])
    params, tilde, x, M = ev.params, ev.tilde, ev.x, ev.M
    at, bt, ct, dt = (tilde[:, j] for j in range(4))
    e2 = ev.e2[:, 0]
    lam, V = sorted_eigh(ev.H)
    K_t, xi, eta = schur_terms(params)
    a, b, d, gp, hp = (params[:, j] for j in (0, 1, 3, 6, 7))
    n = int(opts["sweep_points"])
    beta = np.linspace(0.0, math.pi, n)
    bx = np.cos(beta)
    Q = len(M)
    sweep_hessian = grasp_hessian(ev.sums[:, None, :], np.broadcast_to(M[:, None], (Q, n)), bx)
    coarse_beta = np.radians(np.arange(0.0, 181.0, 20.0))
    coarse_x = np.cos(coarse_beta)
    f_tol, m_tol = equilibrium_tolerances(ev.forces, sg.r, sg.cog_r, sg.mass, sg.g, float(opts["equilibrium_rtol"]))
    out = {
        "f_tol": f_tol, "m_tol": m_tol, "lam": lam, "V": V, "K_t": K_t, "xi": xi, "eta": eta,
        "minors": principal_minors(tilde, x), "complement": M[:, None, None] * schur_complement(tilde, x),
        "above_minus_1": root_above_minus_one(at, bt, dt), "above_1": root_above_one(at, bt, dt),
        "decoupled_roots": quadratic_roots(a, b, d), "e_y": e_y(a, b, d, gp, hp),
        "holds": decoupling_holds(sg.r, sg.alpha, sg.k, rtol),
        "beta_star": cone_half_angle(ct, e2), "cos_interval": stable_cos_interval(ct, e2),
        "beta": beta, "x": bx, "lam_min": min_eigenvalue_over_x(ev.sums, M, bx),
        "theorem": theorem1_verdicts(params[:, None, :], tilde[:, None, :], bx, rtol),
        "hessian": scaled_definiteness_verdicts(sweep_hessian, rtol),
        "coarse_beta": coarse_beta, "coarse_x": coarse_x,
        "coarse_lam_min": min_eigenvalue_over_x(ev.sums, M, coarse_x),
        "coarse_stable": theorem1_stable(ct[:, None], e2[:, None], coarse_x),
    }
    if solve:  # δ_z re-solved for equilibrium at each β_g of the sweep
        p_g = cog_point(sg.cog_r[:, None], sg.cog_alpha[:, None], beta)
        d = np.broadcast_to(ev.delta[:, None], (Q, n) + ev.delta.shape[1:])
        out["delta_z"] = vertical_equilibrium_delta_z(sg.r[:, None], sg.alpha[:, None], sg.k[:, None], d, p_g,
                                                      sg.mass[:, None], sg.g[:, None])
    return out


def _tree(grasp, i: int, j: int, ev: Evaluation, fig: dict, opts: dict) -> Group:
    """The ``/gravity-spring`` group of the grasp at point ``i`` of ``ev`` (row ``j`` of the
    tree figures ``fig``)."""
    rtol = float(opts["eigen_rtol"])
    names = tuple(f.name for f in grasp.fingers)
    r, alpha, k = grasp.r, grasp.alpha, grasp.stiffness
    delta, forces, residual = ev.delta[i], ev.forces[i], ev.residual[i]
    m, g = grasp.mass, grasp.g
    r_g, a_g, b_g = grasp.cog_r, grasp.cog_alpha, grasp.cog_beta
    x = float(ev.x[i])
    balanced = bool(ev.balanced[i])
    f_tol, m_tol = float(fig["f_tol"][j]), float(fig["m_tol"][j])
    sums, params, tilde, M = ev.sums[i], ev.params[i], ev.tilde[i], float(ev.M[i])
    K_pp, K_pphi, K_phiphi, H = ev.K_pp[i], ev.K_pphi[i], ev.K_phiphi[i], ev.H[i]
    at, bt, ct, dt = (float(v) for v in tilde)
    e2, e2p = (float(v) for v in ev.e2[i])
    verdict = str(ev.theorem[i])
    reason = _theorem1_reason(verdict, ct, x, e2)
    hverdict, eig_tol = str(ev.hverdict[i]), float(ev.eig_tol[i])
    region = region_kind(ct, e2)
    beta_star = float(fig["beta_star"][j])
    if not balanced:  # allow_unbalanced: u = 0 is no equilibrium, so no stable grasp either
        reason = f"not an equilibrium; Theorem 1 on ∇²U(0) alone says {verdict}: " + reason
        verdict = "not an equilibrium"

    root = Group(description="virtual-spring fingers under gravity: stability and the stable COG region")
    root.attrs.update(
        hessian_verdict=hverdict,
        region=region, stable_cone=_cone_text(region, ct, e2, beta_star, r_g),
        stable_set=_set_text(region, e2), stable_set_empty=region == "never", beta_g_star=beta_star,
        beta_g_star_deg=math.degrees(beta_star),
        cog_beta_g_deg=math.degrees(b_g), equilibrium=balanced, delta_z_solved=grasp.solve_delta_z,
        n_fingers=len(names), g=g, g_source=grasp.g_source, scaled_eigen_tolerance=eig_tol,
        units_displacement="u = (x, y, z m; roll, pitch, yaw rad), R_o = R_z(yaw) R_y(pitch) R_x(roll)",
    )

    gg = root.group("grasp", "the grasp as analyzed (SI); fingers in spec order")
    gg.add("contacts", ev.p_c[i], "m", "p_ci = r_i [cos α_i, sin α_i, 0] in Σ_P", labels=(names, ("x", "y", "z")))
    gg.add("contact_polar", np.stack([r, alpha], -1), np.array([["m", "rad"]] * len(names)), "(r_i, α_i)",
           labels=(names, ("r", "alpha")))
    gg.add("stiffness", k, "N/m", "(k_x, k_y, k_z): radial, tangential, vertical", labels=(names, ("k_x", "k_y", "k_z")))
    gg.add("displacement", delta, "m", "δ̄_i in the spring frame, > 0 compression"
           + (" (δ_z solved for equilibrium)" if grasp.solve_delta_z else ""), labels=(names, ("δ_x", "δ_y", "δ_z")))
    gg.add("forces", forces, "N", "f_i = −R_gi K_i δ̄_i, on the object, in Σ_P", labels=(names, ("f_x", "f_y", "f_z")))
    gg.add("cog", np.array([r_g, a_g, b_g]), np.array(["m", "rad", "rad"]), "(r_g, α_g, β_g); β_g from the upward "
           "vertical", labels=(("r_g", "alpha_g", "beta_g"),))
    gg.add("cog_point", ev.p_g[i], "m", "p_g in Σ_P", labels=(("x", "y", "z"),))
    gg.attrs.update(mass=m, g=g)

    eq = root.group("equilibrium", "eqs. (5)–(6) at u = 0")
    eq.add("residual", residual, WRENCH_UNITS, "[Σ f_i + m g, Σ p_ci × f_i + p_g × m g]; zero in equilibrium",
           labels=(WRENCH_LABELS,))
    eq.attrs.update(balanced=balanced, force_tolerance=f_tol, moment_tolerance=m_tol,
                    delta_z_solved=grasp.solve_delta_z)
    if grasp.solve_delta_z:
        dz_given = grasp.displacement[:, 2]
        eq.add("delta_z_given", dz_given, "m", "δ_z before solving (0 where the spec gave 2 components)",
               labels=(names,))
        eq.add("delta_z_correction", delta[:, 2] - dz_given, "m", "least-norm change of δ_z for equilibrium",
               labels=(names,))

    hg = root.group("hessian", "∇²U(0) over u = (p_o, φ_o) (eqs. 7–10)")
    h_units = stiffness_units(U_UNITS, U_UNITS)
    hg.add("full", H, h_units, "∇²U(0) = [[K_pp, K_pφ], [K_pφᵀ, K_φφ]] (eq. 7)", labels=(U_LABELS, U_LABELS))
    hg.add("K_pp", K_pp, "N/m", "Σ R_gi K_i R_giᵀ = M [[q, r, 0], [r, s, 0], [0, 0, p]] (eq. 9)",
           labels=(U_LABELS[:3], U_LABELS[:3]))
    hg.add("K_pphi", K_pphi, "N/rad", "M [[0, 0, −e], [0, 0, f], [g, −h, 0]] (eq. 9)", labels=(U_LABELS[:3], U_LABELS[3:]))
    hg.add("K_phiphi", K_phiphi, "N·m/rad", "M [[a − x, −d, 0], [−d, b − x, 0], [0, 0, c]], x = cos β_g (eq. 8)",
           labels=(U_LABELS[3:], U_LABELS[3:]))
    lam, V = fig["lam"][j], fig["V"][j]
    hg.add("eigenvalues", lam, EIGVAL_UNITS, "descending", labels=(tuple(f"λ{i + 1}" for i in range(6)),))
    hg.add("eigenvectors", V, "1 (unit vectors over x, y, z m; roll, pitch, yaw rad)",
           "column k belongs to eigenvalue k", labels=(U_LABELS, tuple(f"λ{i + 1}" for i in range(6))))
    hg.attrs.update(verdict=hverdict, min_eigenvalue=float(lam[-1]), scaled_eigen_tolerance=eig_tol)

    par = root.group("parameters", "stiffness sums and normalised parameters (eq. 10)")
    par.add("M", np.array(M), "N·m", "gravity effect M = r_g m g")
    par.add("sums", sums, SUM_UNITS, "A … H, P … S", labels=(SUM_LABELS,))
    par.add("normalised", params, PARAM_UNITS, "a … s = A/M … S/M", labels=(PARAM_LABELS,))

    sg = root.group("schur", "Schur complement K_φφ − K_pφᵀ K_pp⁻¹ K_pφ and Theorem 1 (eqs. 11–29)")
    sg.add("K_tilde", fig["K_t"][j], "1/m²", "K̃ = [[q, r], [r, s]] (eq. 13)", labels=(("x", "y"), ("x", "y")))
    sg.add("xi", fig["xi"][j], "1/m", "ξ = [g, −h]ᵀ (eq. 13)")
    sg.add("eta", fig["eta"][j], "1/m", "η = [−e, f]ᵀ (eq. 13)")
    sg.add("tilde", tilde, "1", "ã = a − g²/p, b̃ = b − h²/p, c̃ = c − ηᵀK̃⁻¹η, d̃ = d − gh/p (eq. 15)",
           labels=(("ã", "b̃", "c̃", "d̃"),))
    sg.add("complement", fig["complement"][j], "N·m/rad",
           "M [[ã − x, −d̃, 0], [−d̃, b̃ − x, 0], [0, 0, c̃]] at the given COG (eq. 14)",
           labels=(U_LABELS[3:], U_LABELS[3:]))
    sg.add("minors", fig["minors"][j], "1", "f1 = ã − x, f2 = (x − ã)(x − b̃) − d̃², f3 = c̃ f2 at x = cos β_g "
           "(eqs. 16–18)", labels=(("f1", "f2", "f3"),))
    sg.add("roots", np.array([e2, e2p]), "1", "ẽ2 ≤ ẽ2': the roots of f2 (eqs. 23–24)", labels=(("ẽ2", "ẽ2'"),))
    sg.attrs.update(c_tilde=ct, e2_tilde=e2, e2_tilde_prime=e2p,
                    e2_above_minus_1=bool(fig["above_minus_1"][j]), e2_above_1=bool(fig["above_1"][j]))

    dg = root.group("decoupling", "the decoupled counterparts (eqs. 33–41)")
    holds = bool(fig["holds"][j])
    dg.add("roots", fig["decoupled_roots"][j], "1", "e2 ≤ e2': the roots with a, b, d (eqs. 34–35); = ẽ2, ẽ2' "
           "when the decoupling condition holds", labels=(("e2", "e2'"),))
    ey = float(fig["e_y"][j])
    vertical_coupling = math.hypot(float(sums[6]), float(sums[7])) > rtol * float(np.sum(k[:, 2] * r))
    if vertical_coupling and math.isfinite(ey):  # g = h = 0 within round-off leaves e_y undefined
        dg.add("e_y", np.array(ey), "1", "(g²b + h²a − 2ghd)/(g² + h²) (eq. 41): e2 ≤ e_y ≤ e2'")
    dg.attrs.update(holds=holds, condition="e = f = g = h = 0 (eq. 33): K_pφ = 0, then c̃ = c")
    root.attrs["decoupled"] = holds

    rg = root.group("region", "the stable set of cos β_g and the stable COG region (eqs. 29–30)")
    rg.add("stable_cos_interval", fig["cos_interval"][j], "1",
           "[lo, hi] of cos β_g; hi excluded unless ẽ2 > 1; nan when empty", labels=(("lo", "hi"),))
    rg.add("stable_beta_interval", np.array([beta_star, math.pi]) if math.isfinite(beta_star)
           else np.array([math.nan, math.nan]), "rad", "β_g ∈ (β_g*, π] (closed at 0 when always stable); nan when "
           "empty", labels=(("lo", "hi"),))
    rg.attrs.update(region=region, stable_set_empty=region == "never", beta_g_star=beta_star,
                    beta_g_star_deg=math.degrees(beta_star))

    _sweep(root, grasp, j, fig)

    root.attrs.update(
        summary="schur/tilde, schur/roots, hessian/eigenvalues, equilibrium/residual, sweep/coarse",
        summary_attrs="stable_cone, stable_set, stable_set_empty, region, cog_beta_g_deg, hessian_verdict, "
                      "equilibrium, decoupled, sweep_boundary_deg",
    )
    lam_min = float(np.min(lam))
    Verdict(verdict=verdict, stable=verdict == "stable", margin=float(signed_margin(lam_min, verdict == "stable")),
            margin_name=MARGIN_NAME, margin_units=EIGVAL_UNITS, reason=f"{verdict}: {reason}").write(root)
    return root


def _theorem1_verdict(params, tilde, e2: float, x: float, rtol: float) -> tuple[str, str]:
    """Theorem 1 at the given COG (:func:`theorem1_verdicts` of one grasp) and its reason."""
    verdict = str(theorem1_verdicts(params, tilde, x, rtol, e2))
    return verdict, _theorem1_reason(verdict, float(tilde[2]), x, e2)


def _theorem1_reason(verdict: str, ct: float, x: float, e2: float) -> str:
    cond = f"c̃ = {ct:.6g}, cos β_g = {x:.6g}, ẽ2 = {e2:.6g} (Theorem 1: stable iff c̃ > 0 and cos β_g < ẽ2)"
    return cond + ("; a margin is zero within eigen_rtol" if verdict == "marginal" else "")


def _cone_text(region: str, ct: float, e2: float, beta_star: float, r_g: float) -> str:
    if region == "never":
        why = f"c̃ = {ct:.4g} ≤ 0" if not ct > 0 else f"ẽ2 = {e2:.4g} ≤ −1"
        return f"never stable, wherever the COG is on the sphere r_g = {r_g:.4g} m ({why})"
    if region == "always stable":
        return f"always stable: every COG position on the sphere r_g = {r_g:.4g} m (ẽ2 = {e2:.4g} ≥ 1)"
    deg = math.degrees(beta_star)
    return (f"stable for β_g > {deg:.1f}° from the upward vertical: the COG must stay outside the {deg:.1f}° "
            f"cone about +z, i.e. within {180 - deg:.1f}° of straight down (r_g = {r_g:.4g} m)")


def _set_text(region: str, e2: float) -> str:
    if region == "never":
        return "empty"
    if region == "always stable":
        return "cos β_g ∈ [−1, 1]" if e2 > 1 else "cos β_g ∈ [−1, 1)"
    return f"cos β_g ∈ [−1, {e2:.6g})"


def _sweep(root: Group, grasp, j: int, fig: dict) -> None:
    """``sweep``: the smallest Hessian eigenvalue over β_g ∈ [0, π] (α_g, r_g as given), row ``j``
    of the tree figures.

    Theorem 1 and the eigenvalues are each judged with the verdict's own marginal band
    (eigen_rtol), and ``agree`` means no β_g where one says stable and the other unstable: a
    β_g* that falls on a grid point is marginal for both, not a disagreement.
    """
    beta, x = fig["beta"], fig["x"]
    n = len(beta)
    lam_min, theorem, hess = fig["lam_min"][j], fig["theorem"][j], fig["hessian"][j]
    by_theorem, by_eigen = theorem == "stable", hess == "stable"
    contradict = ((theorem == "stable") & (hess == "unstable")) | ((theorem == "unstable") & (hess == "stable"))
    sw = root.group("sweep", "smallest eigenvalue of ∇²U(0) over β_g ∈ [0, π] at the given r_g, α_g")
    sw.add("beta_g", beta, "rad", "polar angle of the COG from the upward vertical")
    sw.add("cos_beta_g", x, "1", "x = cos β_g")
    sw.add("min_eigenvalue", lam_min, EIGVAL_UNITS, "smallest eigenvalue of the 6×6 Hessian (eq. 7)")
    sw.add("stable_theorem1", by_theorem, "1", "c̃ > 0 and cos β_g < ẽ2, beyond the eigen_rtol margins")
    sw.add("stable_hessian", by_eigen, "1", "scaled Hessian positive definite beyond eigen_rtol")
    if grasp.solve_delta_z:
        sw.add("delta_z", fig["delta_z"][j], "m", "δ_z re-solved for equilibrium at each β_g (one row per β_g); the "
               "Hessian does not depend on δ_z", labels=(None, tuple(f.name for f in grasp.fingers)))
    coarse_beta = fig["coarse_beta"]
    coarse = np.stack([coarse_beta, fig["coarse_x"], fig["coarse_lam_min"][j],
                       fig["coarse_stable"][j].astype(float)], axis=-1)
    # units "bool": the column is a flag stored as 1.0/0.0 in a float table; the report says true/false
    sw.add("coarse", coarse, np.array([["rad", "1", "mixed", "bool"]] * len(coarse_beta)),
           "every 20°: β_g, cos β_g, smallest eigenvalue, stable by Theorem 1 (bool: 1 true, 0 false)",
           labels=(tuple(f"{d:.0f}°" for d in np.degrees(coarse_beta)), ("beta_g", "cos_beta_g", "min_eig", "stable")))
    boundary = sign_change(beta, lam_min)
    sw.attrs.update(points=n, boundary_beta_g=boundary, boundary_beta_g_deg=math.degrees(boundary),
                    agree=not bool(np.any(contradict)),
                    marginal_points=int(np.sum((theorem == "marginal") | (hess != "stable") & (hess != "unstable"))),
                    equilibrium_at_each_point=bool(grasp.solve_delta_z))
    root.attrs["sweep_boundary_deg"] = math.degrees(boundary)


# --- the stacked grasp, and the sweep hook's inputs (``graspcli sweep``) -------------------------
#
# The hook stacks the sweep's P points along the kernels' leading batch axis (the section built
# once with the swept leaves as arrays: the builder's checks as masks, "invalid") and hands the
# valid ones to evaluate, analyze's core: the same equilibrium test (with solve_delta_z, δ_z
# re-solved at each point's COG, mass, stiffnesses and contacts), the same Theorem 1 and
# eigenvalue verdicts, the same breakdowns ("failed") as graspcli.sweep's point-by-point path.
#: How the equilibrium rejection begins (:func:`equilibrium_check` gives the residual after it).
NOT_BALANCED = f"{SECTION}.fingers: the grasp is not in equilibrium (eqs. 5–6)"
NOT_FINITE = "the Hessian or the Schur complement is not finite"


def ill_conditioned(theorem: str, hessian: str) -> str:
    """Why a point whose Theorem 1 and eigenvalue verdicts contradict each other failed."""
    return (f"Theorem 1 says {theorem} but the eigenvalues of the Hessian say {hessian}: the Hessian is too "
            "ill-conditioned to decide")


@dataclass
class SweptGrasp:
    """The grasp at each of P points (P specs of one structure, or P sweep points) as the
    section builder builds it (SI).

    ``message`` says why the builder would reject a point ("" where it would not). δ_z is as
    given (0 for a 2-item state), not yet solved.
    """

    r: np.ndarray  # (P, n) m
    alpha: np.ndarray  # (P, n) rad
    k: np.ndarray  # (P, n, 3) N/m
    delta: np.ndarray  # (P, n, 3) m, > 0 compression
    mass: np.ndarray  # (P,) kg
    cog_r: np.ndarray  # (P,) m
    cog_alpha: np.ndarray  # (P,) rad
    cog_beta: np.ndarray  # (P,) rad, clamped to [0, π] as the builder does
    g: np.ndarray  # (P,) m/s²
    message: np.ndarray  # (P,) str

    @property
    def valid(self) -> np.ndarray:
        return self.message == ""

    def take(self, idx) -> "SweptGrasp":
        """The points ``idx`` only."""
        return SweptGrasp(**{name: v[idx] for name, v in vars(self).items()})


def stacked_grasp(grasps, size: int | None = None, message=None) -> SweptGrasp:
    """Built models (:class:`GravitySpringGrasp`) as one stack: P specs of one :func:`stack_key`
    (``size`` None, one point each), or one model built for a sweep's ``size`` points (its swept
    leaves carry that leading axis, :mod:`graspcli.spec.stack`). ``message``: each point's
    rejection by the builder ("" where accepted; default every point accepted)."""
    n = 1 if size is None else size

    def column(attr: str, shape: tuple = ()) -> np.ndarray:
        return np.concatenate([full(getattr(g, attr), n, shape) for g in grasps])

    def fingers(attr: str, shape: tuple = ()) -> np.ndarray:
        return np.concatenate([np.stack([full(getattr(f, attr), n, shape) for f in g.fingers], axis=1)
                               for g in grasps])

    p = n * len(grasps)
    return SweptGrasp(r=fingers("r"), alpha=fingers("alpha"), k=fingers("stiffness", (3,)),
                      delta=fingers("displacement", (3,)), mass=column("mass"), cog_r=column("cog_r"),
                      cog_alpha=column("cog_alpha"), cog_beta=column("cog_beta"), g=column("g"),
                      message=np.full(p, "", dtype=object) if message is None else np.asarray(message, dtype=object))


def equilibrium_tolerances(forces, r, cog_r, mass, g, rtol: float) -> tuple[np.ndarray, np.ndarray]:
    """The tolerances of eqs. (5)–(6): max(rtol F_s, FLOOR) N and max(rtol F_s L, FLOOR) N·m with
    F_s = max(m g, max |f_i|) (N) and L = max(max r_i, r_g) (m); ``forces`` (..., n, 3) N,
    ``r`` (..., n) m, ``cog_r``, ``mass`` (...) m, kg, ``g`` m/s²."""
    f_scale = np.maximum(np.asarray(mass, float) * g, np.max(tol.norm(forces), axis=-1))
    reach = np.maximum(np.max(r, axis=-1), cog_r)
    return np.maximum(rtol * f_scale, tol.FLOOR), np.maximum(rtol * f_scale * reach, tol.FLOOR)


def balanced_states(forces, residual, r, cog_r, mass, g, rtol: float) -> np.ndarray:
    """Is each state in equilibrium within tolerance: ‖Σf + mg‖ and ‖moment‖ (``residual``
    (..., 6) N and N·m) within :func:`equilibrium_tolerances`; bool (...)."""
    f_tol, m_tol = equilibrium_tolerances(forces, r, cog_r, mass, g, rtol)
    return (tol.norm(residual[..., :3]) <= f_tol) & (tol.norm(residual[..., 3:]) <= m_tol)


def equilibrium_check(rej: Rejections, path: str, forces, residual, r, cog_r, mass, g, rtol: float,
                      solve_delta_z: bool) -> Rejections:
    """The state must be in equilibrium (:func:`balanced_states`, on the stack of ``rej``'s
    points, arrays (P, ...)): the message gives the residual force and moment, the tolerances
    and what would balance it."""
    balanced = balanced_states(forces, residual, r, cog_r, mass, g, rtol)
    f_tol, m_tol = (np.broadcast_to(v, balanced.shape) for v in equilibrium_tolerances(forces, r, cog_r, mass, g, rtol))

    def message(i: int) -> str:
        F, Mo = residual[i, :3], residual[i, 3:]
        in_plane = math.hypot(F[0], F[1]) > f_tol[i] or abs(Mo[2]) > m_tol[i]
        if solve_delta_z or in_plane:
            hint = ("δ_z cannot balance F_x, F_y, M_z: adjust the in-plane displacements or forces"
                    if in_plane else "adjust the displacements or forces")
        else:
            hint = "set gravity_spring.solve_delta_z: true to solve δ_z for equilibrium at the given COG"
        return (f"the grasp is not in equilibrium (eqs. 5–6): Σf + mg = ({F[0]:.4g}, {F[1]:.4g}, {F[2]:.4g}) N, "
                f"moment ({Mo[0]:.4g}, {Mo[1]:.4g}, {Mo[2]:.4g}) N·m (tolerance {f_tol[i]:.3g} N, {m_tol[i]:.3g} "
                f"N·m); {hint}, or set analyses.{NAME}.allow_unbalanced: true")

    rej.check(balanced, path, message)
    return rej


def theorem1_verdicts(params, tilde, x, rtol: float, e2=None) -> np.ndarray:
    """Theorem 1 (eqs. 28–29) with margins, batched: "stable" (c̃ > rtol·c_scale and ẽ2 − x >
    rtol·x_scale), "unstable" (either below minus its tolerance) or "marginal"; (...) str.

    c_scale = max(|c|, |ηᵀK̃⁻¹η|), x_scale = max(1, |ã|, |b̃|, |d̃|), as the per-point verdict;
    ``params`` a … s (..., 12), ``tilde`` (ã, b̃, c̃, d̃) (..., 4), ``x`` = cos β_g (...), all 1; ``e2``
    (ẽ2, (...)) when already computed.
    """
    params, tilde = np.asarray(params, float), np.asarray(tilde, float)
    if e2 is None:
        e2 = quadratic_roots(tilde[..., 0], tilde[..., 1], tilde[..., 3])[..., 0]
    c_scale = np.maximum(np.maximum(np.abs(params[..., 2]), np.abs(coupling_term(params))), np.finfo(float).tiny)
    x_scale = np.maximum(1.0, np.max(np.abs(tilde[..., [0, 1, 3]]), axis=-1))
    mc, mx = tilde[..., 2], e2 - np.asarray(x, float)
    stable = (mc > rtol * c_scale) & (mx > rtol * x_scale)
    unstable = (mc < -rtol * c_scale) | (mx < -rtol * x_scale)
    return np.where(stable, "stable", np.where(unstable, "unstable", "marginal"))


def scaled_definiteness_verdicts(H, rtol: float) -> np.ndarray:
    """The verdicts of :func:`scaled_definiteness` alone, (...) str."""
    return scaled_definiteness(H, rtol)[0]


def swept_delta(sg: SweptGrasp, solve: bool) -> np.ndarray:
    """δ̄ at every point (P, n, 3) m, δ_z re-solved for equilibrium at each point's COG when ``solve``."""
    if not solve:
        return sg.delta
    delta = sg.delta.copy()
    p_g = cog_point(sg.cog_r, sg.cog_alpha, sg.cog_beta)
    delta[..., 2] = vertical_equilibrium_delta_z(sg.r, sg.alpha, sg.k, sg.delta, p_g, sg.mass, sg.g)
    return delta


@dataclass
class Evaluation:
    """What :func:`evaluate` finds at P points, arrays (P, ...) in SI units (as analyze reports them).

    ``verdict``: Theorem 1's ("stable", "unstable", "marginal"), "not an equilibrium" (allowed
    unbalanced), "invalid" (the equilibrium check: analyze's SpecError at ``error_path``) or
    "failed" (analyze's NumericalError); ``error`` says why ("" where decided). ``theorem``,
    ``hverdict``, ``eig_tol`` and ``lam`` are set where decided ("" and nan elsewhere).
    """

    verdict: np.ndarray  # (P,) str
    error_path: np.ndarray  # (P,) object
    error: np.ndarray  # (P,) object
    delta: np.ndarray  # (P, n, 3) m, δ_z solved where asked
    p_c: np.ndarray  # (P, n, 3) m
    p_g: np.ndarray  # (P, 3) m
    forces: np.ndarray  # (P, n, 3) N
    residual: np.ndarray  # (P, 6) N, N·m (eqs. 5–6)
    balanced: np.ndarray  # (P,) bool
    M: np.ndarray  # (P,) N·m, r_g m g
    sums: np.ndarray  # (P, 12) A … S (eq. 10)
    params: np.ndarray  # (P, 12) a … s
    x: np.ndarray  # (P,) cos β_g
    K_pp: np.ndarray  # (P, 3, 3) N/m
    K_pphi: np.ndarray  # (P, 3, 3) N/rad
    K_phiphi: np.ndarray  # (P, 3, 3) N·m/rad
    H: np.ndarray  # (P, 6, 6) ∇²U(0)
    tilde: np.ndarray  # (P, 4) ã, b̃, c̃, d̃
    e2: np.ndarray  # (P, 2) ẽ2 ≤ ẽ2'
    theorem: np.ndarray  # (P,) str, Theorem 1 at the given COG
    hverdict: np.ndarray  # (P,) str, the scaled Hessian's definiteness
    eig_tol: np.ndarray  # (P,) its tolerance
    lam: np.ndarray  # (P, 6) descending eigenvalues of H, mixed units

    @property
    def decided(self) -> np.ndarray:
        """(P,) bool: the points analyze gives a tree for."""
        return (self.verdict != "invalid") & (self.verdict != "failed")

    def messages(self) -> np.ndarray:
        """(P,) why each point is invalid or failed, as a sweep records analyze's errors ("" elsewhere)."""
        out = np.full(len(self.verdict), "", dtype=object)
        for i in np.flatnonzero(~self.decided):
            out[i] = (f"{self.error_path[i]}: {self.error[i]}" if self.verdict[i] == "invalid"
                      else f"{NAME}: {self.error[i]}")
        return out

    def take(self, idx) -> "Evaluation":
        """The points ``idx`` only."""
        return Evaluation(**{name: v[idx] for name, v in vars(self).items()})


def evaluate(sg: SweptGrasp, solve: bool, opts: dict) -> Evaluation:
    """The analyzer on the grasp at P points (P specs, or P points of a sweep), in analyze's
    order: δ_z solved (when ``solve``), the equilibrium check of eqs. (5)–(6) (unless
    allow_unbalanced), ∇²U(0) (eqs. 7–10) and the Schur parameters (eq. 15) finite, Theorem 1
    (eqs. 28–29) against the scaled eigenvalues of ∇²U(0), each within eigen_rtol."""
    n_pts = len(sg.mass)
    rtol, eq_rtol = float(opts["eigen_rtol"]), float(opts["equilibrium_rtol"])
    verdict = np.full(n_pts, "", dtype="U18")  # str, not object: compared at every point
    error_path, error = np.full(n_pts, "", dtype=object), np.full(n_pts, "", dtype=object)
    delta = swept_delta(sg, solve)
    p_c, p_g = contact_points(sg.r, sg.alpha), cog_point(sg.cog_r, sg.cog_alpha, sg.cog_beta)
    forces = finger_forces(sg.alpha, sg.k, delta)
    residual = equilibrium_residual(p_c, forces, p_g, sg.mass, sg.g)
    balanced = balanced_states(forces, residual, sg.r, sg.cog_r, sg.mass, sg.g, eq_rtol)
    if not opts.get("allow_unbalanced", False):  # analyze checks this first
        rej = equilibrium_check(Rejections(n_pts), f"{SECTION}.fingers", forces, residual, sg.r, sg.cog_r,
                                sg.mass, sg.g, eq_rtol, solve)
        bad = ~rej.valid
        verdict[bad], error_path[bad], error[bad] = "invalid", rej.paths[bad], rej.messages[bad]
    M = gravity_effect(sg.cog_r, sg.mass, sg.g)
    sums = stiffness_sums(sg.r, sg.alpha, sg.k, delta)
    params = normalised_parameters(sums, M)
    x = np.cos(sg.cog_beta)
    K_pp, K_pphi, K_phiphi = hessian_blocks(params, M, x)
    H = hessian(K_pp, K_pphi, K_phiphi)
    tilde = schur_parameters(params)
    e2 = quadratic_roots(tilde[..., 0], tilde[..., 1], tilde[..., 3])
    broken = (verdict == "") & ~(np.all(np.isfinite(H), axis=(-2, -1)) & np.all(np.isfinite(tilde), axis=-1))
    verdict[broken], error[broken] = "failed", NOT_FINITE
    sel = np.flatnonzero(verdict == "")
    theorem, hverdict = np.full(n_pts, "", dtype="U14"), np.full(n_pts, "", dtype="U14")
    eig_tol, lam = np.full(n_pts, np.nan), np.full((n_pts, 6), np.nan)
    theorem[sel] = theorem1_verdicts(params[sel], tilde[sel], x[sel], rtol, e2[sel, 0])
    hverdict[sel], eig_tol[sel] = scaled_definiteness(H[sel], rtol)
    conflict = sel[((theorem[sel] == "stable") & (hverdict[sel] == "unstable"))
                   | ((theorem[sel] == "unstable") & (hverdict[sel] == "stable"))]
    for i in conflict:  # rare: formatted one by one
        verdict[i], error[i] = "failed", ill_conditioned(theorem[i], hverdict[i])
    ok = np.flatnonzero(verdict == "")
    verdict[ok] = np.where(balanced[ok], theorem[ok], "not an equilibrium")
    # sorted_eigh's eigenvalues; eigh, not eigvalsh, so they are the tree's to the bit
    lam[ok] = np.linalg.eigh(H[ok])[0][..., ::-1]
    return Evaluation(verdict=verdict, error_path=error_path, error=error, delta=delta, p_c=p_c, p_g=p_g,
                      forces=forces, residual=residual, balanced=balanced, M=M, sums=sums, params=params, x=x, K_pp=K_pp,
                      K_pphi=K_pphi, K_phiphi=K_phiphi, H=H, tilde=tilde, e2=e2, theorem=theorem,
                      hverdict=hverdict, eig_tol=eig_tol, lam=lam)


def _sweep_figures(stack, options: dict) -> SweepFigures:
    """Vectorized figures over the swept leaves of the section (stiffnesses, initial states —
    displacements or forces —, contacts, the COG, the object mass, gravity), built once for all
    points by the spec builder (:func:`graspcli.spec.stack.build_stack`).

    The points the builder accepts go through :func:`evaluate`, analyze's own core: per point the
    verdict ("invalid" where the builder or the equilibrium check rejects it, with the builder's
    words and field path; "failed" where the analyzer would raise NumericalError), ``stable``, the
    ``margin`` attr (the smallest eigenvalue of ∇²U(0)) and ``hessian/eigenvalues``.
    """
    from graspcli.spec.gravity_spring import DEFAULT_OPTIONS

    grasp = stack.spec.sections[SECTION]
    sg = stacked_grasp([grasp], stack.size, stack.rejections.text().astype(object))
    message = sg.message.copy()
    valid = sg.valid
    verdict = np.where(valid, "", "invalid").astype("U18")
    lam = np.full((len(message), 6), np.nan)
    idx = np.flatnonzero(valid)
    if idx.size:
        ev = evaluate(sg.take(idx), grasp.solve_delta_z, {**DEFAULT_OPTIONS, **options})
        verdict[idx], lam[idx], message[idx] = ev.verdict, ev.lam, ev.messages()
    verdict = verdict.astype(str)
    return SweepFigures(verdict=verdict, stable=verdict == "stable", eigenvalues=lam,
                        margin=signed_margin(np.min(lam, axis=-1), verdict == "stable"),
                        margin_name=MARGIN_NAME, margin_units=EIGVAL_UNITS,
                        eigen_units=EIGVAL_UNITS, messages=message.astype(str))


#: ``graspcli sweep``'s vectorized hook (None where the swept fields do not stack).
sweep = stacked_sweep(_sweep_figures)
