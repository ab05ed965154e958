"""What the sliding and rolling analyzers share: the constrained energy of one finger.

Paper Sec. 2–4 and Appendices B–D, on stacks of matrices (leading batch shape ``(...)``).
Sign conventions (reconstructed, see README "Conventions"):

- Object displacement ε = (x, y, ζ) (m, m, rad), A_o^b(ε) = A_o^b A_tr(ε).
- Contact wrench w = (f_x, f_y, n) in Σ_Lf (N, N, N·m), defined by τ = ∂U_i/∂q = Jᵀ w; a pushing
  finger has f_x = −|f|, and the finger's wrench on the object is G_i = B_o^Lfᵀ w (eq. 39).
- Contact coordinates α = (α_o, α_f) (m): arc lengths on the object and on the fingertip;
  rolling is α_f = −α_o, i.e. α = z α_o with z = (1, −1) (eq. 42).
- The full coordinates of one finger are x = (ε, α_o, α_f, q_d) (3 + 2 + N). The energy's
  second-order form on the constraint's tangent space is Tᵀ W T, with W holding S_κ on
  (ζ, α_o, α_f) and S_a + S_g + S_f on q_d (eq. 31), and T the map from the reduced
  coordinates (ε, t) onto x: t = (α, β) for sliding, (α_o, β) for rolling, β = E_q q_d (eq. 21).
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass

import numpy as np

from graspcli import kinematics as kin
from graspcli.analyzers import small_matrix as small
from graspcli.analyzers import tolerance as tol
from graspcli.errors import NumericalError

from graspcli.spec.model import PlanarFinger

Z_ROLL = np.array([1.0, -1.0])  # α = z α_o under pure rolling (eq. 42)


@dataclass
class FingerInputs:
    """The arrays one finger contributes, at the initial state (batched, SI units)."""

    name: str
    J: np.ndarray  # (..., 3, N) body Jacobian of Σ_Lf in Σ_Lf (eq. 23)
    B: np.ndarray  # (..., 3, 3) B_o^Lf: object twist → twist at the contact in Σ_Lf
    p_o: np.ndarray  # (..., 2) object centre in Σ_Lf (m)
    kappa_o: np.ndarray  # (...,) 1/m
    kappa_f: np.ndarray  # (...,) 1/m
    w: np.ndarray  # (..., 3) contact wrench in Σ_Lf
    stiffness: np.ndarray  # (..., N) joint spring gains s_a
    prismatic: np.ndarray  # (N,) bool
    tau_g: np.ndarray  # (..., N) gravity joint torque (Appendix B.1)
    S_g: np.ndarray  # (..., N, N) gravity joint stiffness (Appendix B.1)
    tip_in_object: np.ndarray  # (..., 3, 3) Σ_Lf in the object frame

    @property
    def n_joints(self) -> int:
        return self.J.shape[-1]


def finger_inputs(finger: PlanarFinger, object_pose: np.ndarray, gravity: np.ndarray) -> FingerInputs:
    """Evaluate one finger of the model at its initial state (batch shape ``()``); the stack of
    one of :func:`finger_inputs_stack`. ``object_pose`` is not needed (the contact frame is
    given in the object frame) and kept for the callers' symmetry."""
    stacked = finger_inputs_stack([finger], np.asarray(gravity, float)[None])
    return dataclasses.replace(stacked, **{name: getattr(stacked, name)[0] for name in STACKED_INPUTS})


#: The fields of :class:`FingerInputs` that carry the stack axis (``prismatic``, ``name`` do not).
STACKED_INPUTS = ("J", "B", "p_o", "kappa_o", "kappa_f", "w", "stiffness", "tau_g", "S_g", "tip_in_object")


