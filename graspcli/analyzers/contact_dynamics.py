"""The ``contact-dynamics`` analyzer: contact stability of a two-fingered grasp.

Paper: contact-stability-two-fingers (Sec. 3–4), with the kinematics the extraction lost
reconstructed in notes/contact-dynamics.md. The points of contact of two soft fingertips that
roll without slipping evolve by the linear system d/dt [Δθ; Δθ̇] = A [Δθ; Δθ̇] (eq. 13), with
Δθ_i the rotation of the object relative to finger i in the contact frame C_i (x, y parts).
The grasp is contact stable iff every eigenvalue of A that is not a structural zero has a
negative real part.

Structural zeros: the lower block rows of A are G·(…) with G = P·blkdiag(M11, M22) and
P = [[I, R22], [R22ᵀ, I]], and P is singular for every geometry (the tangent planes of the two
contacts share a line): each null vector w of P is a left null vector of G, so wᵀΔθ̇ is
conserved and wᵀΔθ drifts with it — states in which the two Δθ_i are not the rotation of one
rigid object. These 2k eigenvalues (k = 1, or 2 for diametrically opposed contacts) are removed
exactly by restricting A to the invariant complement of the left-invariant subspace they span.

Conventions and units: docs/contact-dynamics.md. Kernels below are pure numpy on stacks with a
leading batch shape ``(...)``. One stacked core, :func:`evaluate`, judges the grasp at P points:
``analyze`` is ``analyze_stack`` of one spec, ``analyze_stack`` takes P specs, and the ``sweep``
hook takes the section's model built once on a grid's points (the section builder on swept
(P,) leaves); both reach it through one stacker, :func:`stacked_grasp`.
"""

from __future__ import annotations

import itertools

import numpy as np

from graspcli.analyzers import each_alone, outcomes, stack_of_one, stacked_sweep
from graspcli.analyzers import tolerance as tol
from graspcli.figures import SweepFigures
from graspcli.results import Group
from graspcli.spec.checks import Rejections
from graspcli.spec.leaves import full
from graspcli.verdict import Verdict, signed_margin

NAME = "contact-dynamics"
SECTION = "contact_dynamics"

#: J of eq. (6): J [Δθ_x, Δθ_y] = [−Δθ_y, Δθ_x].
J = np.array([[0.0, -1.0], [1.0, 0.0]])
I2 = np.eye(2)

STATE_LABELS = ("Δθx1", "Δθy1", "Δθx2", "Δθy2", "Δθ̇x1", "Δθ̇y1", "Δθ̇x2", "Δθ̇y2")
XY = ("x", "y")
XYZ = ("x", "y", "z")
DEFAULTS = {"stability_rtol": 1e-9, "geometry_rtol": 1e-13, "equilibrium_rtol": 1e-6,
            "dissipation": "coupled", "allow_unbalanced": False}
#: restricting A to the structural complement must be exact; beyond this (relative) it is a bug
INVARIANCE_LIMIT = 1e-8


# --- kernels: contact kinematics and torques ---------------------------------------------


def relative_curvature(K_object: np.ndarray, K_finger: np.ndarray) -> np.ndarray:
    """K_r = K_1 + K_2 (Sec. 3), 1/m; both on the contact frame's (x, y) axes, each with its
    own outward normal. Shapes (..., 2, 2)."""
    return K_object + K_finger


def rolling_displacement_map(K_r: np.ndarray) -> np.ndarray:
    """K_r⁻¹ J, m/rad: the contact point moves Δs = K_r⁻¹ J Δθ across the object (and, in the
    same contact-frame axes, across the fingertip) when the object rolls by Δθ relative to the
    finger without slipping (eq. 2 with v = 0). (..., 2, 2) → (..., 2, 2)."""
    return np.linalg.solve(K_r, np.broadcast_to(J, K_r.shape))


def contact_frames_transform(C1: np.ndarray, p1: np.ndarray, C2: np.ndarray, p2: np.ndarray):
    """(R0, p0) taking C1 to C2 (Sec. 4.3): R0 = C1ᵀ C2 (columns: C2's axes in C1, so that
    v_C1 = R0 v_C2) and p0 = C1ᵀ (p2 − p1), m. C_i (..., 3, 3) with columns x, y, z in the
    object frame; p_i (..., 3) m."""
    C1t = np.swapaxes(C1, -1, -2)
    return C1t @ C2, np.einsum("...ij,...j->...i", C1t, p2 - p1)


def lever_arm(C: np.ndarray, position: np.ndarray, com: np.ndarray) -> np.ndarray:
    """r = vector from the centre of mass to the contact, in the contact frame, m (eq. 8).
    C (..., 3, 3); position, com (..., 3)."""
    return np.einsum("...ji,...j->...i", C, position - com)


def attractive_torque_matrix(K_r: np.ndarray, F: np.ndarray) -> np.ndarray:
    """F_z Jᵀ K_r⁻¹ J, N·m/rad (eq. 6): x, y torque about the centre of mass from the point of
    application moving by Δs = K_r⁻¹ J Δθ. K_r (..., 2, 2) 1/m; F (..., 3) N in C_i."""
    return F[..., 2, None, None] * (J.T @ rolling_displacement_map(K_r))


def repulsive_torque_matrix(r: np.ndarray, F: np.ndarray) -> np.ndarray:
    """x, y part of r × (−Δθ × F) per Δθ, N·m/rad (eq. 8): the force turns with the fingertip.
    Equals −r_z F_z I + [r_y, −r_x]ᵀ [−F_y, F_x] = F_t r_tᵀ − (r·F) I. r, F (..., 3) in C_i."""
    outer = F[..., :2, None] * r[..., None, :2]
    return outer - np.einsum("...i,...i->...", r, F)[..., None, None] * I2


def rolling_resistance_rate(kappa, F: np.ndarray) -> np.ndarray:
    """κ_f F_n, N·m·s/rad: the dissipative torque is −κ_f F_n Δθ̇ (Sec. 4.2). κ_f (...) m·s."""
    return np.asarray(kappa) * (-F[..., 2])


# --- kernels: equations of motion ----------------------------------------------------------


def inertia_in_contact_frame(M_object: np.ndarray, C1: np.ndarray) -> np.ndarray:
    """M with axes parallel to C1 (eqs. 9–10): C1ᵀ M C1, kg·m²; (..., 3, 3)."""
    return np.swapaxes(C1, -1, -2) @ M_object @ C1


def acceleration_maps(M: np.ndarray, R0: np.ndarray):
    """M11 = I23 M⁻¹ I23ᵀ and M22 = I23 R0ᵀ M⁻¹ R0 I23ᵀ, 1/(kg·m²) (eqs. 9–10): the angular
    acceleration at a contact, in its frame, per unit x, y torque there. M (..., 3, 3) in C1."""
    Minv = np.linalg.inv(M)
    return Minv[..., :2, :2], (np.swapaxes(R0, -1, -2) @ Minv @ R0)[..., :2, :2]


