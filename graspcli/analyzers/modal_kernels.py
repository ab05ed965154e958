"""The kernels of the ``modal`` analyzer: K, C, I in object space, the roots of
I q̈ + C q̇ + K q = 0, their pairing, classification and the free response.

Paper: Zhen Lu, "The analysis of asymptotical stability of robotic hand grasping", Mech. Mach.
Theory 29(5), 1994 (docs/modal.md). Roots λ of det(I λ² + C λ + K) = 0 (eq. 49); per root
s = −Re λ (1/s), ω_d = |Im λ| (rad/s), ω_n = |λ| (rad/s), ζ = −Re λ / |λ|, τ = 1/s (s).
Kernels are pure numpy on stacks (leading batch shape ``(...)``). Root pairing, classification
and the energy check are stated once on stacks of systems (:func:`pair_roots_batched`,
:func:`classify_batched`, :func:`energy_check_batched`; :func:`sweep_figures` for sweeps), and
the one-system names (:func:`pair_roots`, :func:`classify`, :func:`energy_check`) are stacks of
one; the free response works on one system (n ≤ 6).
"""

from __future__ import annotations

import numpy as np

from graspcli.analyzers import small_matrix as small
from graspcli.errors import NumericalError
from graspcli.verdict import signed_margin
from graspcli.spatial import contact_blocks

DEFAULT_ROOT_RTOL = 1e-7
DEFAULT_EIGEN_RTOL = 1e-9
#: Above this condition number of the modal matrix [P; PΛ] the roots count as defective (or
#: nearly so) and the free response is taken from the matrix exponential instead (eqs. 50–55).
MODAL_COND_LIMIT = 1e6
_E3 = np.eye(3)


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


def _inv_small(S: np.ndarray) -> np.ndarray:
    # below ~100 matrices the call overhead of the cofactor formula's ~40 ufuncs dominates
    if S.shape[-1] == 3 and S.size >= 900:
        return small.inverse(S)[0]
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
    kinds, ranks = definiteness_batched(np.asarray(M, float)[None], rtol)
    return str(kinds[0]), int(ranks[0])


def definiteness_batched(M, rtol: float = DEFAULT_EIGEN_RTOL, lam=None) -> tuple[np.ndarray, np.ndarray]:
    """:func:`definiteness` of each of a stack of symmetric matrices (B, n, n): (B,) kinds and
    ranks. ``lam``: the eigenvalues of the equilibrated matrices, when already computed."""
    if lam is None:
        lam = np.linalg.eigvalsh(equilibrate(M))
    n = lam.shape[-1]
    scale = np.max(np.abs(lam), axis=-1, initial=0.0)
    tol = (rtol * scale)[..., None]
    pos, neg = np.sum(lam > tol, axis=-1), np.sum(lam < -tol, axis=-1)
    kind = np.where(neg == 0, np.where(pos == n, "positive definite", "positive semidefinite"),
                    np.where(pos == 0, np.where(neg == n, "negative definite", "negative semidefinite"),
                             "indefinite")).astype(object)
    rank = np.where(neg == 0, pos, np.where(pos == 0, neg, pos + neg))
    zero = scale == 0.0
    kind[zero], rank = "zero", np.where(zero, 0, rank)
    return kind.astype(str), rank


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


def numerical_rank_batched(A, rtol: float = 1e-10) -> np.ndarray:
    """:func:`numerical_rank` of each of a stack of matrices (B, r, c), ``(B,)`` ints. Matrices
    with a zero row or column (which numerical_rank drops) are ranked one by one."""
    A = np.asarray(A, float)
    out = np.zeros(A.shape[0], int)
    if A.size == 0:
        return out
    r = np.linalg.norm(A, axis=-1)
    full = np.all(r > 0, axis=-1)
    As = A[full] / r[full][..., :, None]
    c = np.linalg.norm(As, axis=-2)
    dense = np.all(c > 0, axis=-1)
    idx = np.flatnonzero(full)
    if np.any(dense):
        sv = np.linalg.svd(As[dense] / c[dense][..., None, :], compute_uv=False)
        out[idx[dense]] = np.sum(sv > rtol * sv[..., :1], axis=-1)
    for b in np.concatenate([np.flatnonzero(~full), idx[~dense]]).astype(int):
        out[b] = numerical_rank(A[b], rtol)
    return out


