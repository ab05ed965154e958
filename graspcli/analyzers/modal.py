"""The ``modal`` analyzer: I q̈ + C q̇ + K q = 0 — modes, damping, time constants, stability.

Paper: Zhen Lu, "The analysis of asymptotical stability of robotic hand grasping", Mech. Mach.
Theory 29(5), 1994 (docs/modal.md; shared/notes/modal.md for the reconstructed formulas).

Conventions (docs/modal.md "Conventions"):

- Spatial: q = (φ_x, φ_y, φ_z, x, y, z) (rad, rad, rad, m, m, m), the small rotation first as in
  the paper's wrench order (M; F), in the object frame with its origin at the centroid.
  W = [[P_1×] … [P_k×]; E_3 … E_3] (eq. 3), [P×] the cross-product matrix; Wᵀ q are the
  contact displacements φ × P_i + x.
- J = blockdiag(A_i0 J_i) (3k × n): contact-point velocities in the object frame from joint
  rates; G = W J⁺ᵀ (eq. 17) with J⁺ᵀ = (J Jᵀ)⁻¹ J the left inverse of Jᵀ (the Moore–Penrose
  pseudo-inverse when J loses rank). The "printed" variant G = W J⁺ reproduces Sec. 12 only.
- Planar: q = ε = (x, y, ζ) (m, m, rad) of the sliding/rolling analyzers.
- Roots λ of det(I λ² + C λ + K) = 0 (eq. 49); per root s = −Re λ (1/s), ω_d = |Im λ| (rad/s),
  ω_n = |λ| (rad/s), ζ = −Re λ / |λ|, τ = 1/s (s; negative: e-folding time of a growing root).

Kernels are pure numpy on stacks (leading batch shape ``(...)``); the classification, root
pairing and response functions work on one system (n ≤ 6, not a hot path), with stacked
counterparts (:func:`pair_roots_batched`, :func:`classify_batched`) for ``graspcli sweep``:
:func:`sweep` evaluates grids over stiffness, damping, mass and inertia leaves in one stacked
solve, with the same verdicts, margins and roots as :func:`analyze` point by point.
"""

from __future__ import annotations

import functools
import re

import numpy as np

from graspcli.errors import NumericalError, SpecError
from graspcli.results import POSE_LABELS, POSE_UNITS, Group, stiffness_units
from graspcli.verdict import Verdict, signed_margin

NAME = "modal"
SECTION = "modal"  # the spec section it reads

SPATIAL_LABELS = ("φx", "φy", "φz", "x", "y", "z")
SPATIAL_UNITS = np.array(["rad", "rad", "rad", "m", "m", "m"])

DEFAULT_ROOT_RTOL = 1e-7
DEFAULT_EIGEN_RTOL = 1e-9
#: Above this condition number of the modal matrix [P; PΛ] the roots count as defective (or
#: nearly so) and the free response is taken from the matrix exponential instead (eqs. 50–55).
MODAL_COND_LIMIT = 1e6

# Levi-Civita: [p×]_ab = −ε_abc p_c, so cross_matrix is one matmul (fast on small stacks).
_EPS = np.zeros((3, 3, 3))
_EPS[0, 1, 2] = _EPS[1, 2, 0] = _EPS[2, 0, 1] = 1.0
_EPS[0, 2, 1] = _EPS[2, 1, 0] = _EPS[1, 0, 2] = -1.0
_CROSS_MAP = -np.moveaxis(_EPS, 2, 0).reshape(3, 9)  # p (…, 3) @ _CROSS_MAP → [p×] flattened
# W_i = [[P_i×]; E] (6 × 3) flattened: P_i @ _W_MAP + _W_CONST
_W_MAP = np.concatenate([_CROSS_MAP, np.zeros((3, 9))], axis=1)
_W_CONST = np.concatenate([np.zeros(9), np.eye(3).ravel()])
_E3 = np.eye(3)


# --------------------------------------------------------------------------------------------
# Grasp geometry and finger kinematics (spatial)

def cross_matrix(p) -> np.ndarray:
    """[p×] with [p×] v = p × v, shape ``(..., 3, 3)``; p in m (eq. 3).

    >>> (cross_matrix([0.0, 0.0, -1.0]) + 0.0).tolist()
    [[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 0.0]]
    """
    p = np.asarray(p, float)
    return (p @ _CROSS_MAP).reshape(p.shape[:-1] + (3, 3))


def contact_blocks(P) -> np.ndarray:
    """W_i = [[P_i×]; E_3] for every contact, shape ``(..., k, 6, 3)``; P (..., k, 3) in m."""
    P = np.asarray(P, float)
    return (P @ _W_MAP + _W_CONST).reshape(P.shape[:-1] + (6, 3))


def grasp_matrix(P) -> np.ndarray:
    """The grasp matrix W (eq. 3), shape ``(..., 6, 3k)``, from contact positions P (..., k, 3)
    relative to the object centroid (m). Rows 1–3 in m (moments), rows 4–6 dimensionless."""
    Wb = contact_blocks(P)
    k = Wb.shape[-3]
    return np.swapaxes(Wb, -2, -3).reshape(Wb.shape[:-3] + (6, 3 * k))


def dh_transform(a, alpha, d, theta) -> np.ndarray:
    """Standard Denavit–Hartenberg link transform Rot_z(θ) Trans_z(d) Trans_x(a) Rot_x(α)
    (paper Sec. 12, [^{i−1}T_i]); a, d in m, α, θ in rad; shape ``(..., 4, 4)``."""
    a, alpha, d, theta = np.broadcast_arrays(*(np.asarray(v, float) for v in (a, alpha, d, theta)))
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    T = np.zeros(a.shape + (4, 4))
    T[..., 0, 0], T[..., 0, 1], T[..., 0, 2], T[..., 0, 3] = ct, -st * ca, st * sa, a * ct
    T[..., 1, 0], T[..., 1, 1], T[..., 1, 2], T[..., 1, 3] = st, ct * ca, -ct * sa, a * st
    T[..., 2, 1], T[..., 2, 2], T[..., 2, 3] = sa, ca, d
    T[..., 3, 3] = 1.0
    return T


def dh_frames(base, a, alpha, d, theta) -> np.ndarray:
    """Frames 0…N of a D–H chain in the object frame, shape ``(..., N+1, 4, 4)``.

    ``base`` (..., 4, 4) is frame 0 (the finger base) in the object frame; a, α, d, θ (..., N)
    the joint parameters at the configuration (m, rad).
    """
    T = dh_transform(a, alpha, d, theta)
    base = np.asarray(base, float)
    frames = [np.broadcast_to(base, np.broadcast_shapes(base.shape, T.shape[:-3] + (4, 4)))]
    for j in range(T.shape[-3]):
        frames.append(frames[-1] @ T[..., j, :, :])
    return np.stack(frames, axis=-3)


def point_jacobian(frames, point, prismatic, upto: int | None = None) -> np.ndarray:
    """Linear and angular velocity of a point fixed in frame ``upto`` (default N) per unit joint
    rate: (Jv (..., 3, N), Jω (..., 3, N)) in the object frame; ``point`` (..., 3) in m in that
    frame. Joint j turns about (revolute) or slides along (prismatic) the z-axis of frame j−1."""
    frames = np.asarray(frames, float)
    N = frames.shape[-3] - 1
    upto = N if upto is None else upto
    prismatic = np.asarray(prismatic, bool)
    Fk = frames[..., upto, :, :]
    p = np.einsum("...ij,...j->...i", Fk[..., :3, :3], np.asarray(point, float)) + Fk[..., :3, 3]
    z = frames[..., :N, :3, 2]  # (..., N, 3) joint axes
    o = frames[..., :N, :3, 3]
    rev = np.cross(z, p[..., None, :] - o)
    active = (np.arange(N) < upto)[:, None]
    Jv = np.where(active, np.where(prismatic[:, None], z, rev), 0.0)
    Jw = np.where(active & ~prismatic[:, None], z, 0.0)
    return np.swapaxes(Jv, -1, -2), np.swapaxes(Jw, -1, -2)


def contact_jacobian(frames, tip, prismatic) -> np.ndarray:
    """J_i (..., 3, N): contact-point velocity (m/s) in the object frame per joint rate
    (rad/s or m/s) — the block A_i0 J_i of the hand Jacobian (Sec. 12)."""
    return point_jacobian(frames, tip, prismatic)[0]


def joint_space_inertia(frames, masses, coms, inertias, prismatic) -> np.ndarray:
    """M_θ = Σ_links m Jvᵀ Jv + Jωᵀ (R J_c Rᵀ) Jω (eq. 37 over the joint rates), ``(..., N, N)``.

    Link j is carried by joint j (D–H frame j); ``masses`` (..., N) kg (a batch of mass sets
    for sweeps), ``coms`` (N, 3) m and ``inertias`` (N, 3, 3) kg·m² (about the centroid) in
    frame j. Units: kg·m²/rad² (revolute rows/columns), kg (prismatic).
    """
    frames = np.asarray(frames, float)
    masses = np.asarray(masses, float)
    N = frames.shape[-3] - 1
    M = np.zeros(np.broadcast_shapes(frames.shape[:-3], masses.shape[:-1]) + (N, N))
    for j in range(N):
        m = masses[..., j, None, None]
        if not np.any(m) and not np.any(inertias[j]):
            continue
        Jv, Jw = point_jacobian(frames, coms[j], prismatic, upto=j + 1)
        R = frames[..., j + 1, :3, :3]
        Ic = R @ inertias[j] @ np.swapaxes(R, -1, -2)
        M = M + m * np.swapaxes(Jv, -1, -2) @ Jv + np.swapaxes(Jw, -1, -2) @ Ic @ Jw
    return M


def block_diagonal(blocks: list[np.ndarray]) -> np.ndarray:
    """blockdiag of matrices with a common batch shape, ``(..., Σ rows, Σ cols)``."""
    batch = np.broadcast_shapes(*(b.shape[:-2] for b in blocks))
    rows = sum(b.shape[-2] for b in blocks)
    cols = sum(b.shape[-1] for b in blocks)
    out = np.zeros(batch + (rows, cols))
    r = c = 0
    for b in blocks:
        out[..., r:r + b.shape[-2], c:c + b.shape[-1]] = b
        r += b.shape[-2]
        c += b.shape[-1]
    return out


# --------------------------------------------------------------------------------------------
# Stiffness, damping, inertia in object space

def grasp_map(W, J, variant: str = "theory") -> np.ndarray:
    """G = W J⁺ᵀ (eq. 17; ``variant="theory"``), 6 × n, mapping joint torques to the object
    wrench (eq. 18) and object velocity to joint rates by ω = Gᵀ V_o (eq. 19).

    ``variant="printed"`` gives W J⁺, which is what the paper's Sec. 12 prints (for its square
    J: W J⁻¹) — a reproduction aid that contradicts eq. (17). J⁺ is the Moore–Penrose
    pseudo-inverse, equal to Jᵀ(J Jᵀ)⁻¹ when J has full row rank.
    """
    Jp = np.linalg.pinv(np.asarray(J, float))
    return W @ (np.swapaxes(Jp, -1, -2) if variant == "theory" else Jp)


def congruence(A, M) -> np.ndarray:
    """A M Aᵀ: eqs. (27) W K_c Wᵀ, (28) G K_θ Gᵀ, (35) W C_c Wᵀ, (36) G C_θ Gᵀ, symmetrised."""
    out = A @ M @ np.swapaxes(A, -1, -2)
    return 0.5 * (out + np.swapaxes(out, -1, -2))