def dynamics_matrix(M11, M22, R22, T1, T2, c1, c2, dissipation: str = "coupled") -> np.ndarray:
    """The 8×8 A of eq. (14), state [Δθ1, Δθ2, Δθ̇1, Δθ̇2] (rad, rad/s; eq. 13).

    A1 = M11 T1, A2 = M22 T2 (eqs. 15–16), A3 = −c1 M11, A4 = −c2 M22 (eq. 17, c_i = κ_f,i F_n,i);
    the remote contact sees a local acceleration turned by R22 (eq. 11). With ``dissipation``
    "local" the dissipative torque is not passed to the remote contact (R22 A4, R22ᵀ A3 → 0).
    Shapes: M11, M22, R22, T1, T2 (..., 2, 2); c1, c2 (...). Units: 1/s, 1, 1/s², 1/s blocks.
    """
    A1, A2 = M11 @ T1, M22 @ T2
    A3 = -np.asarray(c1)[..., None, None] * M11
    A4 = -np.asarray(c2)[..., None, None] * M22
    R22t = np.swapaxes(R22, -1, -2)
    shape = np.broadcast_shapes(A1.shape, A2.shape, A3.shape, A4.shape, R22.shape)[:-2]
    A = np.zeros(shape + (8, 8))
    A[..., 0:4, 4:8] = np.eye(4)
    A[..., 4:6, 0:2], A[..., 4:6, 2:4] = A1, R22 @ A2
    A[..., 6:8, 0:2], A[..., 6:8, 2:4] = R22t @ A1, A2
    A[..., 4:6, 4:6], A[..., 6:8, 6:8] = A3, A4
    if dissipation == "coupled":
        A[..., 4:6, 6:8], A[..., 6:8, 4:6] = R22 @ A4, R22t @ A3
    elif dissipation != "local":
        raise ValueError(f"dissipation must be 'coupled' or 'local', got {dissipation!r}")
    return A


def structural_null_count(R22: np.ndarray, rtol: float) -> np.ndarray:
    """k = dim null(P): 1, or 2 when the contacts are diametrically opposed (singular values of
    R22 are 1 and |z1·z2|; the second is 1 within ``rtol``). (..., 2, 2) → int (...)."""
    sigma = np.linalg.svd(R22, compute_uv=False)
    return 1 + (sigma[..., 1] >= 1.0 - rtol).astype(int)


def structural_null_directions(R22: np.ndarray, k: int) -> np.ndarray:
    """Orthonormal null vectors of P = [[I, R22], [R22ᵀ, I]], (..., 4, k): w_j = (−u_j, v_j)/√2
    for the singular pairs R22 v_j = u_j with σ_j = 1 — orientation changes that make the two
    contacts roll by the same amount in opposite absolute directions (no net torque)."""
    U, _, Vt = np.linalg.svd(R22)
    return np.concatenate([-U[..., :, :k], np.swapaxes(Vt, -1, -2)[..., :, :k]], -2) / np.sqrt(2.0)


def structural_left_subspace(W: np.ndarray, A: np.ndarray, dissipation: str = "coupled") -> np.ndarray:
    """Orthonormal basis (..., 8, m) of the left-invariant subspace of A carrying its structural
    zeros. coupled: (0, w) are left null vectors and (w, 0) their Jordan partners (m = 2k);
    local: (−Dᵀ w, w) with D the dissipative diagonal blocks of A (m = k)."""
    zeros = np.zeros_like(W)
    if dissipation == "coupled":
        L = np.concatenate([np.concatenate([W, zeros], -2), np.concatenate([zeros, W], -2)], -1)
    else:
        D = np.zeros(A.shape[:-2] + (4, 4))
        D[..., 0:2, 0:2], D[..., 2:4, 2:4] = A[..., 4:6, 4:6], A[..., 6:8, 6:8]
        L = np.concatenate([-np.swapaxes(D, -1, -2) @ W, W], -2)
    Q, _ = np.linalg.qr(L)
    return Q


def rigid_rotation_basis(R0: np.ndarray, k: int) -> np.ndarray:
    """E = [I23; I23 R0ᵀ] (..., 4, 4 − k): column j maps a rotation φ_j of the object about C1's
    axis j (rad) to the rotations (Δθ1, Δθ2) it gives at the contacts. Its span is range(P), the
    complement of the structural null directions (opposed contacts, k = 2: φ_z moves neither
    contact's x, y and is dropped)."""
    Rt = np.swapaxes(R0, -1, -2)
    E = np.concatenate([np.broadcast_to(np.eye(3)[:2], Rt.shape[:-2] + (2, 3)), Rt[..., :2, :]], -2)
    return E[..., :, :4 - k]


def structural_complement(E: np.ndarray, W: np.ndarray, A: np.ndarray, dissipation: str = "coupled") -> np.ndarray:
    """Basis S (..., 8, 8 − m) of the A-invariant subspace orthogonal to the structural left
    subspace. coupled: blkdiag(E, E), state [φ; φ̇] (the object's rotation in C1 and its rate);
    local: [[I, 0], [W Wᵀ D, E]], state [Δθ1, Δθ2; φ̇] (wᵀΔθ̇ = wᵀ D Δθ). Units as A's blocks."""
    n = E.shape[-1]
    shape = np.broadcast_shapes(E.shape[:-2], W.shape[:-2], A.shape[:-2])
    if dissipation == "coupled":
        S = np.zeros(shape + (8, 2 * n))
        S[..., :4, :n], S[..., 4:, n:] = E, E
        return S
    D = np.zeros(A.shape[:-2] + (4, 4))
    D[..., 0:2, 0:2], D[..., 2:4, 2:4] = A[..., 4:6, 4:6], A[..., 6:8, 6:8]
    S = np.zeros(shape + (8, 4 + n))
    S[..., :4, :4] = np.eye(4)
    S[..., 4:, :4] = W @ np.swapaxes(W, -1, -2) @ D
    S[..., 4:, 4:] = E
    return S


def restrict(A: np.ndarray, S: np.ndarray) -> np.ndarray:
    """S⁺ A S: A on the invariant subspace spanned by the columns of S (A S = S (S⁺ A S))."""
    return np.linalg.pinv(S) @ A @ S


def invariance_residual(A: np.ndarray, S: np.ndarray) -> np.ndarray:
    """‖A S − S (S⁺ A S)‖ / (‖A‖ ‖S‖): zero when span(S) is invariant under A. (...)."""
    R = A @ S - S @ restrict(A, S)
    return np.linalg.norm(R, axis=(-2, -1)) / (np.linalg.norm(A, axis=(-2, -1)) * np.linalg.norm(S, axis=(-2, -1)))