# --------------------------------------------------------------------------------------------
# The quadratic eigenproblem (eqs. 46–49)

def mass_normalised(I, C, K, per_matrix: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """L⁻¹ (I = L Lᵀ, Cholesky), C̃ = L⁻¹ C L⁻ᵀ (1/s) and K̃ = L⁻¹ K L⁻ᵀ (1/s²): the system in
    coordinates y = Lᵀ q, ÿ + C̃ ẏ + K̃ y = 0, free of the rad/m unit mix. Raises
    NumericalError when I is not positive definite.

    L⁻¹ comes from a triangular solve per matrix for one system and with ``per_matrix``
    (the analyzer's stacks: every system's figures as analyzing it alone gives them), else from
    one stacked inverse (sweeps: 10⁵ points)."""
    try:
        L = np.linalg.cholesky(I)
    except np.linalg.LinAlgError:
        raise NumericalError("the inertia matrix I is not positive definite (Cholesky failed)") from None
    if L.ndim == 2 or per_matrix:
        Li = _triangular_inverse(L)
    else:
        Li = np.linalg.inv(L)
    Lit = np.swapaxes(Li, -1, -2)
    return Li, Li @ C @ Lit, Li @ K @ Lit


def _triangular_inverse(L) -> np.ndarray:
    """L⁻¹ of lower-triangular L (..., n, n), one LAPACK trtrs per matrix: what
    scipy.linalg.solve_triangular(L, E, lower=True) gives for each, without its checks."""
    from scipy.linalg import lapack  # imported when used: scipy costs ~0.1 s of start-up

    n = L.shape[-1]
    flat = L.reshape((-1, n, n))
    out = np.empty(flat.shape)
    E = np.eye(n)
    trtrs = lapack.dtrtrs
    for b in range(flat.shape[0]):
        # C-ordered L is Fortran-ordered Lᵀ: solve Lᵀᵀ X = E, as solve_triangular does
        x, info = trtrs(flat[b].T, E, lower=False, trans=True, unitdiag=False, overwrite_b=False)
        if info > 0:
            raise np.linalg.LinAlgError(f"singular matrix: resolution failed at diagonal {info - 1}")
        out[b] = x
    return out.reshape(L.shape)


def companion(Ct, Kt) -> np.ndarray:
    """A = [[0, E], [−K̃, −C̃]]: ż = A z for z = (y, ẏ), the first-order form of eq. (45)."""
    n = Kt.shape[-1]
    batch = np.broadcast_shapes(Ct.shape[:-2], Kt.shape[:-2])
    A = np.zeros(batch + (2 * n, 2 * n))
    A[..., :n, n:] = np.eye(n)
    A[..., n:, :n] = -Kt
    A[..., n:, n:] = -Ct
    return A


def quadratic_eigen(I, C, K, normalised=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """All 2n roots λ of det(I λ² + C λ + K) = 0 (eq. 49) with their modal columns.

    Returns λ (..., 2n) in 1/s, the mode shapes P (..., n, 2n) with (I-weighted) unit norm
    pᴴ I p = 1 (eq. 48), and the mass-normalised shapes Y = Lᵀ P (unit 2-norm). The
    companion matrix is solved for μ = λ/γ with γ = √‖K̃‖ (Fan–Lin–Van Dooren scaling), which
    keeps the slow roots accurate when stiffnesses spread over many decades. ``normalised``:
    (L⁻¹, C̃, K̃) of :func:`mass_normalised`, when already computed.

    On a stack, λ and the shapes are real when every root of every system is (numpy's eig).
    """
    Li, Ct, Kt = mass_normalised(I, C, K) if normalised is None else normalised
    gamma = np.sqrt(np.maximum(np.linalg.norm(Kt, ord=2, axis=(-2, -1)), np.finfo(float).tiny))
    g = gamma[..., None, None]
    mu, Z = np.linalg.eig(companion(Ct / g, Kt / (g * g)))
    lam = mu * gamma[..., None]
    n = Kt.shape[-1]
    Y = Z[..., :n, :]
    Y = Y / np.linalg.norm(Y, axis=-2, keepdims=True)
    P = np.swapaxes(Li, -1, -2) @ Y
    return lam, P, Y


def ordered_roots(I, C, K, normalised=None, shapes: bool = True):
    """The roots of a stack of systems (B, n, n) in the pair order of eq. (56): λ (B, 2n),
    the mass-normalised shapes Y (B, n, 2n) in the same order (None without ``shapes``), and
    whether each system's roots pair up (:func:`pair_roots_batched`; where not, the order is
    meaningless). The stacked core of :func:`graspcli.analyzers.modal.analyze_stack` and of
    :func:`sweep_figures`."""
    lam, _, Y = quadratic_eigen(I, C, K, normalised)
    pairs, ok = pair_roots_batched(lam, Y)
    order = pairs.reshape(lam.shape)
    return (np.take_along_axis(lam, order, -1),
            np.take_along_axis(Y, order[..., None, :], -1) if shapes else None, ok)


def orthonormal_clusters(lam: np.ndarray, Y: np.ndarray, rtol: float = 1e-11) -> np.ndarray:
    """Mass-normalised modal columns Y (n, 2n) with each cluster of equal roots (within
    rtol·max|λ|, as symmetric grasps repeat them) given an orthonormal basis of its span;
    defective clusters (dependent columns) are left as they are.

    Within a cluster any basis is as good, so the eigen-solver's choice differs from machine to
    machine; an orthonormal one makes what depends on the basis only through the cluster's span —
    the condition number of [P; PΛ], the free response — the same everywhere.
    :func:`orthonormal_clusters_batched` of a stack of one.
    """
    return orthonormal_clusters_batched(np.asarray(lam)[None], np.asarray(Y)[None], rtol)[0]


def orthonormal_clusters_batched(lam: np.ndarray, Y: np.ndarray, rtol: float = 1e-11) -> np.ndarray:
    """:func:`orthonormal_clusters` of each of a stack: λ (B, 2n), Y (B, n, 2n); complex Y back.

    A cluster is found as the one-system rule finds it — in root order, root i and every root
    not yet taken within rtol·max|λ| of it — and the clusters of one size are tested (SVD) and
    given their bases (QR) as one stack."""
    lam = np.asarray(lam)
    Y = np.array(Y, dtype=complex)
    B, m = lam.shape
    n = Y.shape[-2]
    scale = np.maximum(np.max(np.abs(lam), axis=-1), np.finfo(float).tiny)
    near = np.abs(lam[:, :, None] - lam[:, None, :]) <= (rtol * scale)[:, None, None]
    if not np.any(np.count_nonzero(near.reshape(B, m * m), axis=-1) > m):
        return Y  # no two roots of any system are equal: every cluster is one root
    done = np.zeros((B, m), bool)
    clusters: dict[int, list] = {}  # size → [(system, member indices)]
    for i in range(m):
        members = ~done[:, i, None] & ~done & near[:, i, :]
        done |= members
        size = members.sum(axis=-1)
        for b in np.flatnonzero((size > 1) & (size <= n)):
            clusters.setdefault(int(size[b]), []).append((b, np.flatnonzero(members[b])))
    for found in clusters.values():
        systems = np.array([b for b, _ in found])
        cols = np.stack([c for _, c in found])
        V = Y[systems[:, None, None], np.arange(n)[None, :, None], cols[:, None, :]]  # (Q, n, size)
        sv = np.linalg.svd(V, compute_uv=False)
        semisimple = sv[:, -1] > 1e-8 * sv[:, 0]  # a basis to replace (a defective cluster has none)
        if np.any(semisimple):
            s_, c_ = systems[semisimple], cols[semisimple]
            Y[s_[:, None, None], np.arange(n)[None, :, None], c_[:, None, :]] = np.linalg.qr(V[semisimple])[0]
    return Y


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
    """Indices (n, 2) pairing the 2n roots of one system as eq. (56) does: :func:`pair_roots_batched`
    of a stack of one; NumericalError where the roots do not pair up."""
    pairs, ok = pair_roots_batched(np.asarray(lam, complex)[None], np.asarray(Y)[None])
    if not ok[0]:
        raise NumericalError("the roots of eq. (49) do not pair up (an odd number of real roots)")
    return pairs[0]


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
    """Classification of one system and the reason (:func:`classify_batched` of a stack of one):
    "asymptotically stable" (every Re λ < 0), "stable" (roots on the imaginary axis, all
    semisimple) or "unstable" (a root with Re λ > 0 or a defective root on the axis, whose
    response grows like a power of t).


    A root is on the axis when |Re λ| ≤ rtol · |λ| (damping ratio below rtol) or when it is
    zero to within rtol · max|λ|; defective roots split by about √ε_machine, so rtol must stay
    above that (default 1e-7). The geometric multiplicity of a cluster of axis roots is the
    null-space dimension of the mass-normalised Q(μ) = μ² E + μ C̃ + K̃ at the cluster's centre,
    with singular values counted as zero up to what the cluster's spread ρ explains:
    10 ρ (2|μ| + ‖C̃‖ + ρ) plus round-off.
    """
    lam = np.asarray(lam, complex)
    kind, said = (str(v[0]) for v in classify_batched(lam[None], np.asarray(I)[None], np.asarray(C)[None],
                                                       np.asarray(K)[None], rtol))
    if kind != "asymptotically stable":
        return kind, said[len(kind) + 2:]
    slow = lam[np.argmax(lam.real)]
    return kind, f"every root has Re λ < 0; slowest decay rate s = {-slow.real:.4g} 1/s (τ = {-1.0 / slow.real:.4g} s)"


def stiffness_sign(K, rtol: float = DEFAULT_EIGEN_RTOL, lam=None) -> np.ndarray:
    """+1 where K ≻ 0, −1 where K has a negative eigenvalue, 0 where it is only semidefinite
    (equilibrated; eigenvalues within rtol · max|λ| count as zero), ``(...)``. ``lam``: the
    eigenvalues of the equilibrated K, when already computed."""
    if lam is None:
        lam = np.linalg.eigvalsh(equilibrate(K))
    tol = (rtol * np.max(np.abs(lam), axis=-1))[..., None]
    return np.where(np.all(lam > tol, axis=-1), 1, np.where(np.any(lam < -tol, axis=-1), -1, 0))


_NEGATIVE_K = ("K has a direction of negative stiffness (K is indefinite): with I ≻ 0 and C ⪰ 0 the "
               "disturbance grows along it (Kelvin–Tait–Chetaev), however slowly the roots show it")
_POSITIVE_K = ("K ≻ 0 and C ⪰ 0 bound the energy, so no response can grow; the roots near zero are "
               "below root_rtol and not resolved further")


def energy_check(classification: str, reason: str, sign) -> tuple[str, str]:
    """:func:`energy_check_batched` of one system's (classification, reason)."""
    said = classification if classification == "asymptotically stable" else f"{classification}: {reason}"
    kind, said = (str(v[0]) for v in energy_check_batched(np.array([classification]), np.array([said]),
                                                           np.atleast_1d(sign)))
    return kind, (reason if kind == classification else said[len(kind) + 2:])


def energy_check_batched(kind: np.ndarray, said: np.ndarray, sign: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The energy argument settles what roots within ``root_rtol`` of zero cannot: for I ≻ 0,
    C ⪰ 0 and no gyroscopic terms, K with a negative direction is unstable and K ≻ 0 is never
    unstable (``sign`` from :func:`stiffness_sign`). On stacks of (classification, verdict
    string as :func:`classify_batched` gives it)."""
    kind, said = np.asarray(kind, dtype=object).copy(), np.asarray(said, dtype=object).copy()
    up = (sign < 0) & (kind != "unstable")
    down = (sign > 0) & (kind == "unstable")
    kind[up], said[up] = "unstable", "unstable: " + _NEGATIVE_K
    kind[down], said[down] = "stable", "stable: " + _POSITIVE_K
    return kind.astype(str), said.astype(str)


# the reasons classify_batched() gives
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
    :func:`free_response_batched` of a stack of one.
    """
    I, C, K = (np.asarray(M, float) for M in (I, C, K))
    if lam is None or P is None:
        lam, P, _ = quadratic_eigen(I, C, K)
    q, qd, method, cond = free_response_batched(I[None], C[None], K[None], np.asarray(q0, float)[None],
                                                np.asarray(qd0, float)[None], np.asarray(t, float)[None],
                                                np.asarray(lam)[None], np.asarray(P)[None])
    return q[0], qd[0], str(method[0]), float(cond[0])


def free_response_batched(I, C, K, q0, qd0, t, lam, P, normalised=None):
    """:func:`free_response` of each of a stack of B systems: I, C, K (B, n, n), q0, qd0 (B, n)
    (m, rad and per s), t (B, T) s, λ (B, 2n) and P (B, n, 2n) as from :func:`quadratic_eigen`
    (in any column order), ``normalised`` as there. Returns q, q̇ (B, T, n), the methods (B,)
    and the condition numbers (B,). The matrix exponential is taken system by system (the
    defective or nearly defective ones only)."""
    t = np.asarray(t, float)
    q0, qd0 = np.asarray(q0, float), np.asarray(qd0, float)
    Li, Ct, Kt = mass_normalised(I, C, K, per_matrix=True) if normalised is None else normalised
    L_T = np.swapaxes(np.linalg.inv(Li), -1, -2)  # Lᵀ: y = Lᵀ q
    n = Kt.shape[-1]
    z0 = np.concatenate([(L_T @ q0[..., None])[..., 0], (L_T @ qd0[..., None])[..., 0]], axis=-1)
    Y = L_T @ P
    # [P; PΛ] in mass-normalised coordinates, velocities scaled by γ = √‖K̃‖ and columns
    # normalised: its condition number then measures how close the modes are to parallel
    # (defective), not the spread of the frequencies
    gamma = np.sqrt(np.maximum(np.linalg.norm(Kt, 2, axis=(-2, -1)), np.finfo(float).tiny))
    Z = np.concatenate([Y, Y * (lam / gamma[:, None])[:, None, :]], axis=-2)
    norms = np.linalg.norm(Z, axis=-2)
    Z = Z / norms[:, None, :]
    cond = np.linalg.cond(Z)
    modal = np.isfinite(cond) & (cond <= MODAL_COND_LIMIT)
    q = np.empty(t.shape + (n,))
    qd = np.empty(t.shape + (n,))
    if np.any(modal):
        zs = np.concatenate([z0[modal, :n], z0[modal, n:] / gamma[modal, None]], axis=-1)
        c = np.linalg.solve(Z[modal], zs.astype(complex)[..., None])[..., 0] / norms[modal]
        lm = lam[modal]
        e = np.exp(t[modal, :, None] * lm[:, None, :]) * c[:, None, :]  # (B, T, 2n)
        PT = np.swapaxes(P[modal], -1, -2)
        q[modal] = (e @ PT).real
        qd[modal] = ((e * lm[:, None, :]) @ PT).real
    for b in np.flatnonzero(~modal):
        import scipy.linalg

        A = companion(Ct[b], Kt[b])
        z = np.empty((t.shape[-1], 2 * n))
        for lo in range(0, t.shape[-1], 512):  # chunks bound the memory of the stacked exponentials
            z[lo:lo + 512] = scipy.linalg.expm(t[b, lo:lo + 512, None, None] * A) @ z0[b]
        q[b], qd[b] = z[:, :n] @ Li[b], z[:, n:] @ Li[b]
    return q, qd, np.where(modal, "modal", "matrix exponential"), cond


# --------------------------------------------------------------------------------------------
# The same on stacks of systems (graspcli sweep): analyze()'s figures at P points

def pair_roots_batched(lam, Y) -> tuple[np.ndarray, np.ndarray]:
    """The pairs of eq. (56) of each of a stack of systems.

    A complex root is paired with its conjugate (numpy's eig of a real matrix returns them
    exactly conjugate). Real roots are paired greedily by the alignment |y_aᴴ y_b| of their
    mass-normalised shapes (a mode's two overdamped roots share one shape under proportional
    damping). Pairs are ordered by ascending √|λ_a λ_b| (the natural frequency of a mode);
    within a pair the root with Im λ > 0 — or, for real pairs, the slower one — comes first.

    ``lam`` (B, 2n), ``Y`` (B, n, 2n) as from :func:`quadratic_eigen`. Returns the pair indices
    (B, n, 2) and a mask (B,) of the systems whose roots pair up (where it is False,
    :func:`pair_roots` raises NumericalError). Ties are broken by position after a stable sort.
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
    """Classification of each of a stack of systems (:func:`classify` has the conventions):
    (B,) classifications and the verdicts analyze() gives ("asymptotically stable", or
    "<classification>: <reason>").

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
        lam, _, paired = ordered_roots(I[idx], C[idx], K[idx], shapes=False)
    except (NumericalError, np.linalg.LinAlgError):
        return None
    verdict[idx[~paired]], why[idx[~paired]] = "failed", "the roots of eq. (49) do not pair up"
    lam = lam[paired]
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