def finger_inputs_stack(fingers: list[PlanarFinger], gravity: np.ndarray) -> FingerInputs:
    """One finger of grasps of one structure (same joint kinds) at its initial state, as one stack:
    K grasps of one point each (a batch: leading axis K), or one stacked grasp whose leaves — joint
    gains, masses and link centres, curvatures, forces — are (P,) where swept (a sweep: leading axis
    1 or P, see :func:`stack_leaf`; its frames are one point's). ``gravity`` (K or 1 or P, 2 or 3)
    m/s² in the base frame."""
    N = len(fingers[0].joints)
    fixed = [np.stack([f.joints[j].fixed for f in fingers]) for j in range(N)]
    frames = kin.chain_frames(np.stack([f.base for f in fingers]), fixed)
    tip_b = frames[..., -1, :, :] @ np.stack([f.tip for f in fingers])
    prismatic = np.array([j.kind == "prismatic" for j in fingers[0].joints])
    J = kin.finger_jacobian(frames, tip_b, prismatic)
    tip_o = np.stack([f.contact.fingertip_frame for f in fingers])
    obj_in_tip = kin.inverse(tip_o)  # A_o^Lf
    masses = stack_leaf([[j.mass for j in f.joints] for f in fingers], (N,))
    coms = stack_leaf([[j.com for j in f.joints] for f in fingers], (N, 2))
    tau_g, S_g = gravity_joint_terms(frames, masses, coms, np.asarray(gravity, float)[..., :2], prismatic)
    return FingerInputs(
        name=fingers[0].name,
        J=J,
        B=kin.twist_map(obj_in_tip),
        p_o=obj_in_tip[..., :2, 2],
        kappa_o=stack_leaf([f.contact.kappa_object for f in fingers]),
        kappa_f=stack_leaf([f.contact.kappa_finger for f in fingers]),
        w=stack_leaf([f.contact.wrench for f in fingers], (3,)),
        stiffness=stack_leaf([[j.stiffness for j in f.joints] for f in fingers], (N,)),
        prismatic=prismatic,
        tau_g=tau_g,
        S_g=S_g,
        tip_in_object=tip_o,
    )


def stack_leaf(values: list, shape: tuple = ()) -> np.ndarray:
    """One model leaf of K grasps as one stack: (K, *shape) when each grasp gives one point's
    value of ``shape`` (a batch); for one stacked grasp (K = 1) its value with a leading axis,
    (1, *shape), or (P, *shape) where swept. A value may be a list of such leaves (one per joint),
    stacked along the first axis of ``shape``.

    >>> stack_leaf([[1.0, 2.0], [3.0, 4.0]], (2,)).shape, stack_leaf([[1.0, np.array([2.0, 5.0])]], (2,)).tolist()
    ((2, 2), [[1.0, 2.0], [1.0, 5.0]])
    """
    try:
        out = np.array(values, float)
        if out.shape == (len(values),) + tuple(shape):
            return out
    except ValueError:  # a (P,) leaf beside one point's numbers
        pass
    if len(values) != 1:
        raise ValueError("a stack of grasps takes one point from each, or one grasp with stacked leaves")
    (value,) = values
    if isinstance(value, (list, tuple)):  # one leaf per joint, (P,) where swept
        parts = np.broadcast_arrays(*[np.asarray(v, float) for v in value])
        value = np.stack(parts, axis=parts[0].ndim - len(shape) + 1)
    value = np.asarray(value, float)
    return value if value.ndim > len(shape) else value[None]


def contact_matrix(kappa_o, kappa_f) -> np.ndarray:
    """K_i = [[0, 0], [−1, −1], [κ_o, −κ_f]] (eq. 23): contact-coordinate motion in Σ_Lf.

    >>> contact_matrix(100.0, 200.0).tolist()
    [[0.0, 0.0], [-1.0, -1.0], [100.0, -200.0]]
    """
    ko, kf = np.broadcast_arrays(np.asarray(kappa_o, float), np.asarray(kappa_f, float))
    K = np.zeros(ko.shape + (3, 2))
    K[..., 1, :] = -1.0
    K[..., 2, 0] = ko
    K[..., 2, 1] = -kf
    return K