def _inv3(S: np.ndarray) -> np.ndarray:
    """Inverse of 3 × 3 matrices by cofactors, elementwise over a stack (cheaper than LAPACK's
    per-matrix loop on large stacks of tiny matrices)."""
    a, b, c = S[..., 0, 0], S[..., 0, 1], S[..., 0, 2]
    d, e, f = S[..., 1, 0], S[..., 1, 1], S[..., 1, 2]
    g, h, i = S[..., 2, 0], S[..., 2, 1], S[..., 2, 2]
    A, B, C = e * i - f * h, f * g - d * i, d * h - e * g
    out = np.empty_like(S)
    out[..., 0, 0], out[..., 1, 0], out[..., 2, 0] = A, B, C
    out[..., 0, 1], out[..., 1, 1], out[..., 2, 1] = c * h - b * i, a * i - c * g, b * g - a * h
    out[..., 0, 2], out[..., 1, 2], out[..., 2, 2] = b * f - c * e, c * d - a * f, a * e - b * d
    return out / (a * A + b * B + c * C)[..., None, None]


def _inv_small(S: np.ndarray) -> np.ndarray:
    # below ~100 matrices the call overhead of the cofactor formula's ~40 ufuncs dominates
    if S.shape[-1] == 3 and S.size >= 900:
        return _inv3(S)
    return np.linalg.inv(S)


def series_contact_stiffness(J, K_c, K_q) -> np.ndarray:
    """Σ_i = (K_c,i⁻¹ + J_i K_q,i⁻¹ J_iᵀ)⁻¹ per contact (N/m), shape ``(..., k, 3, 3)``.

    Contact compliance and joint compliance mapped to the contact in series (the SynGrasp
    model). ``J`` (..., k, 3, m) per-contact finger Jacobians (m/rad or 1), ``K_c``
    (..., k, 3, 3) N/m, ``K_q`` (..., k, m) joint stiffness diagonals or (..., k, m, m) full
    (N·m/rad or N/m). Fingers with fewer joints are padded with zero Jacobian columns.
    Computed as (E + K_c J K_q⁻¹ Jᵀ)⁻¹ K_c: one 3 × 3 inverse per contact instead of two.
    """
    J = np.asarray(J, float)
    K_c = np.asarray(K_c, float)
    K_q = np.asarray(K_q, float)
    Jt = np.swapaxes(J, -1, -2)
    if K_q.ndim == J.ndim - 1:
        joint = (J / K_q[..., None, :]) @ Jt
    else:
        joint = J @ np.linalg.solve(K_q, Jt)
    return _inv_small(K_c @ joint + _E3) @ K_c


def assemble_contacts(P, S) -> np.ndarray:
    """W blockdiag(S_i) Wᵀ = Σ_i W_i S_i W_iᵀ (eqs. 27, 35), ``(..., 6, 6)``, using that each
    contact's block only meets its own columns of W; P (..., k, 3) m, S (..., k, 3, 3)."""
    Wb = contact_blocks(P)  # (..., k, 6, 3)
    T = Wb @ S
    k = Wb.shape[-3]
    lead = T.shape[:-3]
    left = np.swapaxes(T, -2, -3).reshape(lead + (6, 3 * k))
    right = np.swapaxes(Wb, -1, -2).reshape(Wb.shape[:-3] + (3 * k, 6))
    K = left @ right
    return 0.5 * (K + np.swapaxes(K, -1, -2))


def series_stiffness(P, J, K_c, K_q) -> np.ndarray:
    """K = W (K_c⁻¹ + J K_q⁻¹ Jᵀ)⁻¹ Wᵀ (series compliance, the SynGrasp model), on stacks of
    grasps, exploiting the block structure: each contact has its own finger, so the 3k × 3k
    solve becomes k solves of 3 × 3. P (..., k, 3) m; J, K_c, K_q as in
    :func:`series_contact_stiffness`. Returns ``(..., 6, 6)`` on q = (φ, x)."""
    return assemble_contacts(P, series_contact_stiffness(J, K_c, K_q))


def series_stiffness_dense(W, J, K_c, K_q) -> np.ndarray:
    """The same K = W (K_c⁻¹ + J K_q⁻¹ Jᵀ)⁻¹ Wᵀ for full hand-level matrices (no block
    structure assumed): W (…, 6, 3k), J (…, 3k, n), K_c (…, 3k, 3k), K_q (…, n, n)."""
    S = np.linalg.inv(K_c) + J @ np.linalg.solve(K_q, np.swapaxes(J, -1, -2))
    return congruence(W, np.linalg.inv(S))


def series_combination(A, J, B) -> np.ndarray:
    """(A⁻¹ + J B⁻¹ Jᵀ)⁻¹ for positive semidefinite A (3k × 3k) and B (n × n) that may be
    singular — the series damping of the series model (zero damping anywhere in series gives
    zero). Written as A − A J (B + Jᵀ A J)⁺ Jᵀ A (Woodbury), which is that limit: null(B + JᵀAJ)
    = null(B) ∩ null(AJ) is orthogonal to the range of JᵀA. Units of A (N·s/m)."""
    AJ = A @ J
    M = B + np.swapaxes(J, -1, -2) @ AJ
    out = A - AJ @ np.linalg.pinv(M, hermitian=True) @ np.swapaxes(AJ, -1, -2)
    return 0.5 * (out + np.swapaxes(out, -1, -2))


def spatial_object_inertia(mass, inertia) -> np.ndarray:
    """I_o = blockdiag(J_o, m E_3) on q = (φ, x) (eq. 37 for the object alone); kg·m², kg."""
    mass = np.asarray(mass, float)
    inertia = np.asarray(inertia, float)
    out = np.zeros(np.broadcast_shapes(mass.shape, inertia.shape[:-2]) + (6, 6))
    out[..., :3, :3] = inertia
    out[..., 3:, 3:] = mass[..., None, None] * np.eye(3)
    return out


def planar_object_inertia(mass, inertia) -> np.ndarray:
    """I_o = diag(m, m, I_zz) on ε = (x, y, ζ); kg, kg, kg·m²."""
    mass, inertia = np.broadcast_arrays(np.asarray(mass, float), np.asarray(inertia, float))
    out = np.zeros(mass.shape + (3, 3))
    out[..., 0, 0] = out[..., 1, 1] = mass
    out[..., 2, 2] = inertia
    return out


# --------------------------------------------------------------------------------------------
# Planar source: the stiffness H of the sliding/rolling reduction, damping through it

def planar_damping(dq_de, damping) -> np.ndarray:
    """C_i = (∂q_i/∂ε)ᵀ diag(c_i) (∂q_i/∂ε) (the Rayleigh function ½ q̇ᵀ C_θ q̇ with q̇ along the
    reduced motion); dq_de (..., N, 3) from reduce_finger(...).dx_de[..., 5:, :], damping (N,)
    N·m·s/rad or N·s/m. Units N·s/m, N·s/rad, N·m·s/rad on ε = (x, y, ζ)."""
    D = np.asarray(dq_de, float)
    out = np.swapaxes(D, -1, -2) @ (np.asarray(damping, float)[..., :, None] * D)
    return 0.5 * (out + np.swapaxes(out, -1, -2))


def planar_link_inertia(frames, masses, coms, prismatic, dq_de) -> np.ndarray:
    """Σ_j m_j (J_gj ∂q/∂ε)ᵀ (J_gj ∂q/∂ε): the links' point masses moving with the reduced
    motion (eq. 37), (..., 3, 3) on ε. ``frames`` (..., N, 3, 3) planar joint frames in the
    base frame, ``coms`` (N, 2) m in their own frame, ``masses`` (..., N) kg."""
    frames = np.asarray(frames, float)
    masses = np.asarray(masses, float)
    N = frames.shape[-3]
    prismatic = np.asarray(prismatic, bool)
    out = np.zeros(frames.shape[:-3] + (3, 3))
    origins = frames[..., :2, 2]
    xaxes = frames[..., :2, 0]
    for j in range(N):
        m = masses[..., j, None, None]
        if not np.any(m):
            continue
        c = np.einsum("...ij,j->...i", frames[..., j, :2, :], np.append(coms[j], 1.0))
        rel = c[..., None, :] - origins  # (..., N, 2)
        turn = np.stack([-rel[..., 1], rel[..., 0]], axis=-1)  # Ω (c − o_k)
        cols = np.where(prismatic[:, None], xaxes, turn) * (np.arange(N) <= j)[:, None]
        V = np.swapaxes(cols, -1, -2) @ dq_de  # (..., 2, 3) com velocity per ε rate
        out = out + m * np.swapaxes(V, -1, -2) @ V
    return out


# --------------------------------------------------------------------------------------------
# Definiteness and rank

def equilibrate(M) -> np.ndarray:
    """D M D with D = diag(1/√|M_ii|) (1 where M_ii = 0): same inertia (Sylvester), but the
    eigenvalues no longer depend on the mix of units (rad, m) of the coordinates."""
    M = np.asarray(M, float)
    d = np.abs(np.diagonal(M, axis1=-2, axis2=-1))
    s = np.where(d > 0, 1.0 / np.sqrt(np.where(d > 0, d, 1.0)), 1.0)
    return s[..., :, None] * M * s[..., None, :]


def definiteness(M, rtol: float = DEFAULT_EIGEN_RTOL) -> tuple[str, int]:
    """"positive definite", "positive semidefinite", "indefinite", "negative semidefinite",
    "negative definite" or "zero", and the rank, of one symmetric matrix (equilibrated first;
    eigenvalues within rtol · max|λ| of zero count as zero)."""
    lam = np.linalg.eigvalsh(equilibrate(M))
    scale = float(np.max(np.abs(lam))) if lam.size else 0.0
    if scale == 0.0:
        return "zero", 0
    tol = rtol * scale
    pos, neg = int(np.sum(lam > tol)), int(np.sum(lam < -tol))
    n = lam.size
    if neg == 0:
        return ("positive definite" if pos == n else "positive semidefinite"), pos
    if pos == 0:
        return ("negative definite" if neg == n else "negative semidefinite"), neg
    return "indefinite", pos + neg


def numerical_rank(A, rtol: float = 1e-10) -> int:
    """Rank of one matrix after scaling its rows and columns to unit norm (the rank of W, J, G
    must not depend on their mixed units); singular values ≤ rtol · σ_max count as zero."""
    A = np.asarray(A, float)
    if A.size == 0:
        return 0
    r = np.linalg.norm(A, axis=1)
    A = A[r > 0] / r[r > 0, None]
    if A.size == 0:
        return 0
    c = np.linalg.norm(A, axis=0)
    A = A[:, c > 0] / c[c > 0]
    sv = np.linalg.svd(A, compute_uv=False)
    return int(np.sum(sv > rtol * sv[0]))


# --------------------------------------------------------------------------------------------
# The quadratic eigenproblem (eqs. 46–49)

def mass_normalised(I, C, K) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """L⁻¹ (I = L Lᵀ, Cholesky), C̃ = L⁻¹ C L⁻ᵀ (1/s) and K̃ = L⁻¹ K L⁻ᵀ (1/s²): the system in
    coordinates y = Lᵀ q, ÿ + C̃ ẏ + K̃ y = 0, free of the rad/m unit mix. Raises
    NumericalError when I is not positive definite."""
    try:
        L = np.linalg.cholesky(I)
    except np.linalg.LinAlgError:
        raise NumericalError("the inertia matrix I is not positive definite (Cholesky failed)") from None
    n = L.shape[-1]
    if L.ndim == 2:
        import scipy.linalg  # imported when used: it costs ~0.1 s of start-up for every command

        Li = scipy.linalg.solve_triangular(L, np.eye(n), lower=True)
    else:
        Li = np.linalg.inv(L)
    Lit = np.swapaxes(Li, -1, -2)
    return Li, Li @ C @ Lit, Li @ K @ Lit


def companion(Ct, Kt) -> np.ndarray:
    """A = [[0, E], [−K̃, −C̃]]: ż = A z for z = (y, ẏ), the first-order form of eq. (45)."""
    n = Kt.shape[-1]
    batch = np.broadcast_shapes(Ct.shape[:-2], Kt.shape[:-2])
    A = np.zeros(batch + (2 * n, 2 * n))
    A[..., :n, n:] = np.eye(n)
    A[..., n:, :n] = -Kt
    A[..., n:, n:] = -Ct
    return A