def sorted_spectrum(eigenvalues: np.ndarray) -> np.ndarray:
    """Eigenvalues ordered by descending real part, then descending imaginary part."""
    lam = np.asarray(eigenvalues, dtype=complex)
    order = np.lexsort((-lam.imag, -lam.real), axis=-1)
    return np.take_along_axis(lam, order, -1)


def full_spectrum(remaining: np.ndarray, size: int) -> np.ndarray:
    """All ``size`` eigenvalues of A (1/s): the spectrum of A restricted to the invariant
    complement of the structural null directions, and zeros for those directions (A S = S A_red,
    so the spectrum of A is the union), in :func:`sorted_spectrum` order.

    >>> full_spectrum(np.array([-1.0 + 2j, -1.0 - 2j]), 4).tolist()
    [0j, 0j, (-1+2j), (-1-2j)]
    """
    remaining = np.asarray(remaining, dtype=complex)
    zeros = np.zeros(remaining.shape[:-1] + (size - remaining.shape[-1],), dtype=complex)
    return sorted_spectrum(np.concatenate([zeros, remaining], axis=-1))


def stability_verdict(eigenvalues: np.ndarray, rtol: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(verdict, tolerance 1/s, max Re λ 1/s) of each spectrum of a stack (..., k) → (...):
    borderline when the largest real part is within rtol·max|λ| of zero, else stable (< 0) or
    unstable (> 0)."""
    lam = np.asarray(eigenvalues, dtype=complex)
    max_re = np.max(lam.real, axis=-1)
    tol = rtol * np.max(np.abs(lam), axis=-1)
    return np.where(max_re > tol, "unstable", np.where(max_re < -tol, "stable", "borderline")), tol, max_re


# --- kernels: the special class of Sec. 4.4 ----------------------------------------------


def special_class_eigenvalues(m, k_perp, r, F_n, kappa, dissipation: str = "coupled") -> np.ndarray:
    """Closed-form nonzero spectrum of the special class (notes; paper eqs. 22–26 corrected), 1/s.

    Per principal axis j of rotation: m_j (1/(kg·m²)) the inverse inertia about it, k_perp_j
    (1/m) the principal relative curvature along which a rotation about it moves the contact,
    δ_j = 1/k_perp_j − r. coupled: λ = m F_n (−κ ± sqrt(κ² − 2δ/(m F_n))) (the other 4 are the
    structural zeros); local: λ = −m F_n κ and λ = (m F_n/2)(−κ ± sqrt(κ² − 8δ/(m F_n))).
    m, k_perp (..., 2); r, F_n (m, N), kappa (m·s) (...). Returns (..., 4) or (..., 6) complex.
    """
    m, k_perp = np.asarray(m, float), np.asarray(k_perp, float)
    r, F_n, kappa = (np.asarray(v, float)[..., None] for v in (r, F_n, kappa))
    delta = 1.0 / k_perp - r
    mF = m * F_n
    if dissipation == "coupled":
        root = np.sqrt((kappa ** 2 - 2.0 * delta / mF).astype(complex))
        return np.concatenate([mF * (-kappa + root), mF * (-kappa - root)], -1)
    root = np.sqrt((kappa ** 2 - 8.0 * delta / mF).astype(complex))
    return np.concatenate([-mF * kappa, 0.5 * mF * (-kappa + root), 0.5 * mF * (-kappa - root)], -1)


def principal_axes(K_r: np.ndarray, M11: np.ndarray) -> np.ndarray:
    """A common orthonormal eigenbasis Q = [q_x, q_y] (det +1, q_y = J q_x) of two commuting
    symmetric 2×2 matrices, ordered so that q_x is the one closest to the contact's x axis."""
    for X in (M11, K_r):
        lam, Q = np.linalg.eigh(X)
        if lam[1] - lam[0] > 1e-6 * max(abs(lam[1]), 1e-300):
            break
    else:
        Q = np.eye(2)
    if abs(Q[0, 1]) > abs(Q[0, 0]):
        Q = Q[:, ::-1]
    q = Q[:, 0] * np.sign(Q[0, 0] if Q[0, 0] != 0 else 1.0)
    return np.column_stack([q, J @ q])


def match_spectra(reference: np.ndarray, numerical: np.ndarray) -> np.ndarray:
    """``numerical`` reordered to pair with ``reference`` at least total |difference| (n ≤ 8)."""
    ref, num = np.asarray(reference, complex), np.asarray(numerical, complex)
    cost = np.abs(ref[:, None] - num[None, :])
    best = min(itertools.permutations(range(len(num))), key=lambda p: cost[range(len(ref)), list(p)].sum())
    return num[list(best)]


# --- the analyzer --------------------------------------------------------------------------
#
# One stacked core (:func:`evaluate`) judges the grasp at P points: P specs (analyze_stack;
# analyze is its stack of one) or P points of a sweep (the ``sweep`` hook, one contact geometry
# for all of them). analyze_stack turns its arrays into one result tree per spec.

#: The message of a non-finite A (analyze's NumericalError; a sweep records it without the prefix)
NOT_FINITE = "the dynamics matrix A has non-finite entries"


def stack_key(spec) -> tuple:
    """Specs with equal keys stack: the two contacts fix every array's shape (the structural
    zeros, 2 or 4, are told apart inside the stack: they depend on geometry_rtol)."""
    return (len(spec.sections[SECTION].contacts),)


def analyze(spec, options: dict) -> Group:
    """Analyze ``spec.sections['contact_dynamics']``; returns the ``/contact-dynamics`` group
    (:func:`analyze_stack` of one spec; raises its SpecError or NumericalError)."""
    return stack_of_one(analyze_stack, spec, options)


def analyze_stack(specs, options: dict) -> list:
    """The ``/contact-dynamics`` group of each spec of one :func:`stack_key` and one set of
    options, or the exception analyze raises for it: SpecError (forces not in equilibrium, at
    its field path) or NumericalError (A not finite, the structural zeros not separable, the
    eigenvalues not converging)."""
    opts = {**DEFAULTS, **options}
    grasps = [spec.sections[SECTION] for spec in specs]
    try:
        ev = evaluate(stacked_grasp(grasps), opts)
        K_r = ev.K_r[ev.decided]
        figures = {"K_r_eigenvalues": np.linalg.eigvalsh(K_r), "displacement_map": rolling_displacement_map(K_r)}
    except np.linalg.LinAlgError:  # one spec's breakdown in the stack: each spec's own outcome
        if len(specs) == 1:
            raise
        return each_alone(analyze, specs, options)
    row = {int(i): j for j, i in enumerate(np.flatnonzero(ev.decided))}
    return outcomes(specs, ev.verdict, ev.error, ev.error_path, NAME,
                    lambda i: _tree(grasps[i], i, {key: v[row[i]] for key, v in figures.items()}, ev, opts))



def _tree(grasp, i: int, fig: dict, ev: "Evaluation", opts: dict) -> Group:
    """The ``/contact-dynamics`` group of the grasp at point ``i`` of ``ev``; ``fig`` holds its
    rows of the stacked per-contact figures."""
    C, pos, F, kappa, K_r, r = ev.frames[i], ev.positions[i], ev.force[i], ev.kappa[i], ev.K_r[i], ev.lever_arm[i]
    T_att, T_rep, T, rate = ev.T_att[i], ev.T_rep[i], ev.T[i], ev.rate[i]
    R0, p0, R22 = ev.R0[i], ev.p0[i], ev.R22[i]
    M, M11, M22, A = ev.M[i], ev.M11[i], ev.M22[i], ev.A[i]
    equilibrium = {key: v[i] for key, v in ev.equilibrium.items()}
    k, (W, S, A_red, lam) = int(ev.k[i]), ev.structural(i)
    lam_all, residual = ev.eigenvalues[i], float(ev.invariance[i])
    verdict, tol, max_re = str(ev.verdict[i]), float(ev.tolerance[i]), float(ev.max_re[i])
    L = structural_left_subspace(W, A, opts["dissipation"])

    root = Group(description="contact stability of a two-fingered grasp: the linear dynamics of the points "
                             "of contact (paper Sec. 4)")
    n_zero = L.shape[-1]
    reason = structural_reason(k, opts["dissipation"])
    root.attrs.update(max_real_part=max_re,
                      stability_rtol=float(opts["stability_rtol"]), stability_tolerance=tol,
                      structural_zeros=n_zero, structural_zeros_reason=reason,
                      opposed=bool(k == 2), dissipation=opts["dissipation"],
                      equilibrium=bool(equilibrium["balanced"]), inertia_source=grasp.inertia_source,
                      invariance_residual=residual,
                      units_state="Δθ rad, Δθ̇ rad/s (object relative to finger i, contact frame C_i)")

    contacts = root.group("contacts", "per contact, in its contact frame C_i (z = outward normal of the object)")
    for j, c in enumerate(grasp.contacts):
        g = contacts.group(c.name, f"contact {j + 1} (C{j + 1})", index=j + 1, normal_force=float(-F[j, 2]),
                           rolling_resistance=float(kappa[j]),
                           min_K_r_eigenvalue=float(fig["K_r_eigenvalues"][j, 0]))
        g.add("frame", C[j], "1", "C_i in the object frame: columns x_i, y_i, z_i", labels=(XYZ, ("x_i", "y_i", "z_i")))
        g.add("position", pos[j], "m", "point of contact, object frame", labels=(XYZ,))
        g.add("lever_arm", r[j], "m", "r_i: centre of mass → contact, in C_i", labels=(XYZ,))
        g.add("force", F[j], "N", "F_i: finger on object, in C_i; F_z < 0 pushes", labels=(XYZ,))
        g.add("K_object", c.K_object, "1/m", "object curvature on (x_i, y_i), its outward normal", labels=(XY, XY))
        g.add("K_finger", c.K_finger, "1/m", "fingertip curvature on (x_i, y_i), its outward normal",
              labels=(XY, XY))
        g.add("K_r", K_r[j], "1/m", "relative curvature K_r,i = K_object + K_finger (positive definite)",
              labels=(XY, XY))
        g.add("K_r_eigenvalues", fig["K_r_eigenvalues"][j], "1/m", "principal relative curvatures, ascending")
        g.add("displacement_map", fig["displacement_map"][j], "m/rad",
              "K_r⁻¹ J: Δs = K_r⁻¹ J Δθ, the contact's motion on either surface when rolling (eq. 2)",
              labels=(("Δs_x", "Δs_y"), ("Δθ_x", "Δθ_y")))
        tg = g.group("torque", "T_i = attractive + repulsive: x, y torque about the centre of mass per Δθ_i")
        tg.add("attractive", T_att[j], "N·m/rad", "F_z Jᵀ K_r⁻¹ J (eq. 6)", labels=(XY, XY))
        tg.add("repulsive", T_rep[j], "N·m/rad", "−r_z F_z I + [r_y, −r_x]ᵀ [−F_y, F_x] (eq. 8)", labels=(XY, XY))
        tg.add("T", T[j], "N·m/rad", "T_i", labels=(XY, XY))
        tg.add("dissipative_rate", np.array(rate[j]), "N·m·s/rad", "κ_f F_n: dissipative torque −κ_f F_n Δθ̇")

    tr = root.group("transform", "C1 → C2 (Sec. 4.3)")
    tr.add("R0", R0, "1", "columns: C2's axes in C1 (v_C1 = R0 v_C2)", labels=(("x1", "y1", "z1"), ("x2", "y2", "z2")))
    tr.add("p0", p0, "m", "C2's origin in C1", labels=(XYZ,))
    tr.add("R22", R22, "1", "upper-left 2×2 block of R0 (eq. 11)", labels=(("x1", "y1"), ("x2", "y2")))

    ig = root.group("inertia", "the object's inertia and the acceleration maps (eqs. 9–10)")
    ig.add("M", M, "kg·m²", "about the centre of mass, axes parallel to C1", labels=(XYZ, XYZ))
    ig.add("M11", M11, "1/(kg·m²)", "I23 M⁻¹ I23ᵀ (acceleration at contact 1 per torque there)", labels=(XY, XY))
    ig.add("M22", M22, "1/(kg·m²)", "I23 R0ᵀ M⁻¹ R0 I23ᵀ (the same at contact 2, in C2)", labels=(XY, XY))

    root.add("A", A, state_units(), "d/dt [Δθ; Δθ̇] = A [Δθ; Δθ̇] (eqs. 13–14)", labels=(STATE_LABELS, STATE_LABELS))
    root.add("eigenvalues", lam_all, "1/s", "all eigenvalues of A: its structural zeros, exactly (they form "
             f"Jordan blocks{' of size 2' if opts['dissipation'] == 'coupled' else ''}, whose numerical "
             "eigenvalues would scatter at round-off's square root), and the remaining spectrum")
    root.add("remaining_eigenvalues", lam, "1/s", f"spectrum of A without its {n_zero} structural zeros: "
             "decides the verdict")
    sg = root.group("structural", f"the {n_zero} structural zero eigenvalues: {reason}")
    sg.add("null_directions", W, "1", "orthonormal null vectors w of P = [[I, R22], [R22ᵀ, I]] (left null "
           "vectors of G)", labels=(STATE_LABELS[:4], None))
    sg.add("left_subspace", L, "1", "orthonormal basis of the left-invariant subspace of A they span",
           labels=(STATE_LABELS, None))
    n = 4 - k
    phi = ("φx", "φy", "φz")[:n]
    phi_dot = tuple("φ̇" + p[1:] for p in phi)
    reduced_labels = (phi + phi_dot) if opts["dissipation"] == "coupled" else (STATE_LABELS[:4] + phi_dot)
    sg.add("complement", S, "1 (rad per rad, rad/s per rad/s; local: rad/s per rad in the lower left)",
           "basis S of the invariant complement: A S = S A_reduced; φ is the object's rotation in C1",
           labels=(STATE_LABELS, reduced_labels))
    sg.add("A_reduced", A_red, reduced_units(len(reduced_labels) - n, n),
           "S⁺ A S: A on the states in which both contacts see one rotation of the object",
           labels=(reduced_labels, reduced_labels))

    eq = root.group("equilibrium", "residual of the equilibrium the model linearizes about (object frame)",
                    balanced=bool(equilibrium["balanced"]), force_residual=equilibrium["force_rel"],
                    torque_residual=equilibrium["torque_rel"], equilibrium_rtol=float(opts["equilibrium_rtol"]))
    eq.add("net_force", equilibrium["net_force"], "N", "F1 + F2 (zero: F1 + R0 F2 = 0 in C1)", labels=(XYZ,))
    eq.add("net_torque", equilibrium["net_torque"], "N·m", "Σ r_i × F_i about the centre of mass", labels=(XYZ,))
    eq.add("torque_residual", equilibrium["torque_residual"], "N·m",
           "net torque minus its part along the normals (taken by friction): must be zero", labels=(XYZ,))

    summary = ["remaining_eigenvalues", "eigenvalues"]
    special = special_class(grasp, C, r, F, kappa, K_r, M11, R22, k, opts)
    root.attrs["special_class"] = special is not None
    if special is not None:
        add_special_class(root, special, lam, opts)
        summary = ["special_class/conditions", "special_class/eigenvalues", "eigenvalues"]
    root.attrs.update(
        summary=", ".join(summary),
        summary_attrs="max_real_part, stability_tolerance, structural_zeros, structural_zeros_reason, "
                      "special_class, closed_form_verdict, equilibrium, dissipation",
        summary_tables="contacts")
    Verdict(verdict=verdict, stable=verdict == "stable", margin=float(signed_margin(-max_re, verdict == "stable")),
            margin_name=MARGIN_NAME, margin_units="1/s", reason=verdict_reason(verdict, max_re, tol, n_zero)).write(root)
    return root


MARGIN_NAME = "−max Re λ of the remaining spectrum"  # clipped to ≤ 0 where not stable (verdict.signed_margin)


def verdict_reason(verdict: str, max_re: float, tol: float, n_zero: int) -> str:
    """The verdict in words: the largest real part of the remaining spectrum against its band.

    >>> verdict_reason("stable", -2.5, 1e-9, 2)
    'stable: every eigenvalue of the contact dynamics decays, max Re λ = -2.5 1/s (2 structural zeros removed)'
    """
    removed = f" ({n_zero} structural zeros removed)" if n_zero else ""
    if verdict == "stable":
        return f"stable: every eigenvalue of the contact dynamics decays, max Re λ = {max_re:.3g} 1/s{removed}"
    if verdict == "unstable":
        return f"unstable: a contact-point mode grows, max Re λ = {max_re:.3g} 1/s{removed}"
    return (f"{verdict}: max Re λ = {max_re:.3g} 1/s is within the zero band ±{tol:.3g} 1/s "
            f"(stability_rtol × max |λ|){removed}, so the linearisation cannot decide")


def reduced_units(n_pos: int, n_vel: int) -> np.ndarray:
    """Units of A_reduced: its state is n_pos rotations (rad) then n_vel rates (rad/s)."""
    kinds = ["rad"] * n_pos + ["rad/s"] * n_vel
    table = {("rad", "rad"): "1/s", ("rad", "rad/s"): "1", ("rad/s", "rad"): "1/s²", ("rad/s", "rad/s"): "1/s"}
    return np.array([[table[(a, b)] for b in kinds] for a in kinds])


def state_units() -> np.ndarray:
    """Units of A's entries: d(rad)/dt per rad is 1/s, per rad/s is 1; d(rad/s)/dt per rad is
    1/s², per rad/s is 1/s."""
    u = np.empty((8, 8), dtype=object)
    u[:4, :4], u[:4, 4:], u[4:, :4], u[4:, 4:] = "1/s", "1", "1/s²", "1/s"
    return u.astype(str)


def structural_reason(k: int, dissipation: str) -> str:
    """Why A has its structural zeros, in one sentence for the report."""
    geometry = ("diametrically opposed contacts: P = [[I, R22], [R22ᵀ, I]] has 2 null directions w"
                if k == 2 else "the two tangent planes share a line: P = [[I, R22], [R22ᵀ, I]] has 1 null direction w")
    if dissipation == "coupled":
        return (f"{geometry}; along w both contacts roll alike in opposite absolute directions with no net "
                f"torque, so wᵀΔθ̇ is conserved ({k} Jordan block(s) of size 2 at 0, harmless)")
    return f"{geometry}; each is a left null vector of G, so wᵀ(Δθ̇ − D Δθ) is conserved ({k} zero(s))"


def equilibrium_residual(C: np.ndarray, positions: np.ndarray, com: np.ndarray, F: np.ndarray,
                         rtol: float) -> dict:
    """Net force and torque about the centre of mass (object frame), and the part of the torque
    that friction about the two normals cannot take; balanced when both are below ``rtol``
    relative to the largest force (times the largest lever arm for the torque).

    C (..., 2, 3, 3) and positions (..., 2, 3) m: one geometry, or one per point; com (..., 3) m,
    F (..., 2, 3) N in C_i; every entry of the result has the leading shape (...)."""
    F_obj = np.einsum("...cij,...cj->...ci", C, F)
    arms = positions - np.asarray(com)[..., None, :]
    net_force = F_obj.sum(-2)
    net_torque = np.cross(arms, F_obj).sum(-2)
    U, sigma, _ = np.linalg.svd(np.swapaxes(C[..., :, :, 2], -1, -2))  # columns z1, z2
    # a basis of span(z1, z2), friction takes it: the second direction only where z1, z2 are not parallel
    normals = U[..., :, :2] * (sigma > 1e-9 * sigma[..., :1])[..., None, :]
    residual = net_torque - ((net_torque[..., None, :] @ normals) @ np.swapaxes(normals, -1, -2))[..., 0, :]
    f_scale = np.max(tol.norm(F), axis=-1)
    t_scale = f_scale * np.maximum(np.max(tol.norm(arms), axis=-1), 1e-300)
    f_res, t_res = tol.norm(net_force), tol.norm(residual)
    with np.errstate(divide="ignore", invalid="ignore"):
        force_rel, torque_rel = f_res / f_scale, t_res / t_scale
    return {"net_force": net_force, "net_torque": net_torque, "torque_residual": residual,
            "force_rel": force_rel, "torque_rel": torque_rel,
            "balanced": tol.within(f_res, f_scale, rtol) & tol.within(t_res, t_scale, rtol)}


def inseparable_message(residual: float, geometry_rtol: float) -> str:
    """Why the structural zeros could not be removed (``residual`` from :func:`invariance_residual`)."""
    return (f"the structural zero eigenvalues could not be separated exactly (invariance residual "
            f"{residual:.3g}); contacts that are only nearly opposed need a smaller analyses.{NAME}.geometry_rtol "
            f"(now {geometry_rtol:g})")


def equilibrium_check(rej: Rejections, path: str, equilibrium: dict, rtol: float) -> Rejections:
    """The forces must be in equilibrium (``equilibrium`` from :func:`equilibrium_residual`, on
    the stack of ``rej``'s points): the message gives the residual force and torque."""
    f, t = equilibrium["net_force"], equilibrium["torque_residual"]
    rej.check(equilibrium["balanced"], path, lambda i: (
        f"the contact forces are not in equilibrium: net force ({f[i, 0]:.4g}, {f[i, 1]:.4g}, {f[i, 2]:.4g}) N and "
        f"net torque not taken by friction about the normals ({t[i, 0]:.4g}, {t[i, 1]:.4g}, {t[i, 2]:.4g}) N·m "
        f"(object frame; tolerance {rtol:g} relative); adjust the forces or set "
        f"analyses.contact-dynamics.allow_unbalanced: true"))
    return rej


def special_class(grasp, C, r, F, kappa, K_r, M11, R22, k: int, opts: dict) -> dict | None:
    """The data of the closed form when the grasp is of the special class of Sec. 4.4, else None.

    Conditions (each within ``geometry_rtol``): no tangential force; diametrically opposed
    contacts; the centre of mass on the line of the contacts, midway (r_1 = r_2 = [0, 0, r]);
    the same relative curvature seen from both sides (K_r,1 = R22 K_r,2 R22ᵀ); K_r,1 and M11
    simultaneously diagonal (they commute); equal κ_f F_n at both contacts.
    """
    rtol = opts["geometry_rtol"]
    F_n = -F[:, 2]
    lengths = np.linalg.norm(r, axis=-1)
    K_scale = np.max(np.abs(K_r[0]))
    M_scale = np.max(np.abs(M11))
    K2_seen = R22 @ K_r[1] @ R22.T
    checks = (
        k == 2,
        np.all(np.abs(F[:, :2]) <= rtol * F_n[:, None]),
        np.all(np.abs(r[:, :2]) <= rtol * lengths[:, None]),
        abs(r[0, 2] - r[1, 2]) <= rtol * np.max(lengths),
        np.all(np.abs(K_r[0] - K2_seen) <= rtol * K_scale),
        np.all(np.abs(K_r[0] @ M11 - M11 @ K_r[0]) <= rtol * K_scale * M_scale),
        abs(kappa[0] * F_n[0] - kappa[1] * F_n[1]) <= rtol * max(kappa[0] * F_n[0], kappa[1] * F_n[1], 1e-300),
    )
    if not all(checks):
        return None
    Q = principal_axes(K_r[0], M11)
    k_xy = np.einsum("ij,ik,kj->j", Q, K_r[0], Q)  # k_x, k_y along q_x, q_y
    m_xy = np.einsum("ij,ik,kj->j", Q, M11, Q)  # inverse inertia about q_x, q_y
    # a rotation about q_x moves the contact along J q_x = q_y, so m_x pairs with k_y
    k_perp = k_xy[::-1]
    return {"Q": Q, "k": k_xy, "m": m_xy, "k_perp": k_perp, "r": float(r[0, 2]), "F_n": float(F_n[0]),
            "kappa": float(kappa[0])}


def add_special_class(root: Group, sc: dict, remaining: np.ndarray, opts: dict) -> None:
    """``special_class``: the closed-form spectrum and conditions beside the numerical result."""
    closed = sorted_spectrum(special_class_eigenvalues(sc["m"], sc["k_perp"], sc["r"], sc["F_n"], sc["kappa"],
                                                       opts["dissipation"]))
    numerical = match_spectra(closed, remaining)
    scale = np.max(np.abs(closed))
    diff = float(np.max(np.abs(numerical - closed)) / scale) if scale > 0 else 0.0
    radius = 1.0 / sc["k"]
    margin = radius - sc["r"]
    rtol = opts["stability_rtol"]
    holds = margin > rtol * np.maximum(radius, abs(sc["r"]))
    on_boundary = np.abs(margin) <= rtol * np.maximum(radius, abs(sc["r"]))
    damped = sc["kappa"] * sc["F_n"] > 0
    if np.all(holds) and damped:
        closed_verdict = "stable"
    elif np.any(~holds & ~on_boundary):
        closed_verdict = "unstable"
    else:
        closed_verdict = "borderline"
    g = root.group("special_class", "the grasp is of the special class of Sec. 4.4: closed form beside the numbers",
                   r=sc["r"], F_n=sc["F_n"], rolling_resistance=sc["kappa"],
                   closed_form_verdict=closed_verdict, max_relative_difference=diff,
                   condition_x="1/k_x > r: " + ("holds" if holds[0] else "fails"),
                   condition_y="1/k_y > r: " + ("holds" if holds[1] else "fails"))
    root.attrs["closed_form_verdict"] = closed_verdict
    root.attrs["closed_form_difference"] = diff
    g.add("principal_axes", sc["Q"], "1", "columns q_x, q_y (in C1's x, y) diagonalising K_r,1 and M11",
          labels=(XY, XY))
    g.add("k", sc["k"], "1/m", "principal relative curvatures k_x, k_y along q_x, q_y", labels=(XY,))
    g.add("m", sc["m"], "1/(kg·m²)", "m1, m2: M11 on q_x, q_y (inverse inertia about them)", labels=(XY,))
    cond = np.column_stack([radius, np.full(2, sc["r"]), margin])
    g.add("conditions", cond, "m", "1/k_x > r and 1/k_y > r: the radius of relative curvature against the "
          "distance r from the centre of mass to each contact (stable iff both margins > 0 and κ_f F_n > 0)",
          labels=(("1/k_x > r", "1/k_y > r"), ("1/k", "r", "1/k − r")))
    g.add("conditions_hold", holds, "1", "whether 1/k_x > r, 1/k_y > r", labels=(("x", "y"),))
    pair = np.column_stack([closed, numerical])
    g.add("eigenvalues", pair, "1/s", "closed form (notes: m F_n (−κ ± sqrt(κ² − 2(1/k − r)/(m F_n))) "
          + ("" if opts["dissipation"] == "coupled" else "local variant ") + "beside the remaining spectrum",
          labels=(None, ("closed form", "numerical")))


# --- the stacked core, and the sweep hook ----------------------------------------------------
#
# ``graspcli sweep`` rebuilds the spec once with the swept fields as (P,) arrays — the section's
# own builder (graspcli.spec.stack.build_stack), whose checks give each point's rejection with
# analyze's field path and words — and hands that stacked model to evaluate, analyze's core,
# through stacked_grasp, the stacker of a batch of specs. The builder vectorizes the section's
# physical leaves (curvatures of every form, forces, rolling resistances, the inertia of every
# form with its masses, object.mass and object.inertia included, the centre of mass); the
# contact geometry (positions, normals, tangents: the frames, R0 and the structural zeros), a
# shape's surface and the analyzer's options are evaluated point by point. Each point gets what
# the per-point path gives: the analyzer's SpecErrors "invalid", its NumericalErrors "failed",
# each with a message.

SWEEP_MARGIN = {"margin_name": MARGIN_NAME, "margin_units": "1/s", "eigen_units": "1/s"}


def _stack_figures(stack, options: dict) -> SweepFigures:
    """SweepFigures of the analyzer at the P points of ``stack`` (the spec rebuilt with its swept
    fields as (P,) arrays, :class:`graspcli.spec.stack.StackedSpec`): verdict, margin −max Re λ
    (1/s), the 8 eigenvalues of A (1/s) and why a point is invalid or failed."""
    messages = stack.rejections.text().astype(object)
    if not stack.valid.any():  # nothing to evaluate: every point is the builder's "invalid"
        return SweepFigures(verdict=np.full(stack.size, "invalid"), stable=np.zeros(stack.size, bool),
                            margin=np.full(stack.size, np.nan), eigenvalues=np.full((stack.size, 8), np.nan, complex),
                            messages=messages.astype(str), **SWEEP_MARGIN)
    ev = evaluate(stacked_grasp([stack.spec.sections[SECTION]], [stack.size], messages), {**DEFAULTS, **options})
    verdict = ev.verdict.astype(str)
    stable = verdict == "stable"
    return SweepFigures(verdict=verdict, stable=stable, margin=np.where(ev.decided, signed_margin(-ev.max_re, stable),
                                                                        np.nan),
                        eigenvalues=ev.eigenvalues, messages=ev.messages().astype(str), **SWEEP_MARGIN)


#: ``graspcli sweep``'s vectorized hook: SweepFigures at every point of the overrides (field path
#: → (P,) values, SI), or None when the swept fields are evaluated point by point (see above).
sweep = stacked_sweep(_stack_figures)


class BatchedGrasp:
    """The grasp at P points (SI units, as in
    :class:`graspcli.spec.contact_dynamics.ContactDynamicsGrasp`) and why a point is invalid
    input ("" where it is valid). The geometry is one for all points (leading axis 1, a sweep)
    or one per point (P specs). Invalid points carry a valid point's values, so that every
    kernel stays defined on the whole stack."""

    def __init__(self, frames, positions, K_object, K_finger, force, rolling_resistance, center_of_mass,
                 inertia, messages):
        self.frames = frames  # (1 or P, 2, 3, 3) C_i, columns x_i, y_i, z_i in the object frame
        self.positions = positions  # (1 or P, 2, 3) m
        self.K_object = K_object  # (P, 2, 2, 2) 1/m
        self.K_finger = K_finger  # (P, 2, 2, 2) 1/m
        self.force = force  # (P, 2, 3) N in C_i
        self.rolling_resistance = rolling_resistance  # (P, 2) m·s
        self.center_of_mass = center_of_mass  # (P, 3) m
        self.inertia = inertia  # (P, 3, 3) kg·m²
        self.messages = messages  # (P,) object: the first check a point fails, "" if none


def stacked_grasp(grasps, sizes=None, messages=None) -> BatchedGrasp:
    """Built models of the section as one stack of P = Σ sizes points: P specs' models of one
    point each (analyze_stack), or models whose leaves carry a leading axis of their size where
    a swept field moves them (a sweep: one model, :func:`graspcli.spec.stack.build_stack`); a
    leaf without that axis holds for each of its model's points. The geometry of a single model
    that no swept field moves stays one for every point (leading axis 1). ``messages`` (P,) says
    why a point is invalid ("" where valid, the default); an invalid point takes the first valid
    point's leaves (there must be one), so that every kernel stays defined on the whole stack."""
    sizes = [1] * len(grasps) if sizes is None else list(sizes)
    P = sum(sizes)

    def points(leaf, shape: tuple, per_contact: bool = True, geometry: bool = False) -> np.ndarray:
        """(P, [contacts,] *shape) of ``leaf(model)`` (a list over the contacts when ``per_contact``)."""
        values = [leaf(g) for g in grasps]
        if len(values) == P or geometry and len(values) == 1:  # no model may have a stack axis: try one array
            try:
                out = np.array(values, float)
            except ValueError:  # ragged: a leaf carries a stack axis
                out = None
            if out is not None and out.shape[1:] == ((len(values[0]),) if per_contact else ()) + shape:
                return out  # one value per point (P specs), or one geometry for all the points
        if per_contact:
            return np.concatenate([np.stack([full(c, n, shape) for c in v], 1) for v, n in zip(values, sizes)])
        return np.concatenate([full(v, n, shape) for v, n in zip(values, sizes)])

    def contacts(attr: str, shape: tuple, geometry: bool = False) -> np.ndarray:
        return points(lambda g: [getattr(c, attr) for c in g.contacts], shape, geometry=geometry)

    leaves = [contacts("frame", (3, 3), True), contacts("position", (3,), True), contacts("K_object", (2, 2)),
              contacts("K_finger", (2, 2)), contacts("force", (3,)), contacts("rolling_resistance", ()),
              points(lambda g: g.center_of_mass, (3,), False), points(lambda g: g.inertia, (3, 3), False)]
    messages = np.full(P, "", dtype=object) if messages is None else messages
    bad = messages != ""
    if bad.any():
        first = int(np.flatnonzero(~bad)[0])
        leaves = [np.where(bad.reshape((P,) + (1,) * (v.ndim - 1)), v[first], v) if len(v) == P else v
                  for v in leaves]
    return BatchedGrasp(*leaves, messages)


def _eigenvalues_rows(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues of each matrix of the stack X (P, n, n) and why they did not converge (""
    where they did); a stack with one failure is redone row by row so that only that point fails."""
    try:
        return np.linalg.eigvals(X), np.full(len(X), "", dtype=object)
    except np.linalg.LinAlgError:
        lam = np.full(X.shape[:-1], np.nan, dtype=complex)
        why = np.full(len(X), "", dtype=object)
        for p in range(len(X)):
            try:
                lam[p] = np.linalg.eigvals(X[p])
            except np.linalg.LinAlgError as exc:
                why[p] = str(exc)
        return lam, why


class Evaluation:
    """What :func:`evaluate` finds at P points, arrays (P, ...) (the geometry's (1 or P, ...)) in
    SI units, as analyze reports them.

    ``verdict``: "stable", "unstable", "borderline", "invalid" (the builder's checks of a sweep
    point, or the equilibrium check: analyze's SpecError at ``error_path``) or "failed"
    (analyze's NumericalError); ``error`` says why ("" where decided). What has the size of the
    structural zeros (k = 1 or 2 null directions) is kept per k in ``parts``: :meth:`structural`.
    """

    def __init__(self, **arrays):
        self.__dict__.update(arrays)

    @property
    def decided(self) -> np.ndarray:
        """(P,) bool: the points analyze gives a tree for."""
        return (self.verdict != "invalid") & (self.verdict != "failed")

    def structural(self, i: int) -> tuple:
        """(W, S, A_red, remaining spectrum) of the decided point ``i``."""
        for pts, W, S, A_red, ok, lam in self.parts:
            j = int(np.searchsorted(pts, i))
            if j < len(pts) and pts[j] == i:
                return (W[0 if len(W) == 1 else j], S[0 if len(S) == 1 else j], A_red[j],
                        lam[int(np.searchsorted(ok, i))])
        raise KeyError(i)

    def messages(self) -> np.ndarray:
        """(P,) why each point is invalid or failed, as a sweep records analyze's errors ("" elsewhere):
        the builder's messages as they are, analyze's errors with their field path or its name."""
        out = self.error.copy()  # "" where decided; the builder's messages carry their path already
        for i in np.flatnonzero(self.error_path != ""):
            out[i] = f"{self.error_path[i]}: {self.error[i]}"
        for i in np.flatnonzero(self.verdict == "failed"):
            if self.error[i] != NOT_FINITE:  # a non-finite A without analyze's prefix: a test of the hook pins it
                out[i] = f"{NAME}: {self.error[i]}"
        return out


def evaluate(g: BatchedGrasp, opts: dict) -> Evaluation:
    """The analyzer on the grasp at P points, in analyze's order: the builder's verdict on a
    sweep point (``g.messages``), A of eq. (14) finite, the equilibrium check (unless
    allow_unbalanced), the structural zeros separated exactly, the eigenvalues of A on their
    complement, the verdict (max Re λ against stability_rtol·max|λ|)."""
    C, pos = g.frames, g.positions
    F = g.force
    P = len(F)
    dissipation = opts["dissipation"]
    K_r = relative_curvature(g.K_object, g.K_finger)
    r = lever_arm(C, pos, g.center_of_mass[:, None, :])
    T_att, T_rep = attractive_torque_matrix(K_r, F), repulsive_torque_matrix(r, F)
    T = T_att + T_rep
    rate = rolling_resistance_rate(g.rolling_resistance, F)
    R0, p0 = contact_frames_transform(C[:, 0], pos[:, 0], C[:, 1], pos[:, 1])
    R22 = R0[..., :2, :2]
    M = inertia_in_contact_frame(g.inertia, C[:, 0])
    M11, M22 = acceleration_maps(M, R0)
    A = dynamics_matrix(M11, M22, R22, T[:, 0], T[:, 1], rate[:, 0], rate[:, 1], dissipation)

    verdict = np.where(g.messages != "", "invalid", "").astype("U10")  # str: compared at every point
    error_path, error = np.full(P, "", dtype=object), g.messages.copy()
    broken = (verdict == "") & ~np.all(np.isfinite(A), axis=(-2, -1))
    verdict[broken], error[broken] = "failed", NOT_FINITE
    rtol = opts["equilibrium_rtol"]
    equilibrium = equilibrium_residual(C, pos, g.center_of_mass, F, rtol)
    if not opts["allow_unbalanced"]:
        judged = {**equilibrium, "balanced": equilibrium["balanced"] | (verdict != "")}
        rej = equilibrium_check(Rejections(P), f"{SECTION}.contacts", judged, rtol)
        bad = ~rej.valid
        verdict[bad], error_path[bad], error[bad] = "invalid", rej.paths[bad], rej.messages[bad]
    A_safe = np.where((verdict != "")[:, None, None], 0.0, A)  # keep the stacked linear algebra finite

    k = np.broadcast_to(structural_null_count(R22, opts["geometry_rtol"]), (P,))
    parts = []  # per count of structural zeros: its points and their W, S, A_red, remaining spectra
    invariance = np.full(P, np.nan)
    eigenvalues = np.full((P, 8), np.nan, dtype=complex)
    tolerance, max_re = np.full(P, np.nan), np.full(P, np.nan)
    shared = len(C) == 1  # one geometry (a sweep): W and, when coupled, S are the same at every point
    for kv in np.unique(k):
        pts = np.flatnonzero(k == kv)
        geo = slice(None) if shared else pts
        Wk = structural_null_directions(R22[geo], int(kv))
        Ak = A_safe if len(pts) == P else A_safe[pts]  # one count of zeros (always in a sweep): no copy
        # coupled: S = blkdiag(E, E) follows from the geometry alone; local: from A's D blocks too
        Sk = structural_complement(rigid_rotation_basis(R0[geo], int(kv)), Wk,
                                   Ak if dissipation == "local" or not shared else Ak[:1], dissipation)
        Ak_red = restrict(Ak, Sk)
        with np.errstate(invalid="ignore"):  # 0/0 at the points judged already (A zeroed), masked below
            residual = invariance_residual(Ak, Sk)
        invariance[pts] = residual
        inseparable = (verdict[pts] == "") & ~(residual <= INVARIANCE_LIMIT)
        for j in np.flatnonzero(inseparable):  # rare: formatted one by one
            verdict[pts[j]], error[pts[j]] = "failed", inseparable_message(residual[j], opts["geometry_rtol"])
        ok = np.flatnonzero(verdict[pts] == "")
        lam = np.zeros((0, Ak_red.shape[-1]), dtype=complex)
        if ok.size:
            red, why = _eigenvalues_rows(Ak_red[ok])
            for j in np.flatnonzero(why != ""):
                verdict[pts[ok[j]]], error[pts[ok[j]]] = "failed", f"eigenvalues of A did not converge: {why[j]}"
            ok, lam = ok[why == ""], sorted_spectrum(red[why == ""])
            eigenvalues[pts[ok]] = full_spectrum(lam, 8)
            verdict[pts[ok]], tolerance[pts[ok]], max_re[pts[ok]] = stability_verdict(lam, opts["stability_rtol"])
        parts.append((pts, Wk, Sk, Ak_red, pts[ok], lam))
    return Evaluation(verdict=verdict, error_path=error_path, error=error, frames=C, positions=pos, force=F,
                      kappa=g.rolling_resistance, K_r=K_r, lever_arm=r, T_att=T_att, T_rep=T_rep, T=T, rate=rate,
                      R0=R0, p0=p0, R22=R22, M=M, M11=M11, M22=M22, A=A, equilibrium=equilibrium, k=k, parts=parts,
                      invariance=invariance, eigenvalues=eigenvalues,
                      tolerance=tolerance, max_re=max_re)