def s_kappa(w: np.ndarray, p_o: np.ndarray, kappa_o, kappa_f) -> np.ndarray:
    """S_κ on (ζ, α_o, α_f) (Appendix B.2), shape ``(..., 3, 3)``.

    S_κ = [[fᵀ p_o^Lf, f_x, f_x], [f_x, κ_o f_x, κ_o f_x], [f_x, κ_o f_x, −κ_f f_x]], f = (f_x, f_y).
    Units: N·m, N, N/m.
    """
    fx = w[..., 0]
    ko = np.asarray(kappa_o, float)
    kf = np.asarray(kappa_f, float)
    S = np.empty(np.broadcast_shapes(fx.shape, ko.shape, kf.shape) + (3, 3))
    S[..., 0, 0] = np.einsum("...i,...i->...", w[..., :2], p_o)
    S[..., 0, 1:] = fx[..., None]
    S[..., 1:, 0] = fx[..., None]
    S[..., 1, 1] = S[..., 1, 2] = S[..., 2, 1] = ko * fx
    S[..., 2, 2] = -kf * fx
    return S


def s_f(J: np.ndarray, prismatic: np.ndarray, w: np.ndarray) -> np.ndarray:
    """S_f (Appendix B.2): S_f[j, k] = ω_min(j,k) · Jv_max(j,k)ᵀ Ω f, shape ``(..., N, N)``.

    ω = 1 for a revolute joint, 0 for a prismatic one; Jv is the translational part of J.
    """
    N = J.shape[-1]
    omega = np.where(np.asarray(prismatic, bool), 0.0, 1.0)
    Of = np.einsum("ij,...j->...i", kin.OMEGA, w[..., :2])
    c = np.einsum("...in,...i->...n", J[..., :2, :], Of)  # (..., N)
    jj, kk = np.meshgrid(np.arange(N), np.arange(N), indexing="ij")
    lo, hi = np.minimum(jj, kk), np.maximum(jj, kk)
    return omega[lo] * c[..., hi]