def quadratic_eigen(I, C, K) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """All 2n roots λ of det(I λ² + C λ + K) = 0 (eq. 49) with their modal columns.

    Returns λ (..., 2n) in 1/s, the mode shapes P (..., n, 2n) with (I-weighted) unit norm
    pᴴ I p = 1 (eq. 48), and the mass-normalised shapes Y = Lᵀ P (unit 2-norm). The
    companion matrix is solved for μ = λ/γ with γ = √‖K̃‖ (Fan–Lin–Van Dooren scaling), which
    keeps the slow roots accurate when stiffnesses spread over many decades.
    """
    Li, Ct, Kt = mass_normalised(I, C, K)
    gamma = np.sqrt(np.maximum(np.linalg.norm(Kt, ord=2, axis=(-2, -1)), np.finfo(float).tiny))
    g = gamma[..., None, None]
    mu, Z = np.linalg.eig(companion(Ct / g, Kt / (g * g)))
    lam = mu * gamma[..., None]
    n = Kt.shape[-1]
    Y = Z[..., :n, :]
    Y = Y / np.linalg.norm(Y, axis=-2, keepdims=True)
    P = np.swapaxes(Li, -1, -2) @ Y
    return lam, P, Y


def root_parameters(lam) -> dict[str, np.ndarray]:
    """Per root: s = −Re λ (1/s), ω_d = |Im λ| (rad/s), ω_n = |λ| (rad/s), ζ = −Re λ/|λ| (nan for
    λ = 0), τ = 1/s (s; inf for s = 0, negative for a growing root) (eqs. 56–57 per root)."""
    lam = np.asarray(lam, complex)
    s = -lam.real
    wn = np.abs(lam)
    with np.errstate(divide="ignore", invalid="ignore"):
        zeta = np.where(wn > 0, s / np.where(wn > 0, wn, 1.0), np.nan)
        tau = np.where(s != 0, 1.0 / np.where(s != 0, s, 1.0), np.inf)
    return {"s": s, "omega_d": np.abs(lam.imag), "omega_n": wn, "zeta": zeta, "tau": tau}


def pair_roots(lam, Y) -> np.ndarray:
    """Indices (n, 2) pairing the 2n roots of one system as eq. (56) does.

    A complex root is paired with its conjugate (numpy's eig of a real matrix returns them
    exactly conjugate). Real roots are paired greedily by the alignment |y_aᴴ y_b| of their
    mass-normalised shapes (a mode's two overdamped roots share one shape under proportional
    damping). Pairs are ordered by ascending √|λ_a λ_b| (the natural frequency of a mode);
    within a pair the root with Im λ > 0 — or, for real pairs, the slower one — comes first.
    """
    lam = np.asarray(lam, complex)
    m = lam.size
    free = set(range(m))
    pairs = []
    for a in sorted(range(m), key=lambda i: (-lam[i].imag, lam[i].real)):
        if a not in free or lam[a].imag <= 0:
            continue
        cands = [b for b in free if b != a and lam[b].imag < 0]
        b = min(cands, key=lambda i: abs(lam[i] - np.conj(lam[a])))
        pairs.append((a, b))
        free -= {a, b}
    real = sorted(free, key=lambda i: -lam[i].real)
    if len(real) % 2:
        raise NumericalError("the roots of eq. (49) do not pair up (an odd number of real roots)")
    if real:
        Yr = np.asarray(Y)[:, real]
        align = np.abs(Yr.conj().T @ Yr)
        np.fill_diagonal(align, -1.0)
        left = list(range(len(real)))
        while left:
            sub = align[np.ix_(left, left)]
            i, j = np.unravel_index(np.argmax(sub), sub.shape)
            a, b = left[i], left[j]
            pairs.append(tuple(sorted((real[a], real[b]), key=lambda r: -lam[r].real)))
            left = [x for x in left if x not in (a, b)]
    pairs.sort(key=lambda ab: (np.sqrt(abs(lam[ab[0]] * lam[ab[1]])), -(lam[ab[0]] + lam[ab[1]]).real))
    return np.array(pairs, dtype=int).reshape(-1, 2)


def pair_parameters(lam_pairs) -> dict[str, np.ndarray]:
    """Per pair (eqs. 56–58): s_p = −(λ_2p−1 + λ_2p)/2 (1/s), ω_p = |Im λ_2p−1| (rad/s),
    τ_p = 1/s_p (s), ω_n,p = √|λ_2p−1 λ_2p| (rad/s) and ζ_p = s_p/ω_n,p — exact for one degree
    of freedom, underdamped or not. ``lam_pairs`` (..., n, 2)."""
    lp = np.asarray(lam_pairs, complex)
    s = -0.5 * (lp[..., 0] + lp[..., 1]).real
    wn = np.sqrt(np.abs((lp[..., 0] * lp[..., 1])))
    with np.errstate(divide="ignore", invalid="ignore"):
        tau = np.where(s != 0, 1.0 / np.where(s != 0, s, 1.0), np.inf)
        zeta = np.where(wn > 0, s / np.where(wn > 0, wn, 1.0), np.nan)
    return {"s": s, "omega": np.abs(lp[..., 0].imag), "tau": tau, "omega_n": wn, "zeta": zeta}


def objective(s_pairs, weights) -> np.ndarray:
    """F = −Σ_p ρ_p s_p (eq. 59), 1/s; larger decay rates make F smaller."""
    return -np.einsum("...p,...p->...", np.asarray(weights, float), np.asarray(s_pairs, float))


def classify(lam, I, C, K, rtol: float = DEFAULT_ROOT_RTOL) -> tuple[str, str]:
    """Classification of one system and the reason: "asymptotically stable" (every Re λ < 0),
    "stable" (roots on the imaginary axis, all semisimple) or "unstable" (a root with Re λ > 0
    or a defective root on the axis, whose response grows like a power of t).

    A root is on the axis when |Re λ| ≤ rtol · |λ| (damping ratio below rtol) or when it is
    zero to within rtol · max|λ|; defective roots split by about √ε_machine, so rtol must stay
    above that (default 1e-7). The geometric multiplicity of a cluster of axis roots is the
    null-space dimension of the mass-normalised Q(μ) = μ² E + μ C̃ + K̃ at the cluster's centre,
    with singular values counted as zero up to what the cluster's spread ρ explains:
    10 ρ (2|μ| + ‖C̃‖ + ρ) plus round-off.
    """
    lam = np.asarray(lam, complex)
    scale = float(np.max(np.abs(lam))) if lam.size else 0.0
    zero_tol = max(rtol * scale, np.finfo(float).tiny)
    axis_mask = (np.abs(lam.real) <= rtol * np.abs(lam)) | (np.abs(lam) <= zero_tol)
    growing = np.flatnonzero((lam.real > 0) & ~axis_mask)
    if growing.size:
        return "unstable", _growing_reason(lam[growing[np.argmax(lam.real[growing])]])
    axis = np.flatnonzero(axis_mask)
    if axis.size == 0:
        slow = lam[np.argmax(lam.real)]
        return "asymptotically stable", (f"every root has Re λ < 0; slowest decay rate "
                                         f"s = {-slow.real:.4g} 1/s (τ = {-1.0 / slow.real:.4g} s)")
    _, Ct, Kt = mass_normalised(I, C, K)
    n = Kt.shape[-1]
    c_norm, k_norm = np.linalg.norm(Ct, 2), np.linalg.norm(Kt, 2)
    zero = [int(i) for i in axis if abs(lam[i]) <= zero_tol]
    clusters: list[tuple[list[int], float]] = [(zero, zero_tol)] if zero else []
    for i in sorted((int(i) for i in axis if abs(lam[i]) > zero_tol), key=lambda i: lam[i].imag):
        last = clusters[-1] if clusters and clusters[-1][0] is not zero else None
        if last and abs(lam[i] - lam[last[0][-1]]) <= 10 * rtol * abs(lam[i]):
            last[0].append(i)
        else:
            clusters.append(([i], 10 * rtol * abs(lam[i])))
    for cl, rho in clusters:
        mu = 1j * float(np.mean(lam[cl].imag)) if cl is not zero else 0j
        Q = mu * mu * np.eye(n) + mu * Ct + Kt
        sv = np.linalg.svd(Q, compute_uv=False)
        null_tol = (10 * rho * (2 * abs(mu) + c_norm + rho)
                    + 100 * np.finfo(float).eps * (abs(mu) ** 2 + abs(mu) * c_norm + k_norm))
        geometric = int(np.sum(sv <= null_tol))
        if geometric < len(cl):
            return "unstable", _defective_reason(mu, len(cl), geometric, cl is zero)
    count = sum(len(cl) for cl, _ in clusters)
    return "stable", _semisimple_reason(count - len(zero), len(zero))


def stiffness_sign(K, rtol: float = DEFAULT_EIGEN_RTOL) -> np.ndarray:
    """+1 where K ≻ 0, −1 where K has a negative eigenvalue, 0 where it is only semidefinite
    (equilibrated; eigenvalues within rtol · max|λ| count as zero), ``(...)``."""
    lam = np.linalg.eigvalsh(equilibrate(K))
    tol = (rtol * np.max(np.abs(lam), axis=-1))[..., None]
    return np.where(np.all(lam > tol, axis=-1), 1, np.where(np.any(lam < -tol, axis=-1), -1, 0))


_NEGATIVE_K = ("K has a direction of negative stiffness (K is indefinite): with I ≻ 0 and C ⪰ 0 the "
               "disturbance grows along it (Kelvin–Tait–Chetaev), however slowly the roots show it")
_POSITIVE_K = ("K ≻ 0 and C ⪰ 0 bound the energy, so no response can grow; the roots near zero are "
               "below root_rtol and not resolved further")


def energy_check(classification: str, reason: str, sign) -> tuple[str, str]:
    """The energy argument settles what roots within ``root_rtol`` of zero cannot: for
    I ≻ 0, C ⪰ 0 and no gyroscopic terms, K with a negative direction is unstable and K ≻ 0
    is never unstable (``sign`` from :func:`stiffness_sign`)."""
    if int(sign) < 0 and classification != "unstable":
        return "unstable", _NEGATIVE_K
    if int(sign) > 0 and classification == "unstable":
        return "stable", _POSITIVE_K
    return classification, reason