def gravity_joint_terms(frames: np.ndarray, masses: np.ndarray, coms: np.ndarray,
                        g_base: np.ndarray, prismatic: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """τ_g and S_g of the link weights (Appendix B.1), with U_g = −Σ m_j gᵀ p_gj.

    τ_g[k] = −Σ_{j≥k} m_j (v_k u1ᵀ g^{ik} + ω_k p_gj^{ik} × g^{ik}),
    S_g[k, l] = ω_min(k,l) c_max(k,l), c_l = Σ_{j≥l} m_j (ω_l p_gj^{il} − v_l u2)ᵀ g^{il},
    where ``·^{ik}`` is expressed in joint frame ik. ``frames`` (..., N, 3, 3), ``masses`` (..., N)
    kg, ``coms`` (..., N, 2) m in their own joint frames, ``g_base`` (..., 2) m/s². Units N·m or N.
    """
    N = frames.shape[-3]
    omega = np.where(np.asarray(prismatic, bool), 0.0, 1.0)
    v = 1.0 - omega
    coms = np.asarray(coms, float)
    com_h = np.concatenate([coms, np.ones(coms.shape[:-1] + (1,))], axis=-1)
    com_b = np.einsum("...nij,...nj->...ni", frames, com_h)[..., :2]  # link centres in base
    masses, g_base = np.asarray(masses, float), np.asarray(g_base, float)
    # a swept mass, link centre or gravity stacks one chain's frames
    batch = np.broadcast_shapes(frames.shape[:-3], masses.shape[:-1], coms.shape[:-2], g_base.shape[:-1])
    tau = np.zeros(batch + (N,))
    c = np.zeros(batch + (N,))
    for k in range(N):
        Rk = frames[..., k, :2, :2]
        pk = frames[..., k, :2, 2]
        g_k = np.einsum("...ji,...j->...i", Rk, g_base)  # gravity in frame ik
        rel = np.einsum("...ji,...nj->...ni", Rk, com_b[..., k:, :] - pk[..., None, :])  # p_gj^{ik}
        m = masses[..., k:]
        tau[..., k] = -np.einsum("...n,...n->...", m, v[k] * g_k[..., 0][..., None]
                                 + omega[k] * kin.cross2(rel, g_k[..., None, :]))
        c[..., k] = np.einsum("...n,...n->...", m, omega[k] * np.einsum("...ni,...i->...n", rel, g_k)
                              - v[k] * g_k[..., 1][..., None])
    kk, ll = np.meshgrid(np.arange(N), np.arange(N), indexing="ij")
    S = omega[np.minimum(kk, ll)] * c[..., np.maximum(kk, ll)]
    return tau, S


def redundancy_basis(J: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """E_q, C and D of eqs. (21), (26), (27) for a finger with N ≥ 3 joints.

    E_n holds N − 3 unit-normalised independent rows of P = I − Jᵀ(JJᵀ)⁻¹J, taken in the order
    1, N, 2, N−1, … (rows 1 and N when two are needed, which reproduces the paper's printed
    conditions); E_q = (E_n E_nᵀ)⁻¹ E_n, D = E_nᵀ, C = Jᵀ(JJᵀ)⁻¹. Only the stability-condition
    Schur complements (eqs. 34b, 46b) depend on this choice; G, H and the b vectors do not.
    Returns E_q (..., N−3, N), C (..., N, 3), D (..., N, N−3).
    """
    N = J.shape[-1]
    JJt = J @ np.swapaxes(J, -1, -2)
    C = np.swapaxes(J, -1, -2) @ np.linalg.inv(JJt)
    P = np.eye(N) - C @ J
    m = N - 3
    order = []
    lo, hi = 0, N - 1
    while lo <= hi:
        order.append(lo)
        if hi != lo:
            order.append(hi)
        lo, hi = lo + 1, hi - 1
    batch = J.shape[:-2]
    chosen = np.zeros(batch + (m, N))
    ortho = np.zeros(batch + (m, N))  # Gram–Schmidt copy, to test independence
    count = np.zeros(batch, dtype=int)
    scale = np.maximum(np.linalg.norm(P, axis=(-1, -2)), 1e-300)
    for r in order:
        if m == 0:
            break
        row = P[..., r, :]
        resid = row - np.einsum("...kn,...k->...n", ortho, np.einsum("...kn,...n->...k", ortho, row))
        rn = np.linalg.norm(resid, axis=-1)
        take = (rn > 1e-9 * scale) & (count < m)
        idx = np.minimum(count, m - 1)
        sel = np.zeros(batch + (m,), bool)
        np.put_along_axis(sel, idx[..., None], take[..., None], axis=-1)
        unit = row / np.maximum(np.linalg.norm(row, axis=-1, keepdims=True), 1e-300)
        chosen = np.where(sel[..., None], unit[..., None, :], chosen)
        ortho = np.where(sel[..., None], (resid / np.maximum(rn, 1e-300)[..., None])[..., None, :], ortho)
        count = count + take
    En = chosen
    Eq = np.linalg.solve(En @ np.swapaxes(En, -1, -2), En) if m else En
    return Eq, C, np.swapaxes(En, -1, -2)


def full_hessian(fi: FingerInputs) -> np.ndarray:
    """W on x = (ε, α_o, α_f, q_d): S_κ on (ζ, α_o, α_f), S_a + S_g + S_f on q_d (eq. 31)."""
    N = fi.n_joints
    batch = np.broadcast_shapes(fi.J.shape[:-2], fi.w.shape[:-1], fi.kappa_o.shape, fi.kappa_f.shape,
                                fi.stiffness.shape[:-1], fi.S_g.shape[:-2])
    W = np.zeros(batch + (5 + N, 5 + N))
    W[..., 2:5, 2:5] = s_kappa(fi.w, fi.p_o, fi.kappa_o, fi.kappa_f)
    S = np.einsum("...n,nm->...nm", fi.stiffness, np.eye(N)) + fi.S_g + s_f(fi.J, fi.prismatic, fi.w)
    W[..., 5:, 5:] = S
    return W


def tangent_map(fi: FingerInputs, contact: str) -> tuple[np.ndarray, dict]:
    """T: reduced coordinates (ε, t) → full x = (ε, α_o, α_f, q_d), and the bases used.

    N ≥ 3: the paper's parametrisation, q_d = C B ε + C K α + D β (eq. 27), with α free
    (sliding) or α = z α_o (rolling). N < 3: the constraint J q_d = B ε + K α solved by
    least squares plus an orthonormal null-space basis (no β exists; whatever internal
    freedom remains is reduced). Raises NumericalError when the contact is over-constrained
    or the coefficient matrix of eq. (22) is singular.
    """
    J, B = fi.J, fi.B
    N = fi.n_joints
    K = contact_matrix(fi.kappa_o, fi.kappa_f)
    Zc = np.eye(2) if contact == "sliding" else Z_ROLL[:, None]
    KZ = K @ Zc  # (..., 3, n_a)
    n_a = Zc.shape[1]
    batch = np.broadcast_shapes(J.shape[:-2], K.shape[:-2])
    info: dict = {}
    if N >= 3:
        sv = np.linalg.svd(J, compute_uv=False)
        if np.any(sv[..., -1] <= 1e-10 * sv[..., 0]):
            raise NumericalError(
                f"finger {fi.name!r}: the coefficient matrix [J; E_q] of eq. (22) is singular "
                f"(the Jacobian has rank < 3 at this configuration)")
        Eq, C, D = redundancy_basis(J)
        info.update(E_q=Eq, C=C, D=D)
        n_t = n_a + N - 3
        T = np.zeros(batch + (5 + N, 3 + n_t))
        T[..., :3, :3] = np.eye(3)
        T[..., 3:5, 3:3 + n_a] = Zc
        T[..., 5:, :3] = C @ B
        T[..., 5:, 3:3 + n_a] = C @ KZ
        T[..., 5:, 3 + n_a:] = D
        return T, info
    A = np.concatenate([-KZ, np.broadcast_to(J, batch + J.shape[-2:])], axis=-1)  # (..., 3, n_a + N)
    n_u = A.shape[-1]
    U_, sv, Vt = np.linalg.svd(A)
    if n_u < 3 or np.any(sv[..., -1] <= 1e-10 * sv[..., 0]):
        raise NumericalError(
            f"finger {fi.name!r}: with {N} joint(s) the {contact} contact over-constrains the "
            f"object (the constraint J q = B ε + K α has rank < 3); give the finger more joints")
    Apinv = np.linalg.pinv(A)
    null = np.swapaxes(Vt[..., 3:, :], -1, -2)  # (..., n_u, n_u − 3)
    part = Apinv @ B  # (..., n_u, 3)
    n_t = n_u - 3
    T = np.zeros(batch + (5 + N, 3 + n_t))
    T[..., :3, :3] = np.eye(3)
    T[..., 3:5, :3] = Zc @ part[..., :n_a, :]
    T[..., 3:5, 3:] = Zc @ null[..., :n_a, :]
    T[..., 5:, :3] = part[..., n_a:, :]
    T[..., 5:, 3:] = null[..., n_a:, :]
    return T, info


@dataclass
class FingerReduction:
    """One finger reduced to the object displacement (eqs. 37–41 sliding, 51–54 rolling)."""

    T: np.ndarray  # (..., 5+N, 3+n_t) tangent map (ε, t) → x = (ε, α_o, α_f, q_d)
    U: np.ndarray  # (..., 3+n_t, 3+n_t) energy Hessian in reduced coordinates (ε, t)
    Q: np.ndarray  # (..., 3, n_t) = [∂t/∂εᵀ] (eq. 37 / 51)
    H: np.ndarray  # (..., 3, 3) finger stiffness
    G: np.ndarray  # (..., 3) finger wrench on the object centre
    n_alpha: int  # number of contact coordinates in t (2 sliding, 1 rolling)
    info: dict  # E_q, C, D when N ≥ 3

    @functools.cached_property
    def dx_de(self) -> np.ndarray:
        """(..., 5+N, 3) total derivative of x = (ε, α_o, α_f, q_d) along the reduced motion,
        T [I; ∂t/∂ε] (computed when asked: a sweep's verdicts do not need it)."""
        Q = self.Q
        return self.T @ np.concatenate([np.broadcast_to(np.eye(3), Q.shape[:-2] + (3, 3)), np.swapaxes(Q, -1, -2)],
                                       axis=-2)


def reduce_finger(fi: FingerInputs, contact: str, strict: bool = True) -> FingerReduction:
    """Eliminate the contact and redundant-joint coordinates of one finger.

    H_i = U_εε − U_εt U_tt⁻¹ U_tε, Q_i = −U_εt U_tt⁻¹ (eqs. 37, 40), G_i = B_o^Lfᵀ w (eq. 39).
    ``contact`` is "sliding" or "rolling". Units: H in N/m, N/rad, N·m/rad; G in N, N, N·m.
    A singular U_tt raises NumericalError, or with ``strict=False`` (sweeps) gives NaN at
    those batch entries only.
    """
    T, info = tangent_map(fi, contact)
    W = full_hessian(fi)
    U = np.swapaxes(T, -1, -2) @ W @ T
    Uet, Utt = U[..., :3, 3:], U[..., 3:, 3:]
    n_t = Utt.shape[-1]
    bad = np.zeros(U.shape[:-2], dtype=bool)
    if n_t:
        bad = ~(small.condition_1(Utt) <= SINGULAR_COND)  # NaN or inf: singular too
        if strict and np.any(bad):
            raise NumericalError(
                f"finger {fi.name!r}: the internal {contact} stiffness U_tt (eq. 33b / 45b) is singular")
        Utt = np.where(bad[..., None, None], np.eye(n_t), Utt)
        Q = -np.swapaxes(np.linalg.solve(Utt, np.swapaxes(Uet, -1, -2)), -1, -2)
        Q = np.where(bad[..., None, None], np.nan, Q)
    else:
        Q = np.zeros(Uet.shape)
    H = U[..., :3, :3] + Q @ np.swapaxes(Uet, -1, -2)
    H = 0.5 * (H + np.swapaxes(H, -1, -2))
    G = np.einsum("...ji,...j->...i", fi.B, fi.w)
    return FingerReduction(T=T, U=U, Q=Q, H=H, G=G, n_alpha=2 if contact == "sliding" else 1, info=info)


def stability_conditions(red: FingerReduction) -> dict[str, np.ndarray]:
    """The finger's second-order conditions (eqs. 34 sliding, 46 rolling).

    ``U_aa``: U_αα (2×2 sliding, 1×1 rolling) must be positive definite; ``schur``:
    U_ββ − U_βα U_αα⁻¹ U_αβ (N − 3 square) must be positive definite. When the finger has
    fewer than three joints, ``U_tt`` (all remaining internal freedom) is given instead.
    Batched; where U_αα is singular the Schur complement is NaN (U_αα's own condition decides there).
    """
    Utt = red.U[..., 3:, 3:]
    if "E_q" not in red.info:
        return {"U_tt": Utt}
    na = red.n_alpha
    Uaa, Uab, Ubb = Utt[..., :na, :na], Utt[..., :na, na:], Utt[..., na:, na:]
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):  # judged singular below, not warned
        inv, det = small.inverse(Uaa)
        scale = np.max(np.abs(Uaa), axis=(-1, -2)) ** na
        singular = ~np.isfinite(det) | (np.abs(det) <= 1e-14 * scale)
        inv = np.where(singular[..., None, None], 0.0, inv)
    schur = Ubb - np.swapaxes(Uab, -1, -2) @ inv @ Uab
    return {"U_aa": Uaa, "schur": np.where(singular[..., None, None], np.nan, schur)}


#: A finger's U_tt is singular beyond this condition number (1-norm).
SINGULAR_COND = 1e14


# --------------------------------------------------------------------------------------------
# Grasp level (paper Sec. 5): what both planar analyzers compute from the finger reductions.

def object_wrench(mass, object_pose: np.ndarray, gravity: np.ndarray, com=None) -> np.ndarray:
    """G_o = ∂U_o/∂ε of the object's weight (eq. 4, Appendix B.1): N, N, N·m.

    U_o = −m gᵀ p_c with the centre of mass p_c = p_o + R_o A_t(x, y) R(ζ) c, ``com`` = c (m, object
    frame; default the frame origin). With g_o = R_oᵀ g: G_o = (−m g_o, −m (c × g_o)), the weight's
    force and moment with the sign of an energy gradient. ``mass`` (kg), ``object_pose``,
    ``gravity`` (m/s²) and ``com`` may be stacks.

    >>> object_wrench(0.5, np.eye(3), np.array([0.0, -10.0]), com=np.array([0.01, 0.0])).tolist()
    [-0.0, 5.0, 0.05]
    """
    R = object_pose[..., :2, :2]
    g_o = np.einsum("...ji,...j->...i", R, np.asarray(gravity, float)[..., :2])
    c = np.zeros(2) if com is None else np.asarray(com, float)
    m = np.asarray(mass, float)[..., None]
    f = -m * g_o
    moment = -m[..., 0] * kin.cross2(c, g_o)
    batch = np.broadcast_shapes(f.shape[:-1], moment.shape)  # a swept centre of mass stacks the moment only
    return np.concatenate([np.broadcast_to(f, batch + (2,)), np.broadcast_to(moment, batch)[..., None]], axis=-1)


def object_stiffness(mass, object_pose: np.ndarray, gravity: np.ndarray, com=None) -> np.ndarray:
    """H_o = ∂²U_o/∂ε² of the object's weight (Appendix B.1): only H_o[ζ, ζ] = m g_oᵀ c (N·m/rad).

    Zero when the centre of mass is the object frame's origin (the paper's case); positive when
    it hangs below the origin along gravity (a pendulum). ``mass`` (kg), ``object_pose``,
    ``gravity`` (m/s²) and ``com`` may be stacks.

    >>> float(object_stiffness(0.5, np.eye(3), np.array([0.0, -10.0]), com=np.array([0.0, -0.01]))[2, 2])
    0.05
    """
    R = object_pose[..., :2, :2]
    g_o = np.einsum("...ji,...j->...i", R, np.asarray(gravity, float)[..., :2])
    c = np.zeros(2) if com is None else np.asarray(com, float)
    m = np.asarray(mass, float)
    H = np.zeros(np.broadcast_shapes(m.shape, g_o.shape[:-1], c.shape[:-1]) + (3, 3))
    H[..., 2, 2] = m * np.einsum("...i,...i->...", g_o, c)
    return H


def weighted_stiffness(H: np.ndarray, weights) -> np.ndarray:
    """H_M = Mᵀ H M for ε = M ε' (eq. 69); ``weights`` is the diagonal of M or M itself."""
    M = np.asarray(weights, float)
    if M.ndim == 1:
        M = np.diag(M)
    return np.swapaxes(M, -1, -2) @ H @ M


def grasp_wrench(fingers: list[FingerInputs], G_o: np.ndarray) -> np.ndarray:
    """G = G_o + Σ_i B_o^Lfᵀ w_i (eq. 56a), batched: N, N, N·m."""
    return G_o + sum(np.einsum("...ji,...j->...i", fi.B, fi.w) for fi in fingers)


def grasp_stiffness(H_o: np.ndarray, reds: list[FingerReduction]) -> np.ndarray:
    """H = H_o + Σ_i H_i (eq. 56b), batched: N/m, N/rad, N·m/rad."""
    return H_o + sum(r.H for r in reds)


def balanced(G: np.ndarray, fingers: list[FingerInputs], rtol: float) -> np.ndarray:
    """Whether G is zero within rtol of the largest contact force (and that force times the
    largest contact distance for the moment), with the absolute floor of
    :mod:`graspcli.analyzers.tolerance`, batched over the leading shape."""
    force = np.max(np.stack(np.broadcast_arrays(*[tol.norm(fi.w[..., :2]) for fi in fingers])), axis=0)
    # each grasp of a stack judged by its own contacts' reach (a batch stacks different geometries)
    reach = np.max(np.stack(np.broadcast_arrays(*[tol.norm(fi.tip_in_object[..., :2, 2]) for fi in fingers])), axis=0)
    moment = force * np.maximum(reach, 1e-12)
    return (np.all(tol.within(np.abs(G[..., :2]), force[..., None], rtol), axis=-1)
            & tol.within(np.abs(G[..., 2]), moment, rtol))