def energy_check_batched(kind: np.ndarray, said: np.ndarray, sign: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`energy_check` on stacks of (classification, verdict string)."""
    kind, said = np.asarray(kind, dtype=object).copy(), np.asarray(said, dtype=object).copy()
    up = (sign < 0) & (kind != "unstable")
    down = (sign > 0) & (kind == "unstable")
    kind[up], said[up] = "unstable", "unstable: " + _NEGATIVE_K
    kind[down], said[down] = "stable", "stable: " + _POSITIVE_K
    return kind.astype(str), said.astype(str)


# the reasons classify() gives, shared with classify_batched()
def _growing_reason(z) -> str:
    return (f"a root with positive real part, λ = {_fmt_root(z)} 1/s "
            f"(the disturbance grows as e^{z.real:.4g} t)")


def _defective_reason(mu, roots: int, shapes: int, at_zero: bool) -> str:
    return (f"a defective root on the imaginary axis, λ ≈ {_fmt_root(mu)} 1/s "
            f"({roots} roots, {shapes} mode shape(s)): the response grows like t"
            + (" (the object drifts freely: neither K nor C restrains it)" if at_zero else ""))


def _semisimple_reason(undamped: int, zero: int) -> str:
    parts = []
    if undamped:
        parts.append(f"{undamped} undamped root(s) on the imaginary axis (modes C does not damp)")
    if zero:
        parts.append(f"{zero} zero root(s): K does not restrain every direction, the object can "
                     "settle at a displaced rest position")
    return "not asymptotically: " + "; ".join(parts)


def _fmt_root(z: complex) -> str:
    z = complex(z)
    return f"{z.real:.4g}{'+' if z.imag >= 0 else '-'}{abs(z.imag):.4g}j"


def free_response(I, C, K, q0, qd0, t, lam=None, P=None) -> tuple[np.ndarray, np.ndarray, str, float]:
    """q(t) and q̇(t) (n-vectors per time, shape (len(t), n)) of eq. (45) from q(0) = q0,
    q̇(0) = qd0 (eqs. 50–55): q(t) = P e^{Λt} c with [P; PΛ] c = [q0; q̇0].

    The modal matrix is ill-conditioned when roots are defective (critical damping) or nearly
    so; above MODAL_COND_LIMIT the first-order system's matrix exponential e^{At} is used
    instead. Returns (q, q̇, method, condition number of the mass-normalised modal matrix).
    """
    t = np.asarray(t, float)
    q0, qd0 = np.asarray(q0, float), np.asarray(qd0, float)
    Li, Ct, Kt = mass_normalised(I, C, K)
    L_T = np.linalg.inv(Li).T  # Lᵀ: y = Lᵀ q
    n = Kt.shape[-1]
    z0 = np.concatenate([L_T @ q0, L_T @ qd0])
    if lam is None or P is None:
        lam, P, _ = quadratic_eigen(I, C, K)
    Y = L_T @ P
    # [P; PΛ] in mass-normalised coordinates, velocities scaled by γ = √‖K̃‖ and columns
    # normalised: its condition number then measures how close the modes are to parallel
    # (defective), not the spread of the frequencies
    gamma = float(np.sqrt(max(np.linalg.norm(Kt, 2), np.finfo(float).tiny)))
    Z = np.concatenate([Y, Y * (lam / gamma)], axis=0)
    norms = np.linalg.norm(Z, axis=0)
    Z = Z / norms
    cond = float(np.linalg.cond(Z))
    if np.isfinite(cond) and cond <= MODAL_COND_LIMIT:
        zs = np.concatenate([z0[:n], z0[n:] / gamma])
        c = np.linalg.solve(Z, zs.astype(complex)) / norms
        e = np.exp(np.outer(t, lam)) * c  # (T, 2n)
        q = (e @ P.T).real
        qd = ((e * lam) @ P.T).real
        return q, qd, "modal", cond
    A = companion(Ct, Kt)
    z = np.empty((t.size, 2 * n))
    for lo in range(0, t.size, 512):  # chunks bound the memory of the stacked exponentials
        import scipy.linalg

        z[lo:lo + 512] = scipy.linalg.expm(t[lo:lo + 512, None, None] * A) @ z0
    Lit = Li.T
    return z[:, :n] @ Lit.T, z[:, n:] @ Lit.T, "matrix exponential", cond


# --------------------------------------------------------------------------------------------
# Assembling K, C, I from the model

def _hand_matrices(model) -> dict:
    """W, J, K_θ, C_θ, M_θ, K_c, C_c (whatever the model gives) and the per-contact blocks."""
    contacts = model.contacts
    out: dict = {}
    if model.grasp_matrix is not None:
        out["W"] = model.grasp_matrix
        out["P"] = None
    else:
        P = np.stack([c.position for c in contacts])
        out["P"] = P
        out["W"] = grasp_matrix(P)
    fingers = [c.finger for c in contacts] if contacts and all(c.finger is not None for c in contacts) else None
    out["fingers"] = fingers
    if model.jacobian is not None:
        out["J"] = model.jacobian
    elif fingers:
        out["J_blocks"] = [finger_jacobian(f) for f in fingers]
        out["J"] = block_diagonal(out["J_blocks"])
    for key, hand, per in (("K_theta", model.joint_stiffness, "stiffness"),
                           ("C_theta", model.joint_damping, "damping")):
        if hand is not None:
            out[key] = hand
        elif fingers and (all(getattr(f, per) is not None for f in fingers)
                          or (per == "damping" and any(getattr(f, per) is not None for f in fingers))):
            # damping left out of a finger is zero there, not for the whole hand
            out[key + "_blocks"] = [getattr(f, per) if getattr(f, per) is not None
                                    else np.zeros((f.n_joints, f.n_joints)) for f in fingers]
            out[key] = block_diagonal(out[key + "_blocks"])
    for key, hand, per in (("K_c", model.contact_stiffness, "stiffness"),
                           ("C_c", model.contact_damping, "damping")):
        if hand is not None:
            out[key] = hand
        elif contacts and (all(getattr(c, per) is not None for c in contacts)
                           or (per == "damping" and any(getattr(c, per) is not None for c in contacts))):
            out[key + "_blocks"] = [getattr(c, per) if getattr(c, per) is not None else np.zeros((3, 3))
                                    for c in contacts]
            out[key] = block_diagonal(out[key + "_blocks"])
    return out


def finger_jacobian(finger) -> np.ndarray:
    """The finger's contact Jacobian in the object frame: given, or from its D–H table."""
    if finger.jacobian is not None:
        return finger.jacobian
    return contact_jacobian(finger_frames(finger), finger.tip, finger.prismatic)


def finger_frames(finger) -> np.ndarray:
    """Frames 0…N of a D–H finger in the object frame."""
    dh = finger.dh  # (N, 4): a, α, d, θ
    return dh_frames(finger.base, dh[:, 0], dh[:, 1], dh[:, 2], dh[:, 3])


def finger_joint_inertia(finger) -> np.ndarray | None:
    """M_θ,i of one finger: given, or from its links' masses and inertia tensors (eq. 37)."""
    if finger.inertia is not None:
        return finger.inertia
    if finger.dh is None or not (np.any(finger.link_masses) or np.any(finger.link_inertias)):
        return None
    return joint_space_inertia(finger_frames(finger), finger.link_masses, finger.link_coms,
                               finger.link_inertias, finger.prismatic)


def spatial_model(model, spec) -> dict:
    """K, C, I and the matrices they come from, for the spatial sources (eqs. 17–37)."""
    h = _hand_matrices(model)
    W = h["W"]
    J = h.get("J")
    out = {"W": W, "hand": h}
    if J is not None:
        out["J"] = J
        out["G"] = grasp_map(W, J, model.grasp_map)
    src = model.source
    if src == "joints":
        G = out["G"]
        K = congruence(G, h["K_theta"])
        C = congruence(G, h["C_theta"]) if "C_theta" in h else np.zeros((6, 6))
    elif src == "contacts":
        K = congruence(W, h["K_c"])
        C = congruence(W, h["C_c"]) if "C_c" in h else np.zeros((6, 6))
    else:  # series
        if "J_blocks" in h and "K_c_blocks" in h and "K_theta_blocks" in h and h["P"] is not None:
            Jb, Kqb = _padded(h["J_blocks"], h["K_theta_blocks"])
            S = series_contact_stiffness(Jb, np.stack(np.broadcast_arrays(*h["K_c_blocks"]), axis=-3), Kqb)
            K = assemble_contacts(h["P"], S)
            out["contact_series_stiffness"] = S
        else:
            K = series_stiffness_dense(W, J, h["K_c"], h["K_theta"])
        if "C_c" in h and "C_theta" in h:
            C = congruence(W, series_combination(h["C_c"], J, h["C_theta"]))
        else:
            C = np.zeros((6, 6))
    I_o = spatial_object_inertia(spec.object.mass, spec.object.inertia)
    I_f = None
    if model.finger_inertia and J is not None:
        blocks = None
        if model.joint_inertia is not None:
            M = model.joint_inertia
        elif h["fingers"]:
            blocks = [finger_joint_inertia(f) for f in h["fingers"]]
            M = None if all(b is None for b in blocks) else block_diagonal(
                [b if b is not None else np.zeros((f.n_joints, f.n_joints)) for b, f in zip(blocks, h["fingers"])])
        else:
            M = None
        if M is not None:
            out["M_theta"] = M
            # joint rates follow the object through ω = Gᵀ V_o (eq. 19), G of eq. (17) always
            G = grasp_map(W, J, "theory")
            I_f = congruence(G, M)
    out.update(K=K, C=C, I_object=I_o, I_fingers=I_f, I=I_o + (I_f if I_f is not None else 0.0))
    return out


def _padded(J_blocks, K_blocks) -> tuple[np.ndarray, np.ndarray]:
    """Per-contact Jacobians (k, 3, m) and joint stiffness (..., k, m, m), padded to a common m
    with zero Jacobian columns and unit stiffness (a padded joint then adds no compliance); the
    stiffness blocks may carry a batch shape (sweeps)."""
    m = max(b.shape[-1] for b in J_blocks)
    k = len(J_blocks)
    batch = np.broadcast_shapes(*(np.shape(Kb)[:-2] for Kb in K_blocks))
    J = np.zeros((k, 3, m))
    Kq = np.broadcast_to(np.eye(m), batch + (k, m, m)).copy()
    for i, (Jb, Kb) in enumerate(zip(J_blocks, K_blocks)):
        n = Jb.shape[-1]
        J[i, :, :n] = Jb
        Kq[..., i, :n, :n] = Kb
    J = np.broadcast_to(J, batch + J.shape)  # series_contact_stiffness tells diagonal K_q by ndim
    if all(np.allclose(Kb, Kb * np.eye(Kb.shape[-1])) for Kb in K_blocks):
        return J, np.diagonal(Kq, axis1=-2, axis2=-1).copy()
    return J, Kq


def planar_model(model, spec) -> dict:
    """K = H of the sliding/rolling reduction, C = Σ_i (∂q_i/∂ε)ᵀ C_θ,i (∂q_i/∂ε), I on ε."""
    from graspcli import kinematics as kin
    from graspcli.analyzers import planar as pl
    from graspcli.analyzers.planar_result import planar_setup

    grasp = spec.planar
    options = {"equilibrium_rtol": model.equilibrium_rtol, "allow_unbalanced": model.allow_unbalanced}
    setup = planar_setup(spec, options, model.contact_model, unbalanced_option=f"{SECTION}.allow_unbalanced")
    inputs, reds, Gw, balanced = setup.inputs, setup.reds, setup.G, setup.balanced
    K = setup.H
    per = []
    C = np.zeros((3, 3))
    I_f = np.zeros((3, 3))
    for f, fi, red in zip(grasp.fingers, inputs, reds):
        D = red.dx_de[..., 5:, :]
        c = np.array([j.damping for j in f.joints])
        Ci = planar_damping(D, c)
        C = C + Ci
        masses = np.array([j.mass for j in f.joints])
        Ii = None
        if model.finger_inertia and np.any(masses):
            frames = kin.chain_frames(f.base, [j.fixed for j in f.joints])
            coms = np.stack([j.com for j in f.joints])
            Ii = planar_link_inertia(frames, masses, coms, fi.prismatic, D)
            I_f = I_f + Ii
        per.append({"name": f.name, "finger": f, "H": red.H, "dq_de": D, "C": Ci, "I": Ii})
    I_o = planar_object_inertia(spec.object.mass, spec.object.inertia)
    has_f = any(p["I"] is not None for p in per)
    return {"K": K, "C": C, "I_object": I_o, "I_fingers": I_f if has_f else None, "I": I_o + I_f,
            "fingers": per, "wrench": Gw, "balanced": balanced}


# --------------------------------------------------------------------------------------------
# The analyzer

def _units_q(planar: bool) -> np.ndarray:
    return POSE_UNITS if planar else SPATIAL_UNITS


def _pair_units(units_q: np.ndarray, kind: str) -> np.ndarray:
    """Units of K, C or I entries over coordinates with the given units (rad or m)."""
    if kind == "K":
        return stiffness_units(units_q, units_q)
    table = {"C": {("m", "m"): "N·s/m", ("m", "rad"): "N·s/rad", ("rad", "rad"): "N·m·s/rad"},
             "I": {("m", "m"): "kg", ("m", "rad"): "kg·m/rad", ("rad", "rad"): "kg·m²/rad²"}}[kind]
    return np.array([[table[tuple(sorted((a, b)))] for b in units_q] for a in units_q])


def _joint_units(n: int, kinds, kind: str) -> np.ndarray:
    per = {"K": {"revolute": "N·m/rad", "prismatic": "N/m"},
           "C": {"revolute": "N·m·s/rad", "prismatic": "N·s/m"},
           "M": {"revolute": "kg·m²/rad²", "prismatic": "kg"}}[kind]
    if kinds is None or len(kinds) != n:
        return np.full((n, n), f"{per['revolute']} (revolute joints; {per['prismatic']} prismatic)")
    out = np.empty((n, n), dtype=object)
    for a in range(n):
        for b in range(n):
            if kinds[a] == kinds[b]:
                out[a, b] = per[kinds[a]]
            else:
                out[a, b] = {"K": "N/rad", "C": "N·s/rad", "M": "kg·m/rad"}[kind]
    return out.astype(str)


def _add_definite(group: Group, name: str, M: np.ndarray, units, description: str, labels, rtol: float) -> str:
    kind, rank = definiteness(M, rtol)
    group.add(name, M, units, f"{description}; {kind}", labels=labels)
    group.attrs[f"{name}_definiteness"] = kind
    group.attrs[f"{name}_rank"] = rank
    return kind


def analyze(spec, options: dict) -> Group:
    """Assemble I q̈ + C q̇ + K q = 0 from ``spec.sections["modal"]`` and solve it; returns ``/modal``."""
    model = spec.sections["modal"]
    eig_rtol = options.get("eigen_rtol", DEFAULT_EIGEN_RTOL)
    root_rtol = options.get("root_rtol", DEFAULT_ROOT_RTOL)
    planar = model.source == "planar"
    data = planar_model(model, spec) if planar else spatial_model(model, spec)
    K, C, I = data["K"], data["C"], data["I"]
    n = K.shape[-1]
    labels_q = POSE_LABELS if planar else SPATIAL_LABELS
    units_q = _units_q(planar)
    lab2 = (labels_q, labels_q)

    root = Group(description={
        "joints": "spatial grasp, joint stiffness and damping: K = G K_θ Gᵀ, C = G C_θ Gᵀ (eqs. 28, 36)",
        "contacts": "spatial grasp, contact stiffness and damping: K = W K_c Wᵀ, C = W C_c Wᵀ (eqs. 27, 35)",
        "series": "spatial grasp, series compliance: K = W (K_c⁻¹ + J K_q⁻¹ Jᵀ)⁻¹ Wᵀ, damping likewise",
        "planar": f"planar grasp, K = H of the {model.contact_model} analysis, C = joint damping through the "
                  "same reduction",
    }[model.source])
    root.attrs.update(source=model.source, degrees_of_freedom=n,
                      units_displacement=("x m, y m, ζ rad (object frame)" if planar else
                                          "φx, φy, φz rad; x, y, z m (object frame, origin at the centroid)"))
    if planar:
        root.attrs["contact_model"] = model.contact_model
        root.attrs["equilibrium"] = data["balanced"]
    mats = root.group("matrices", "the disturbance equation I q̈ + C q̇ + K q = 0 (eq. 45)")
    k_def = _add_definite(mats, "K", K, _pair_units(units_q, "K"), "stiffness", lab2, eig_rtol)
    c_def = _add_definite(mats, "C", C, _pair_units(units_q, "C"), "damping", lab2, eig_rtol)
    i_def = _add_definite(mats, "I", I, _pair_units(units_q, "I"), "inertia (eq. 37)", lab2, eig_rtol)
    mats.add("I_object", data["I_object"], _pair_units(units_q, "I"), "the object's inertia", labels=lab2)
    if data["I_fingers"] is not None:
        mats.add("I_fingers", data["I_fingers"], _pair_units(units_q, "I"),
                 "the finger links' inertia moving with the object (eq. 37)", labels=lab2)
    if i_def != "positive definite":
        raise NumericalError(f"the inertia matrix I is {i_def}: a modal analysis needs I positive definite "
                             "(give object.mass and object.inertia)", path="object")
    messages = []
    if not planar:
        _spatial_groups(root, model, data, messages, eig_rtol)
    else:
        _planar_groups(root, data)

    lam, P, Y = quadratic_eigen(I, C, K)
    pairs = pair_roots(lam, Y)
    order = pairs.reshape(-1)
    lam, P, Y = lam[order], P[:, order], Y[:, order]
    P = _fix_phase(P)
    root_labels = tuple(f"λ{i + 1}" for i in range(2 * n))
    eig = root.group("roots", "the 2n roots of det(I λ² + C λ + K) = 0 (eq. 49), in pairs (eq. 56)")
    eig.add("eigenvalues", lam, "1/s", "λ; pair p is roots 2p−1, 2p", labels=(root_labels,))
    shape_units = np.where(units_q == "m", "1/√kg", "rad/(m·√kg)")
    eig.add("mode_shapes", P, np.repeat(shape_units[:, None], 2 * n, axis=1),
            "column i: the modal column p_i of root i (eq. 48), scaled to pᴴ I p = 1 (a displacement "
            "is p times an amplitude in √kg·m), largest entry real > 0",
            labels=(labels_q, root_labels))
    rp = root_parameters(lam)
    eig.add("s", rp["s"], "1/s", "decay rate −Re λ", labels=(root_labels,))
    eig.add("omega_d", rp["omega_d"], "rad/s", "damped frequency |Im λ|", labels=(root_labels,))
    eig.add("omega_n", rp["omega_n"], "rad/s", "natural frequency |λ|", labels=(root_labels,))
    eig.add("zeta", rp["zeta"], "1", "damping ratio −Re λ/|λ| (nan for λ = 0)", labels=(root_labels,))
    eig.add("tau", rp["tau"], "s", "time constant 1/s (eq. 57 per root; inf for s = 0, < 0 growing)",
            labels=(root_labels,))

    lp = lam.reshape(n, 2)
    pp = pair_parameters(lp)
    weights = model.weights
    pair_labels = tuple(f"p{i + 1}" for i in range(n))
    pg = root.group("pairs", "eq. (56)–(59): λ_2p−1,2p = −s_p ± ω_p i; for a real (overdamped) pair s_p "
                    "is the mean and hides the slower root — see roots/s")
    pg.add("eigenvalues", lp, "1/s", "the two roots of each pair", labels=(pair_labels, ("a", "b")))
    pg.add("s", pp["s"], "1/s", "s_p = −(λ_2p−1 + λ_2p)/2 (eq. 58)", labels=(pair_labels,))
    pg.add("omega", pp["omega"], "rad/s", "ω_p (eq. 56)", labels=(pair_labels,))
    pg.add("tau", pp["tau"], "s", "τ_p = 1/s_p (eq. 57)", labels=(pair_labels,))
    pg.add("omega_n", pp["omega_n"], "rad/s", "√|λ_2p−1 λ_2p|", labels=(pair_labels,))
    pg.add("zeta", pp["zeta"], "1", "s_p / ω_n,p", labels=(pair_labels,))
    pg.add("weights", weights, "1", "ρ_p of eq. (59)", labels=(pair_labels,))
    F = float(objective(pp["s"], weights))
    pg.add("F", np.array(F), "1/s", "F = −Σ ρ_p s_p (eq. 59)")
    root.attrs["F"] = F

    classification, reason = energy_check(*classify(lam, I, C, K, root_rtol), stiffness_sign(K, eig_rtol))
    dissipation = "complete" if c_def == "positive definite" else "incomplete"
    root.attrs.update(
        classification=classification, asymptotically_stable=classification == "asymptotically stable",
        stiffness=k_def, dissipation=dissipation,
        dissipation_note=("C ≻ 0: complete dissipation; with K ≻ 0 the grasp is asymptotically stable (Sec. 4)"
                          if dissipation == "complete" else
                          f"C is {c_def}: incomplete dissipation alone does not decide asymptotic stability — "
                          "a mode decays unless its shape lies in the null space of C; the roots decide"),
        slowest_decay_rate=float(np.min(rp["s"])), root_tolerance=root_rtol)
    if messages:
        root.attrs["warnings"] = "; ".join(messages)

    if model.response is not None:
        r = model.response
        t = np.linspace(0.0, r.duration, r.samples)
        q, qd, method, cond = free_response(I, C, K, r.displacement, r.velocity, t, lam, P)
        rg = root.group("response", "free response from the initial conditions (eqs. 50–55)",
                        method=method, modal_condition=cond)
        rg.add("t", t, "s", "time axis")
        rg.add("q", q, np.broadcast_to(units_q, q.shape), "q(t): row i at t[i]", labels=(None, labels_q))
        rg.add("qdot", qd, np.broadcast_to(np.char.add(units_q, "/s"), qd.shape), "q̇(t)", labels=(None, labels_q))
        rg.add("q0", r.displacement, units_q, "q(0)", labels=(labels_q,))
        rg.add("qdot0", r.velocity, np.char.add(units_q, "/s"), "q̇(0)", labels=(labels_q,))
    summary_attrs = "stiffness, dissipation, dissipation_note, slowest_decay_rate, F"
    if not planar:
        summary_attrs += ", rank_W, rank_J, rank_G"
    if messages:
        summary_attrs += ", warnings"
    root.attrs.update(
        summary="matrices/K, matrices/C, roots/eigenvalues, pairs/s, pairs/tau, pairs/omega_n, pairs/zeta",
        summary_attrs=summary_attrs)
    Verdict(verdict=headline(classification, reason), stable=classification == "asymptotically stable",
            margin=float(signed_margin(root.attrs["slowest_decay_rate"], classification == "asymptotically stable")),
            margin_name=MARGIN_NAME, margin_units="1/s",
            reason=f"{headline(classification, '')}{reason}" if classification != "asymptotically stable"
            else f"asymptotically stable: every root decays, the slowest at s_min = "
                 f"{root.attrs['slowest_decay_rate']:.3g} 1/s (τ = {1 / root.attrs['slowest_decay_rate']:.3g} s)"
            ).write(root)
    return root


MARGIN_NAME = "slowest decay rate s_min"  # > 0 exactly where asymptotically stable; clipped to ≤ 0 elsewhere (verdict.signed_margin)


def headline(classification: str, reason: str) -> str:
    """The verdict of one system: "asymptotically stable", "marginally stable: …" (no root grows,
    but one never decays: Lyapunov-stable, not asymptotically) or "unstable: …".

    >>> headline("stable", "undamped mode 2")
    'marginally stable: undamped mode 2'
    """
    if classification == "asymptotically stable":
        return classification
    word = "marginally stable" if classification == "stable" else classification
    return f"{word}: {reason}"


def _fix_phase(P: np.ndarray) -> np.ndarray:
    """Each column scaled by a unit complex number so that its largest-magnitude entry is real
    and positive (deterministic mode shapes)."""
    idx = np.argmax(np.abs(P), axis=0)
    pivot = P[idx, np.arange(P.shape[1])]
    return P * (np.abs(pivot) / np.where(pivot == 0, 1.0, pivot))


def _spatial_groups(root: Group, model, data: dict, messages: list, rtol: float) -> None:
    h = data["hand"]
    W = data["W"]
    k = W.shape[-1] // 3
    g = root.group("grasp", "grasp matrix, hand Jacobian and grasp map (eqs. 3, 6, 17)")
    contact_labels = tuple(f"{c}{ax}" for c in _contact_names(model, k) for ax in "xyz")
    W_units = np.array([["m"] * (3 * k)] * 3 + [["1"] * (3 * k)] * 3)
    g.add("W", W, W_units, "grasp matrix [[P_i×]; E_3] (eq. 3)", labels=(SPATIAL_LABELS, contact_labels))
    rank_W = numerical_rank(W)
    root.attrs["rank_W"] = rank_W
    if rank_W < 6:
        messages.append(f"W has rank {rank_W} < 6: the contacts cannot resist every wrench "
                        "(contact points on one line?), K = W K_c Wᵀ is singular")
    kinds = _joint_kinds(model)
    if "J" in data:
        J = data["J"]
        nj = J.shape[-1]
        joint_labels = tuple(f"θ{j + 1}" for j in range(nj))
        ju = np.array([["m/rad" if (kinds is None or kinds[j] == "revolute") else "1" for j in range(nj)]] * (3 * k))
        g.add("J", J, ju, "hand Jacobian: contact velocities (object frame) from joint rates (eqs. 6, 8)",
              labels=(contact_labels, joint_labels))
        G = data["G"]
        gu = np.array([["rad" if (kinds is None or kinds[j] == "revolute") else "m" for j in range(nj)]] * 3
                      + [["rad/m" if (kinds is None or kinds[j] == "revolute") else "1" for j in range(nj)]] * 3)
        variant = ("W J⁺ᵀ (eq. 17)" if model.grasp_map == "theory" else
                   "W J⁺ — the PRINTED variant of Sec. 12 (a reproduction aid; contradicts eq. 17)")
        g.add("G", G, gu, f"grasp map G = {variant}", labels=(SPATIAL_LABELS, joint_labels))
        g.attrs["grasp_map"] = model.grasp_map
        rank_J, rank_G = numerical_rank(J), numerical_rank(G)
        root.attrs.update(rank_J=rank_J, rank_G=rank_G)
        if rank_J < min(J.shape):
            messages.append(f"J has rank {rank_J} < {min(J.shape)} (a singular finger configuration or too few "
                            "joints): J⁺ is the pseudo-inverse")
        elif J.shape[0] > J.shape[1]:
            messages.append(f"J has fewer columns ({J.shape[1]}) than contact coordinates ({J.shape[0]}): "
                            "the joints cannot move every contact freely, J⁺ is the pseudo-inverse")
        if rank_G < 6:
            messages.append(f"G has rank {rank_G} < 6: the joints cannot resist every object displacement — "
                            f"{6 - rank_G} direction(s) of q in the null space of Gᵀ meet no joint stiffness"
                            + (", so K = G K_θ Gᵀ is singular" if model.source == "joints" else ""))
            g.attrs["rank_deficiency"] = messages[-1]
    if "M_theta" in data:
        g.add("M_theta", data["M_theta"], _joint_units(data["M_theta"].shape[-1], kinds, "M"),
              "joint-space inertia of the finger links (eq. 37); I_fingers = G M_θ Gᵀ")
    src = root.group("sources", "the joint- and contact-space matrices used")
    for key, desc, kind in (("K_theta", "joint stiffness K_θ (eq. 26)", "K"),
                            ("C_theta", "joint damping C_θ (eq. 34)", "C")):
        if key in h:
            src.add(key, h[key], _joint_units(h[key].shape[-1], kinds, kind), desc)
    for key, desc, unit in (("K_c", "contact stiffness K_c (eq. 25)", "N/m"),
                            ("C_c", "contact damping C_c (eq. 33)", "N·s/m")):
        if key in h:
            src.add(key, h[key], unit, desc, labels=(contact_labels, contact_labels))
    if "contact_series_stiffness" in data:
        src.add("contact_series_stiffness", data["contact_series_stiffness"], "N/m",
                "per contact (K_c,i⁻¹ + J_i K_q,i⁻¹ J_iᵀ)⁻¹ in the object frame")


def _planar_groups(root: Group, data: dict) -> None:
    root.group("grasp", "planar grasp wrench").add("wrench", data["wrench"], np.array(["N", "N", "N·m"]),
                                                  "G = G_o + Σ G_i (eq. 56a)", labels=(POSE_LABELS,))
    fingers = root.group("fingers", "per finger")
    for p in data["fingers"]:
        f = p["finger"]
        g = fingers.group(p["name"], f"finger {p['name']!r}")
        joint_labels = tuple(f"q{j + 1}" for j in range(len(f.joints)))
        q_u = ["m" if j.kind == "prismatic" else "rad" for j in f.joints]
        g.add("stiffness", p["H"], stiffness_units(), "H_i (the sliding/rolling finger stiffness)",
              labels=(POSE_LABELS, POSE_LABELS))
        g.add("dq_de", p["dq_de"], np.array([[("1" if a == b else f"{a}/{b}") for b in POSE_UNITS] for a in q_u]),
              "∂q/∂ε along the reduced motion (the b_s,j rows)", labels=(joint_labels, POSE_LABELS))
        g.add("joint_damping", np.array([j.damping for j in f.joints]),
              np.array(["N·s/m" if j.kind == "prismatic" else "N·m·s/rad" for j in f.joints]),
              "joint damping gains", labels=(joint_labels,))
        g.add("damping", p["C"], _pair_units(POSE_UNITS, "C"), "C_i = (∂q/∂ε)ᵀ C_θ (∂q/∂ε)",
              labels=(POSE_LABELS, POSE_LABELS))
        if p["I"] is not None:
            g.add("inertia", p["I"], _pair_units(POSE_UNITS, "I"), "link point masses moving with ε (eq. 37)",
                  labels=(POSE_LABELS, POSE_LABELS))


def _contact_names(model, k: int) -> list[str]:
    if model.contacts and len(model.contacts) == k:
        return [c.name for c in model.contacts]
    return [str(i + 1) for i in range(k)]


def _joint_kinds(model) -> tuple[str, ...] | None:
    if model.jacobian is None and model.contacts and all(c.finger is not None for c in model.contacts):
        return tuple(kd for c in model.contacts for kd in c.finger.kinds)
    return model.joint_kinds


# --------------------------------------------------------------------------------------------
# Sweeps (graspcli/sweep.py): analyze()'s figures at P points as stacked arrays
#
# The hook varies the leaf values that enter K, C and I — joint and contact stiffness and
# damping, link masses, joint-space inertia, the object's mass and inertia, and (source
# planar) the planar section's curvatures, contact forces and joint gains — with the geometry
# (W, J, G, the planar chains) fixed. The spec builder's checks on those leaves are repeated
# per point ("invalid"), a breakdown per point is "failed". Any other field returns None and
# sweep.py evaluates point by point.

def pair_roots_batched(lam, Y) -> tuple[np.ndarray, np.ndarray]:
    """:func:`pair_roots` on a stack of systems: the same pairs in the same order.

    ``lam`` (B, 2n), ``Y`` (B, n, 2n) as from :func:`quadratic_eigen`. Returns the pair indices
    (B, n, 2) and a mask (B,) of the systems whose roots pair up (where it is False,
    :func:`pair_roots` raises NumericalError). Ties are broken as there: by position after a
    stable sort on the same keys.
    """
    lam = np.asarray(lam, complex)
    B, m = lam.shape
    n = m // 2
    rows = np.arange(B)
    re, im = lam.real, lam.imag
    free = np.ones((B, m), bool)
    first = np.zeros((B, n), int)
    second = np.zeros((B, n), int)
    count = np.zeros(B, int)
    ok = np.ones(B, bool)
    # complex roots, Im λ > 0 in order of (−Im λ, Re λ), each with the nearest free conjugate
    by_imag = np.lexsort((re, -im), axis=-1)
    for t in range(m):
        a = by_imag[:, t]
        active = im[rows, a] > 0
        if not np.any(active):
            break
        cand = free & (im < 0)
        dist = np.where(cand, np.abs(lam - np.conj(lam[rows, a])[:, None]), np.inf)
        b = np.argmin(dist, axis=-1)
        ok &= ~active | np.isfinite(dist[rows, b])
        slot = np.minimum(count, n - 1)
        first[rows, slot] = np.where(active, a, first[rows, slot])
        second[rows, slot] = np.where(active, b, second[rows, slot])
        free[rows, a] &= ~active
        free[rows, b] &= ~active
        count += active
    # real roots, by descending Re λ, greedily by the alignment of their mass-normalised shapes
    n_real = free.sum(axis=-1)
    ok &= n_real % 2 == 0
    by_real = np.lexsort((-re, ~free), axis=-1)  # the free roots first, as sorted(free, key=−Re)
    Yr = np.take_along_axis(Y, by_real[:, None, :], axis=-1)
    align = np.abs(np.swapaxes(Yr.conj(), -1, -2) @ Yr)
    pos = np.arange(m)
    left = pos[None, :] < n_real[:, None]  # positions in by_real still to pair
    align[:, pos, pos] = -1.0
    for _ in range(n):
        active = left.sum(axis=-1) >= 2
        if not np.any(active):
            break
        masked = np.where(left[:, :, None] & left[:, None, :], align, -np.inf)
        i, j = np.divmod(np.argmax(masked.reshape(B, m * m), axis=-1), m)
        a, b = by_real[rows, i], by_real[rows, j]
        a, b = np.where(re[rows, b] > re[rows, a], b, a), np.where(re[rows, b] > re[rows, a], a, b)
        slot = np.minimum(count, n - 1)
        first[rows, slot] = np.where(active, a, first[rows, slot])
        second[rows, slot] = np.where(active, b, second[rows, slot])
        left[rows, i] &= ~active
        left[rows, j] &= ~active
        count += active
    la, lb = lam[rows[:, None], first], lam[rows[:, None], second]
    order = np.lexsort((-(la + lb).real, np.sqrt(np.abs(la * lb))), axis=-1)
    pairs = np.stack([np.take_along_axis(first, order, -1), np.take_along_axis(second, order, -1)], axis=-1)
    return pairs, ok & (count == n)


def classify_batched(lam, I, C, K, rtol: float = DEFAULT_ROOT_RTOL) -> tuple[np.ndarray, np.ndarray]:
    """:func:`classify` on a stack of systems: (B,) classifications and the verdicts analyze()
    gives ("asymptotically stable", or "<classification>: <reason>" with classify's reason).

    ``lam`` (B, 2n) the roots (in analyze's pair order: the reasons name the first root of
    the kind found), I, C, K (B, n, n). Roots on the imaginary axis are grouped and tested as
    there — clusters of nearby roots by ascending Im λ, the zero roots first; a cluster is
    defective when the null space of Q(μ) = μ² E + μ C̃ + K̃ (mass-normalised) at its centre
    is smaller than the cluster — with one stacked SVD over every cluster of every system.
    """
    lam = np.asarray(lam, complex)
    B, m = lam.shape
    mag = np.abs(lam)
    zero_tol = np.maximum(rtol * np.max(mag, axis=-1, initial=0.0), np.finfo(float).tiny)
    axis = (np.abs(lam.real) <= rtol * mag) | (mag <= zero_tol[:, None])
    growing = (lam.real > 0) & ~axis
    grows = np.any(growing, axis=-1)
    settles = ~grows & np.any(axis, axis=-1)
    kind = np.where(grows, "unstable", np.where(settles, "stable", "asymptotically stable")).astype(object)
    verdict = kind.copy()
    worst = np.argmax(np.where(growing, lam.real, -np.inf), axis=-1)
    for b in np.flatnonzero(grows):
        verdict[b] = "unstable: " + _growing_reason(lam[b, worst[b]])
    sel = np.flatnonzero(settles)
    if sel.size == 0:
        return kind, verdict
    L, on, tol = lam[sel], axis[sel], zero_tol[sel]
    S = sel.size
    n = K.shape[-1]
    _, Ct, Kt = mass_normalised(I[sel], C[sel], K[sel])
    c_norm = np.linalg.norm(Ct, 2, axis=(-2, -1))
    k_norm = np.linalg.norm(Kt, 2, axis=(-2, -1))
    zero = on & (np.abs(L) <= tol[:, None])
    # the non-zero axis roots by ascending Im λ; a root joins the previous one's cluster when
    # within 10·rtol·|λ| of it, and a cluster's spread ρ is set by its first root
    ranked = np.argsort(np.where(on & ~zero, L.imag, np.inf), axis=-1, kind="stable")
    Ls = np.take_along_axis(L, ranked, -1)
    member = np.take_along_axis(on & ~zero, ranked, -1)
    near = np.abs(Ls - np.roll(Ls, 1, axis=-1)) <= 10 * rtol * np.abs(Ls)
    near[:, 0] = False
    start = member & ~near
    cluster = np.cumsum(start, axis=-1) - 1
    # column 0: the zero cluster; columns 1…m: the others in order
    onehot = member[:, :, None] & (cluster[:, :, None] == np.arange(m))  # (S, roots, clusters)
    size = np.concatenate([zero.sum(-1)[:, None], onehot.sum(axis=1)], axis=-1)
    imag_sum = np.where(onehot, Ls.imag[:, :, None], 0.0).sum(axis=1)
    mu = np.concatenate([np.zeros((S, 1)), imag_sum / np.maximum(size[:, 1:], 1)], axis=-1) * 1j
    first = np.where(onehot & start[:, :, None], np.abs(Ls)[:, :, None], 0.0).sum(axis=1)
    rho = np.concatenate([tol[:, None], 10 * rtol * first], axis=-1)
    s_i, c_i = np.nonzero(size > 0)
    mu_k = mu[s_i, c_i]
    Q = mu_k[:, None, None] * mu_k[:, None, None] * np.eye(n) + mu_k[:, None, None] * Ct[s_i] + Kt[s_i]
    sv = np.linalg.svd(Q, compute_uv=False)
    a_mu, r = np.abs(mu_k), rho[s_i, c_i]
    null_tol = (10 * r * (2 * a_mu + c_norm[s_i] + r)
                + 100 * np.finfo(float).eps * (a_mu ** 2 + a_mu * c_norm[s_i] + k_norm[s_i]))
    shapes = np.zeros((S, m + 1), int)
    shapes[s_i, c_i] = np.sum(sv <= null_tol[:, None], axis=-1)
    defective = (size > 0) & (shapes < size)
    bad = np.argmax(defective, axis=-1)
    for k, b in enumerate(sel):
        c = bad[k]
        if defective[k, c]:
            kind[b] = "unstable"
            verdict[b] = "unstable: " + _defective_reason(mu[k, c], int(size[k, c]), int(shapes[k, c]), c == 0)
        else:
            verdict[b] = "stable: " + _semisimple_reason(int(size[k, 1:].sum()), int(size[k, 0]))
    return kind, verdict


def positive_definite(M, rtol: float = DEFAULT_EIGEN_RTOL) -> np.ndarray:
    """Whether :func:`definiteness` calls each matrix of a stack "positive definite", ``(...)``."""
    lam = np.linalg.eigvalsh(equilibrate(M))
    scale = np.max(np.abs(lam), axis=-1)
    return (scale > 0) & np.all(lam > (rtol * scale)[..., None], axis=-1)


def sweep_figures(I, C, K, usable, eig_rtol: float = DEFAULT_EIGEN_RTOL, root_rtol: float = DEFAULT_ROOT_RTOL):
    """What :func:`analyze` reports at each of P systems I q̈ + C q̇ + K q = 0 (..., n, n):
    verdict (str; "failed" where analyze raises NumericalError, "" where not ``usable``),
    stable, margin = slowest decay rate (1/s), the 2n roots in analyze's pair order (1/s; NaN
    where not computed; None if none is) and why a point failed ("" elsewhere). Returns None
    when the stacked eigen solve breaks down.
    """
    usable = np.asarray(usable, bool)
    P = usable.shape[0]
    n = K.shape[-1]
    shape = (P, n, n)
    I, C, K = (np.broadcast_to(M, shape) for M in (I, C, K))
    verdict = np.full(P, "", dtype=object)
    why = np.full(P, "", dtype=object)
    stable = np.zeros(P, bool)
    margin = np.full(P, np.nan)
    idx = np.flatnonzero(usable)
    finite = np.all(np.isfinite(I[idx]) & np.isfinite(C[idx]) & np.isfinite(K[idx]), axis=(-2, -1))
    verdict[idx[~finite]], why[idx[~finite]] = "failed", "K, C or I has non-finite entries"
    idx = idx[finite]
    pd = positive_definite(I[idx], eig_rtol) if idx.size else np.zeros(0, bool)
    verdict[idx[~pd]], why[idx[~pd]] = "failed", "the inertia matrix I is not positive definite"
    idx = idx[pd]
    if idx.size == 0:
        return verdict.astype(str), stable, margin, None, why.astype(str)
    try:
        lam, _, Y = quadratic_eigen(I[idx], C[idx], K[idx])
    except (NumericalError, np.linalg.LinAlgError):
        return None
    pairs, paired = pair_roots_batched(lam, Y)
    verdict[idx[~paired]], why[idx[~paired]] = "failed", "the roots of eq. (49) do not pair up"
    lam = np.take_along_axis(lam, pairs.reshape(len(idx), 2 * n), axis=-1)[paired]
    idx = idx[paired]
    roots = np.full((P, 2 * n), np.nan, dtype=lam.dtype)
    roots[idx] = lam
    kind, said = classify_batched(lam, I[idx], C[idx], K[idx], root_rtol)
    kind, said = energy_check_batched(kind, said, stiffness_sign(K[idx], eig_rtol))
    verdict[idx] = np.where(kind == "stable", np.char.add("marginally ", said.astype(str)), said)
    stable[idx] = kind == "asymptotically stable"
    # round-off leaves axis roots with Re λ ≈ −1e-13: clipped, so margin > 0 exactly where stable
    margin[idx] = signed_margin(np.min(-lam.real, axis=-1), stable[idx])
    return verdict.astype(str), stable, margin, roots, why.astype(str)


def sweep(spec, options: dict, overrides: dict):
    """Vectorized figures over swept stiffness, damping, mass and inertia leaves (None:
    evaluate point by point). ``overrides`` maps concrete field paths to (P,) values."""
    from graspcli.sweep import SweepFigures

    model = spec.sections[SECTION]
    n_points = len(next(iter(overrides.values())))
    overrides = {path: np.asarray(v, float) for path, v in overrides.items()}
    if any(path.startswith("object.") for path in overrides) and not set(spec.sections) <= {SECTION, "planar"}:
        return None  # the object fields are checked by the other sections' builders too
    build = _planar_sweep_system if model.source == "planar" else _spatial_sweep_system
    with np.errstate(all="ignore"):  # what invalid points compute is discarded
        try:
            system = build(spec, model, overrides, n_points)
        except NumericalError:  # a breakdown the stacked kernels do not localise to points
            return None
        if system is None:
            return None
        I, C, K, checks = system
        invalid = checks.messages != ""
        failed = ~invalid & (checks.failures != "")
        got = sweep_figures(I, C, K, ~invalid & ~failed, options.get("eigen_rtol", DEFAULT_EIGEN_RTOL),
                            options.get("root_rtol", DEFAULT_ROOT_RTOL))
    if got is None:
        return None
    verdict, stable, margin, roots, why = got
    verdict = np.where(invalid, "invalid", np.where(failed, "failed", verdict)).astype(str)
    why = np.where(invalid, checks.messages, np.where(failed, checks.failures, why)).astype(str)
    return SweepFigures(verdict=verdict, stable=stable & ~invalid & ~failed, margin=margin, eigenvalues=roots,
                        margin_name=MARGIN_NAME, margin_units="1/s", eigen_units="1/s",
                        messages=why)


@functools.lru_cache(maxsize=8)
def _written(text: str, source: str) -> dict:
    """The spec data as written (before building): which form a matrix was given in and which
    joints take joint_defaults decide what a swept leaf changes. Read-only."""
    from graspcli.spec.load import parse_yaml

    return parse_yaml(text, source).data


_INDEX = re.compile(r"\[(\d+)\]")


class _Leaves:
    """Batched copies (P, ...) of model leaf arrays with the swept values written in; per
    point the first spec-builder check it fails (``messages``, "" if none) and any numerical
    breakdown found while assembling (``failures``)."""

    def __init__(self, n_points: int):
        self.n = n_points
        self.arrays: dict = {}
        self.messages = np.full(n_points, "", dtype=object)
        self.failures = np.full(n_points, "", dtype=object)
        self.whole: set = set()
        self.entries: set = set()
        self.definite: dict = {}  # key → (kind "pd" | "psd", field path): eigenvalue checks at the end

    def reject(self, bad, why: str) -> None:
        bad = np.broadcast_to(bad, (self.n,))
        self.messages[bad & (self.messages == "")] = why

    def array(self, key, base) -> np.ndarray:
        if key not in self.arrays:
            base = np.asarray(base, float)
            self.arrays[key] = np.broadcast_to(base, (self.n,) + base.shape).copy()
        return self.arrays[key]

    def bound(self, values, strict: bool, path: str) -> None:
        self.reject(~((values > 0) if strict else (values >= 0)), f"{path}: must be {'>' if strict else '>='} 0")

    def diagonal(self, key, base, j: int, values) -> bool:
        """A per-joint value: diagonal entry j of the finger's (diagonal) matrix."""
        if base is None or j >= np.shape(base)[-1] or key in self.whole:
            return False
        self.array(key, base)[:, j, j] = values
        self.entries.add(key)
        return True

    def square(self, key, base, written, suffix: str, values, path: str, *, pd: bool = False,
               psd: bool = False) -> bool:
        """One swept entry of a "diagonal or full" matrix field (spec/modal.py square_matrix):
        the whole field (a number: that times E), an entry of the diagonal list, or a diagonal
        entry of the full matrix (then the builder's eigenvalue test). False for what the hook
        does not vectorize: off-diagonal entries (the symmetry check), a change of form."""
        if base is None or written is None:
            return False
        n = np.shape(base)[-1]
        idx = [int(i) for i in _INDEX.findall(suffix)]
        if not idx:
            if key in self.whole or key in self.entries:
                return False
            self.array(key, base)[...] = values[:, None, None] * np.eye(n)
            self.whole.add(key)
            self.bound(values, pd, path)
            return True
        if key in self.whole or not isinstance(written, list) or any(i >= n for i in idx):
            return False
        rows = [isinstance(v, list) for v in written]
        if len(idx) == 1 and not any(rows):
            self.bound(values, pd, path)
        elif len(idx) == 2 and all(rows) and idx[0] == idx[1]:
            if pd or (psd and key not in self.definite):
                self.definite[key] = ("pd" if pd else "psd", path[:len(path) - len(suffix)])
        else:
            return False
        self.array(key, base)[:, idx[0], idx[0]] = values
        self.entries.add(key)
        return True

    def check_definite(self) -> None:
        """The builder's eigenvalue tests of the swept full matrices: smallest eigenvalue > 0
        ("pd"), ≥ −1e-12·max|M| ("psd")."""
        for key, (kind, path) in self.definite.items():
            M = self.arrays[key]
            low = np.linalg.eigvalsh(M)[..., 0]
            if kind == "pd":
                self.reject(~(low > 0), f"{path}: the matrix must be positive definite")
            self.reject(low < -1e-12 * np.max(np.abs(M), axis=(-2, -1)),
                        f"{path}: the matrix must be positive semidefinite")


_SPATIAL_FIELD = re.compile(
    r"^modal\.(?:contacts\[(?P<c>\d+)\]\.(?:"
    r"finger\.joints\[(?P<j>\d+)\]\.(?P<joint>stiffness|damping|mass)"
    r"|finger\.joint_defaults\.(?P<default>stiffness|damping)"
    r"|finger\.joint_(?P<fsq>stiffness|damping|inertia)(?P<fidx>(?:\[\d+\])*)"
    r"|(?P<csq>stiffness|damping)(?P<cidx>(?:\[\d+\])*))"
    r"|(?P<hsq>joint_stiffness|joint_damping|joint_inertia|contact_stiffness|contact_damping)"
    r"(?P<hidx>(?:\[\d+\])*))$")
_OBJECT_FIELD = re.compile(r"^object\.(?:(?P<mass>mass)|inertia(?P<idx>(?:\[\d+\])*))$")


def _object_leaves(spec, leaves: _Leaves, path: str, values, planar: bool) -> bool:
    """object.mass (> 0) and object.inertia: the number about z (planar, > 0) or a diagonal
    entry of the 3 × 3 tensor (spatial; symmetric and positive definite, see
    :func:`_swept_body`)."""
    m = _OBJECT_FIELD.match(path)
    if m is None:
        return False
    body = spec.object
    if m["mass"]:
        leaves.array("mass", body.mass)[:] = values
        leaves.bound(values, True, path)
        return True
    idx = [int(i) for i in _INDEX.findall(m["idx"])]
    if planar:
        if idx or body.inertia is None or np.ndim(body.inertia) != 0:
            return False
        leaves.array("inertia", body.inertia)[:] = values
        leaves.bound(values, True, path)
        return True
    if len(idx) != 2 or idx[0] != idx[1] or idx[0] > 2 or np.shape(body.inertia) != (3, 3):
        return False
    leaves.array("inertia", body.inertia)[:, idx[0], idx[0]] = values
    return True


def _swept_body(spec, leaves: _Leaves):
    """The object body with the swept mass and inertia (and the spatial builder's checks of
    the inertia tensor: symmetric, positive definite)."""
    import dataclasses

    body = spec.object
    if "inertia" in leaves.arrays and np.ndim(body.inertia) == 2:
        J = leaves.arrays["inertia"]
        scale = np.max(np.abs(J), axis=(-2, -1))
        symmetric = np.all(np.abs(J - np.swapaxes(J, -1, -2)) <= 1e-12 * scale[:, None, None], axis=(-2, -1))
        leaves.reject(~symmetric, "object.inertia: the inertia tensor must be symmetric")
        lam = np.linalg.eigvalsh(J)
        leaves.reject(~(lam[:, 0] > 1e-12 * np.maximum(lam[:, -1], 0.0)),
                      "object.inertia: the inertia tensor is singular or not positive definite")
    return dataclasses.replace(body, mass=leaves.arrays.get("mass", body.mass),
                               inertia=leaves.arrays.get("inertia", body.inertia))


def _defaults_first(overrides: dict) -> list[str]:
    # a joint given its own value by another swept field keeps it over joint_defaults
    return sorted(overrides, key=lambda p: ".joint_defaults." not in p)


def _spatial_sweep_system(spec, model, overrides: dict, n_points: int):
    """I, C, K (P, 6, 6) of the spatial sources with the swept leaves, and the checks (_Leaves);
    None when a field is not one the hook vectorizes."""
    import dataclasses

    wm = _written(spec.text, spec.source).get(SECTION, {})
    leaves = _Leaves(n_points)
    series = model.source == "series"
    contacts = model.contacts
    for path in _defaults_first(overrides):
        values = overrides[path]
        if path.startswith("object."):
            if not _object_leaves(spec, leaves, path, values, planar=False):
                return None
            continue
        m = _SPATIAL_FIELD.match(path)
        if m is None:
            return None
        if m["hsq"]:
            key = m["hsq"]
            if not leaves.square(("hand", key), getattr(model, key), wm.get(key), m["hidx"], values, path,
                                 pd=series and key in ("joint_stiffness", "contact_stiffness"),
                                 psd=key in ("joint_damping", "joint_inertia", "contact_damping")):
                return None
            continue
        c = int(m["c"])
        if c >= len(contacts):
            return None
        contact, wc = contacts[c], wm.get("contacts", [])[c]
        if m["csq"]:
            key = m["csq"]
            if not leaves.square(("contact", c, key), getattr(contact, key), wc.get(key), m["cidx"], values, path,
                                 pd=series and key == "stiffness", psd=key == "damping"):
                return None
            continue
        finger, wf = contact.finger, wc.get("finger", {})
        if finger is None:
            return None
        if m["fsq"]:
            attr = m["fsq"]
            if not leaves.square(("finger", c, attr), getattr(finger, attr), wf.get(f"joint_{attr}"), m["fidx"],
                                 values, path, psd=attr != "stiffness"):
                return None
            continue
        if finger.dh is None:
            return None
        attr = m["joint"] or m["default"]
        leaves.bound(values, False, path)
        if attr == "mass":
            j = int(m["j"])
            if finger.inertia is not None or j >= finger.n_joints:
                return None  # joint_inertia given: link masses would be a second source of M_θ
            leaves.array(("finger", c, "link_masses"), finger.link_masses)[:, j] = values
            continue
        if f"joint_{attr}" in wf:
            return None  # per-joint values beside the finger's matrix: an input error
        joints = [int(m["j"])] if m["joint"] else [j for j, jd in enumerate(wf.get("joints", [])) if attr not in jd]
        for j in joints:
            if not leaves.diagonal(("finger", c, attr), getattr(finger, attr), j, values):
                return None
    if series:  # the series model inverts K_c and K_q: both positive definite
        for key in leaves.arrays:
            if key[0] in ("finger", "contact") and key[2] == "stiffness":
                where = f"{SECTION}.contacts[{key[1]}]" + (".finger" if key[0] == "finger" else ".stiffness")
                leaves.definite[key] = ("pd", where)
    leaves.check_definite()
    body = _swept_body(spec, leaves)

    swept: dict = {}
    for key, A in leaves.arrays.items():
        if key[0] in ("finger", "contact"):
            swept.setdefault(key[:2], {})[key[2]] = A
    new_contacts = []
    for c, contact in enumerate(contacts):
        changes = dict(swept.get(("contact", c), {}))
        if ("finger", c) in swept:
            changes["finger"] = dataclasses.replace(contact.finger, **swept[("finger", c)])
        new_contacts.append(dataclasses.replace(contact, **changes) if changes else contact)
    hand = {key[1]: A for key, A in leaves.arrays.items() if key[0] == "hand"}
    data = spatial_model(dataclasses.replace(model, contacts=tuple(new_contacts), **hand),
                         dataclasses.replace(spec, object=body))
    return data["I"], data["C"], data["K"], leaves


_PLANAR_FIELD = re.compile(r"^planar\.fingers\[(?P<i>\d+)\]\.(?:contact\.(?P<contact>kappa_object|kappa_finger|"
                           r"normal_force|tangential_force)|joints\[(?P<j>\d+)\]\.(?P<joint>stiffness|damping|mass)"
                           r"|joint_defaults\.(?P<default>stiffness|damping|mass))$")


def _planar_sweep_system(spec, model, overrides: dict, n_points: int):
    """I, C, K (P, 3, 3) of the planar source with the swept leaves, as :func:`planar_model`
    assembles them, and the checks (_Leaves: the planar and modal builders', the equilibrium,
    a singular internal stiffness U_tt); None when a field is not one the hook vectorizes."""
    import dataclasses

    from graspcli import kinematics as kin
    from graspcli.analyzers import planar as pl
    from graspcli.analyzers.planar_sweep import batched_inputs

    grasp = spec.planar
    written = _written(spec.text, spec.source).get("planar", {}).get("fingers", [])
    leaves = _Leaves(n_points)
    stacked = {}  # the fields planar_sweep.batched_inputs stacks: curvatures, forces, stiffness
    gains = {}  # (finger, "damping" | "mass") → (P, N)
    for path in _defaults_first(overrides):
        values = overrides[path]
        if path.startswith("object."):
            if not _object_leaves(spec, leaves, path, values, planar=True):
                return None
            continue
        m = _PLANAR_FIELD.match(path)
        if m is None or int(m["i"]) >= len(grasp.fingers):
            return None
        i = int(m["i"])
        finger = grasp.fingers[i]
        if m["contact"]:
            stacked[path] = values
            continue
        attr = m["joint"] or m["default"]
        leaves.bound(values, attr == "stiffness", path)  # the schema's: stiffness > 0, damping, mass >= 0
        joints = [int(m["j"])] if m["joint"] else [j for j, jd in enumerate(written[i].get("joints", []))
                                                   if attr not in jd]
        if any(j >= len(finger.joints) for j in joints):
            return None
        for j in joints:
            if attr == "stiffness":
                stacked[f"planar.fingers[{i}].joints[{j}].stiffness"] = values
            else:
                base = np.array([getattr(jt, attr) for jt in finger.joints])
                gains.setdefault((i, attr), np.broadcast_to(base, (n_points, base.size)).copy())[:, j] = values
    inputs = batched_inputs(spec, stacked)
    if inputs is None:
        return None
    gravity = np.asarray(spec.gravity, float)[:2]
    frames = [kin.chain_frames(f.base, [jt.fixed for jt in f.joints]) for f in grasp.fingers]
    coms = [np.stack([jt.com for jt in f.joints]) for f in grasp.fingers]
    for i, fi in enumerate(inputs):
        if (i, "mass") in gains and np.any(gravity):
            # the link weights' τ_g and S_g (Appendix B.1) are linear in the masses
            masses = gains[(i, "mass")]
            tau, S_g = 0.0, 0.0
            for j, unit in enumerate(np.eye(fi.n_joints)):
                t_j, s_j = pl.gravity_joint_terms(frames[i], unit, coms[i], gravity, fi.prismatic)
                tau = tau + masses[:, j, None] * t_j
                S_g = S_g + masses[:, j, None, None] * s_j
            inputs[i] = dataclasses.replace(fi, tau_g=tau, S_g=S_g)
    for i, fi in enumerate(inputs):
        where = f"planar.fingers[{i}]"
        leaves.reject(~(fi.kappa_o + fi.kappa_f > 0), f"{where}.contact: kappa_object + kappa_finger must be > 0")
        leaves.reject(~(fi.w[..., 0] < 0), f"{where}.contact.normal_force: must be > 0")
        leaves.reject(~np.all(fi.stiffness > 0, axis=-1), f"{where}.joints: stiffness must be > 0")
        if model.contact_model == "sliding":
            leaves.reject(fi.w[..., 1] != 0.0, f"{where}.contact.tangential_force: frictionless sliding contact "
                          "carries no tangential force (eq. 35)")
    body = _swept_body(spec, leaves)
    # planar.full_hessian takes its batch shape from J, w and κ, not from the joint gains or S_g:
    # κ_o with the sweep's shape lets swept joint gains alone stack too
    inputs = [dataclasses.replace(fi, kappa_o=np.broadcast_to(fi.kappa_o, (n_points,))) for fi in inputs]
    reds = [pl.reduce_finger(fi, model.contact_model, strict=False) for fi in inputs]
    weight = np.asarray(body.mass, float)
    K = pl.grasp_stiffness(weight[..., None, None] * pl.object_stiffness(1.0, grasp.object_pose, spec.gravity,
                                                                         grasp.object_com), reds)
    singular = ~np.all(np.isfinite(K), axis=(-2, -1))
    leaves.failures[singular] = f"a finger's internal {model.contact_model} stiffness U_tt is singular"
    # planar_model checks the equilibrium after the reduction: a breakdown there comes first
    G_o = weight[..., None] * pl.object_wrench(1.0, grasp.object_pose, spec.gravity, grasp.object_com)
    Gw = pl.grasp_wrench(inputs, G_o)
    if not model.allow_unbalanced:
        leaves.reject(~singular & ~pl.balanced(Gw, inputs, model.equilibrium_rtol),
                      "planar.fingers: the planar grasp is not in wrench equilibrium (a modal analysis linearises "
                      "about an equilibrium; set modal.allow_unbalanced: true to go on)")
    C = np.zeros((3, 3))
    I_f = np.zeros((3, 3))
    for i, (finger, fi, red) in enumerate(zip(grasp.fingers, inputs, reds)):
        D = red.dx_de[..., 5:, :]
        C = C + planar_damping(D, gains.get((i, "damping"), np.array([jt.damping for jt in finger.joints])))
        masses = gains.get((i, "mass"), np.array([jt.mass for jt in finger.joints]))
        if model.finger_inertia and np.any(masses):
            I_f = I_f + planar_link_inertia(frames[i], masses, coms[i], fi.prismatic, D)
    I = planar_object_inertia(body.mass, body.inertia) + I_f
    return I, C, K, leaves
