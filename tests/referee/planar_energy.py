"""Independent brute-force numerical referee for planar grasp stability.

This module deliberately uses *none* of the paper's linearised matrices
(S_kappa, S_f, C, D, Q, ...) and does not import the project package.  It is
built only from the exact nonlinear mechanics:

* exact planar homogeneous transforms for the object, the finger chains and the
  curved contact surfaces,
* the exact contact constraint per finger
      A_o^b(eps) A_Lo^o A_C(alpha_o; kappa_o) A_r(pi) = A_Lf^b(q_d) A_C(alpha_f; kappa_f),
* joint pre-compression from statics  S_a q_c + tau_g = J^T w,
* the reduced potential energy
      U(eps) = U_o(eps) + sum_i  min_{alpha_i, q_d,i  s.t. constraint}  U_i(q_d,i),
  each finger's constrained minimisation solved by a KKT Newton iteration with
  exact (analytic, product-of-exponentials) first and second derivatives of the
  constraint and of the finger energy,
* gradient G and Hessian H of U at eps = 0 by central finite differences with
  Richardson extrapolation (steps h and h/2, error O(h^4)).

Conventions (all SI; 3x3 arrays are planar homogeneous transforms):

* eps = (x, y, zeta); A_o^b(eps) = A_o^b A_t(x, y) A_r(zeta).
* Joint frame ij relative to frame i,j-1: fixed @ A_r(q) (revolute) or
  fixed @ A_t(q u1) (prismatic), q the displacement from the initial state.
* Surface around a contact frame:
  A_C(alpha; kappa) = A_tx(-1/kappa) A_r(kappa alpha) A_tx(1/kappa), i.e. the
  one-parameter subgroup exp(alpha * (v=(0, 1), omega=kappa)).
* w = (f_x, f_y, 0) in Sigma_Lf such that dU_i/dq_d |_0 = J^T w, with J the body
  Jacobian of Sigma_Lf expressed in Sigma_Lf (columns (v_x, v_y, omega)).
"""

from __future__ import annotations

import math
from typing import Callable, Sequence

import numpy as np

__all__ = [
    "A_t",
    "A_r",
    "A_tx",
    "A_C",
    "se2_exp",
    "finger_forward",
    "finger_body_jacobian",
    "finger_precompression",
    "FingerProblem",
    "reduced_energy",
    "fd_gradient_hessian",
    "referee_finger",
    "referee_planar",
    "RefereeError",
    "envelope_gradient",
    "fd_jacobian",
    "referee_planar_envelope",
]


class RefereeError(RuntimeError):
    """Raised for ill-posed inputs or a failed / singular KKT solve."""


# ---------------------------------------------------------------------------
# SE(2) helpers
# ---------------------------------------------------------------------------

def A_t(x: float, y: float = 0.0) -> np.ndarray:
    """Pure translation."""
    return np.array([[1.0, 0.0, x], [0.0, 1.0, y], [0.0, 0.0, 1.0]])


def A_tx(L: float) -> np.ndarray:
    """Translation along the local x axis."""
    return A_t(L, 0.0)


def A_r(z: float) -> np.ndarray:
    """Pure rotation about the frame origin."""
    c, s = math.cos(z), math.sin(z)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _sinc(t: float) -> float:
    """sin(t)/t, smooth at 0."""
    if abs(t) < 1e-4:
        t2 = t * t
        return 1.0 - t2 / 6.0 + t2 * t2 / 120.0
    return math.sin(t) / t


def _cosc(t: float) -> float:
    """(1 - cos t)/t, smooth at 0."""
    if abs(t) < 1e-4:
        t2 = t * t
        return t / 2.0 - t * t2 / 24.0 + t * t2 * t2 / 720.0
    # 1 - cos t = 2 sin^2(t/2), avoids cancellation
    return 2.0 * math.sin(0.5 * t) ** 2 / t


def hat(xi: Sequence[float]) -> np.ndarray:
    """se(2) hat of a twist (v_x, v_y, omega)."""
    vx, vy, w = xi
    return np.array([[0.0, -w, vx], [w, 0.0, vy], [0.0, 0.0, 0.0]])


def se2_exp(xi: Sequence[float], t: float) -> np.ndarray:
    """exp(t * hat(xi)), exact, smooth in omega -> 0."""
    vx, vy, w = (float(a) for a in xi)
    th = w * t
    s, c = _sinc(th), _cosc(th)
    px = t * (s * vx - c * vy)
    py = t * (c * vx + s * vy)
    return np.array([[math.cos(th), -math.sin(th), px],
                     [math.sin(th), math.cos(th), py],
                     [0.0, 0.0, 1.0]])


def se2_inv(A: np.ndarray) -> np.ndarray:
    R = A[:2, :2]
    out = np.eye(3)
    out[:2, :2] = R.T
    out[:2, 2] = -R.T @ A[:2, 2]
    return out


def A_C(alpha: float, kappa: float) -> np.ndarray:
    """Moving contact frame on a surface of curvature kappa, arc length alpha.

    Equals A_tx(-1/kappa) A_r(kappa alpha) A_tx(1/kappa) for kappa != 0:
    position ((cos k a - 1)/k, sin k a / k), angle k a; (0, alpha), 0 for k = 0.
    """
    return se2_exp((0.0, 1.0, kappa), alpha)


def _contact_twist(kappa: float) -> tuple[float, float, float]:
    return (0.0, 1.0, float(kappa))


_REV = (0.0, 0.0, 1.0)
_PRI = (1.0, 0.0, 0.0)


def _joint_twist(jtype: str) -> tuple[float, float, float]:
    if jtype == "revolute":
        return _REV
    if jtype == "prismatic":
        return _PRI
    raise RefereeError(f"unknown joint type {jtype!r}")


# ---------------------------------------------------------------------------
# Product-of-exponentials chain with exact first and second derivatives
# ---------------------------------------------------------------------------
# A chain is a list of items: ("c", M) a constant matrix, or ("v", k, xi, sgn)
# the factor exp(sgn * t_k * hat(xi)).  For E = prod(items):
#   dE/dt_k      = sum_{a in occ(k)} E eta_a^,          eta_a^ = T_a^-1 (sgn xi)^ T_a
#   d2E/dt_j dt_k = sum_{a in occ(j), b in occ(k)} E eta_first^ eta_second^
# where T_a is the product of the items to the right of occurrence a and
# "first" is the occurrence further left in the chain (a = b: E eta_a^ eta_a^).

def _chain_eval(items, t: np.ndarray, nvar: int, order: int = 2):
    mats = []
    occ = []  # (position, var index, xi_hat * sgn)
    for pos, it in enumerate(items):
        if it[0] == "c":
            mats.append(np.asarray(it[1], dtype=float))
        else:
            _, k, xi, sgn = it
            mats.append(se2_exp(xi, sgn * t[k]))
            occ.append((pos, k, sgn * hat(xi)))
    n = len(mats)
    suffix = [None] * (n + 1)
    suffix[n] = np.eye(3)
    for p in range(n - 1, -1, -1):
        suffix[p] = mats[p] @ suffix[p + 1]
    E = suffix[0]
    if order == 0:
        return E, None, None
    etas = []
    for pos, k, xh in occ:
        T = suffix[pos + 1]
        etas.append((pos, k, se2_inv(T) @ xh @ T))
    dE = np.zeros((nvar, 3, 3))
    for pos, k, eh in etas:
        dE[k] += E @ eh
    if order == 1:
        return E, dE, None
    d2E = np.zeros((nvar, nvar, 3, 3))
    for a, (pa, ka, ea) in enumerate(etas):
        for b, (pb, kb, eb) in enumerate(etas):
            if a == b:
                d2E[ka, ka] += E @ ea @ ea
            elif pa < pb:
                term = E @ ea @ eb
                d2E[ka, kb] += term
            else:
                term = E @ eb @ ea
                d2E[ka, kb] += term
    return E, dE, d2E


# ---------------------------------------------------------------------------
# Finger kinematics
# ---------------------------------------------------------------------------

def _finger_items(finger: dict, upto: int | None = None, with_tip: bool = True):
    """Chain base * prod_j (fixed_j exp(q_j xi_j)) [* tip]; variables q_0..q_{N-1}."""
    joints = finger["joints"]
    n = len(joints) if upto is None else upto
    items = [("c", np.asarray(finger["base"], dtype=float))]
    for j in range(n):
        jt = joints[j]
        items.append(("c", np.asarray(jt["fixed"], dtype=float)))
        items.append(("v", j, _joint_twist(jt["type"]), 1.0))
    if with_tip:
        items.append(("c", np.asarray(finger["tip"], dtype=float)))
    return items


def finger_forward(finger: dict, q: np.ndarray | None = None) -> np.ndarray:
    """A_Lf^b(q_d): fingertip contact frame in the base frame."""
    N = len(finger["joints"])
    q = np.zeros(N) if q is None else np.asarray(q, dtype=float)
    E, _, _ = _chain_eval(_finger_items(finger), q, N, order=0)
    return E


def finger_body_jacobian(finger: dict) -> np.ndarray:
    """Body Jacobian (3 x N) of Sigma_Lf expressed in Sigma_Lf at q_d = 0.

    Column j = (v_x, v_y, omega) of Sigma_Lf per unit velocity of joint j,
    obtained as E^-1 dE/dq_j of the exact forward kinematics.
    """
    N = len(finger["joints"])
    E, dE, _ = _chain_eval(_finger_items(finger), np.zeros(N), N, order=1)
    Einv = se2_inv(E)
    J = np.zeros((3, N))
    for j in range(N):
        tw = Einv @ dE[j]
        J[:, j] = (tw[0, 2], tw[1, 2], tw[1, 0])
    return J


def _gravity_energy_derivs(finger: dict, q: np.ndarray, g: np.ndarray):
    """U_g = sum_j -m_j g^T p_gj^b(q) with exact gradient and Hessian."""
    joints = finger["joints"]
    N = len(joints)
    U = 0.0
    dU = np.zeros(N)
    d2U = np.zeros((N, N))
    if not np.any(g):
        return U, dU, d2U
    for j in range(N):
        m = float(joints[j].get("mass", 0.0))
        if m == 0.0:
            continue
        com = np.asarray(joints[j].get("com", (0.0, 0.0)), dtype=float)
        ph = np.array([com[0], com[1], 1.0])
        E, dE, d2E = _chain_eval(_finger_items(finger, upto=j + 1, with_tip=False), q, N)
        U += -m * g @ (E @ ph)[:2]
        dU += -m * np.einsum("kab,b,a->k", dE[:, :2, :], ph, g)
        d2U += -m * np.einsum("klab,b,a->kl", d2E[:, :, :2, :], ph, g)
    return U, dU, d2U


def finger_precompression(finger: dict, gravity=(0.0, 0.0)) -> np.ndarray:
    """q_c from statics: S_a q_c + tau_g = J^T w."""
    joints = finger["joints"]
    N = len(joints)
    J = finger_body_jacobian(finger)
    fx, fy = (float(a) for a in finger["force"])
    w = np.array([fx, fy, 0.0])
    _, tau_g, _ = _gravity_energy_derivs(finger, np.zeros(N), np.asarray(gravity, dtype=float))
    rhs = J.T @ w - tau_g
    qc = np.zeros(N)
    for j, jt in enumerate(joints):
        s = float(jt["stiffness"])
        if s > 0.0:
            qc[j] = rhs[j] / s
        elif abs(rhs[j]) > 1e-12 * max(1.0, np.abs(rhs).max()):
            raise RefereeError(
                f"joint {j} has stiffness {s} but needs torque {rhs[j]} for statics")
    return qc


# ---------------------------------------------------------------------------
# One finger's constrained minimisation (KKT Newton)
# ---------------------------------------------------------------------------

class FingerProblem:
    """Exact nonlinear energy of one finger under its contact constraint.

    Unknowns y: sliding -> (alpha_o, alpha_f, q_1..q_N); rolling -> (alpha_o,
    q_1..q_N) with alpha_f = -alpha_o.  Constraint residual c(y; eps) =
    (p_x, p_y, sin(theta)) of E = [A_Lf^b(q) A_C(alpha_f)]^-1 A_o^b(eps) A_Lo^o
    A_C(alpha_o) A_r(pi); c = 0 <=> the two contact frames coincide (theta near 0).
    """

    def __init__(self, finger: dict, object_pose: np.ndarray, contact: str,
                 gravity=(0.0, 0.0), name: str = "finger", closure_tol: float = 1e-9):
        if contact not in ("sliding", "rolling"):
            raise RefereeError(f"contact must be 'sliding' or 'rolling', got {contact!r}")
        self.finger = finger
        self.name = name
        self.contact = contact
        self.A_ob = np.asarray(object_pose, dtype=float)
        self.g = np.asarray(gravity, dtype=float)
        self.joints = finger["joints"]
        self.N = N = len(self.joints)
        if N < 1:
            raise RefereeError(f"{name}: no joints")
        self.ko = float(finger["kappa_o"])
        self.kf = float(finger["kappa_f"])
        if not self.ko + self.kf > 0.0:
            raise RefereeError(f"{name}: kappa_o + kappa_f must be > 0 "
                               f"(got {self.ko} + {self.kf})")
        self.A_Lo_o = np.asarray(finger["object_frame"], dtype=float)
        self.s = np.array([float(j["stiffness"]) for j in self.joints])
        self.na = 2 if contact == "sliding" else 1
        self.ny = self.na + N
        if self.ny < 3:
            raise RefereeError(
                f"{name}: over-constrained ({N} joint(s) under {contact} contact "
                f"give {self.ny} unknowns for 3 contact equations)")
        # chain closure at the initial state
        A_Lf_b = finger_forward(finger)
        A_Lo_b = self.A_ob @ self.A_Lo_o @ A_r(math.pi)
        err = np.abs(A_Lf_b - A_Lo_b).max()
        if err > closure_tol:
            raise RefereeError(f"{name}: chain does not close at the initial state "
                               f"(max |A_Lf^b - A_Lo^b A_r(pi)| = {err:.3e})")
        self.qc = finger_precompression(finger, self.g)
        self._Rpi = A_r(math.pi)

    # -- energy -----------------------------------------------------------
    def energy_derivs(self, q: np.ndarray):
        z = self.qc + q
        U = 0.5 * float(np.sum(self.s * z * z))
        dU = self.s * z
        d2U = np.diag(self.s)
        Ug, dUg, d2Ug = _gravity_energy_derivs(self.finger, q, self.g)
        return U + Ug, dU + dUg, d2U + d2Ug

    # -- constraint -------------------------------------------------------
    def _items(self, eps, eps_as_vars: bool = False):
        """Chain for E with variables y (indices 0..ny-1).

        eps enters as constants, or with eps_as_vars as the variables
        ny, ny+1, ny+2 (exp factors of x, y translation and zeta rotation).
        """
        N, na = self.N, self.na
        x, y, zeta = (float(a) for a in eps)
        items = []
        # A_C(alpha_f)^-1 = exp(-alpha_f xi_f)
        if self.contact == "sliding":
            items.append(("v", 1, _contact_twist(self.kf), -1.0))
        else:  # alpha_f = -alpha_o  ->  exp(+alpha_o xi_f)
            items.append(("v", 0, _contact_twist(self.kf), +1.0))
        # A_Lf^b(q)^-1 = tip^-1 exp(-q_N xi_N) fixed_N^-1 ... exp(-q_1 xi_1) fixed_1^-1 base^-1
        items.append(("c", se2_inv(np.asarray(self.finger["tip"], dtype=float))))
        for j in range(N - 1, -1, -1):
            jt = self.joints[j]
            items.append(("v", na + j, _joint_twist(jt["type"]), -1.0))
            items.append(("c", se2_inv(np.asarray(jt["fixed"], dtype=float))))
        items.append(("c", se2_inv(np.asarray(self.finger["base"], dtype=float))))
        # A_o^b(eps) A_Lo^o A_C(alpha_o) A_r(pi)
        if eps_as_vars:
            ny = self.ny
            items.append(("c", self.A_ob))
            items.append(("v", ny, (1.0, 0.0, 0.0), 1.0))
            items.append(("v", ny + 1, (0.0, 1.0, 0.0), 1.0))
            items.append(("v", ny + 2, (0.0, 0.0, 1.0), 1.0))
            items.append(("c", self.A_Lo_o))
        else:
            A_obe = self.A_ob @ A_t(x, y) @ A_r(zeta)
            items.append(("c", A_obe @ self.A_Lo_o))
        items.append(("v", 0, _contact_twist(self.ko), +1.0))
        items.append(("c", self._Rpi))
        return items

    def constraint_derivs(self, yv: np.ndarray, items):
        E, dE, d2E = _chain_eval(items, yv, self.ny, order=2)
        c = np.array([E[0, 2], E[1, 2], E[1, 0]])
        Jc = np.stack([dE[:, 0, 2], dE[:, 1, 2], dE[:, 1, 0]], axis=0)          # (3, ny)
        Hc = np.stack([d2E[:, :, 0, 2], d2E[:, :, 1, 2], d2E[:, :, 1, 0]], 0)   # (3, ny, ny)
        return c, Jc, Hc

    # -- KKT Newton -------------------------------------------------------
    def solve(self, eps, tol: float = 1e-14, maxit: int = 50, y0=None):
        """Minimise U_i(q) s.t. c(y; eps) = 0.  Returns (U*, y*, lambda*, info)."""
        items = self._items(eps)
        ny, na = self.ny, self.na
        yv = np.zeros(ny) if y0 is None else np.array(y0, dtype=float)
        lam = np.zeros(3)
        hist = []
        converged = False
        for it in range(maxit):
            U, dU, d2U = self.energy_derivs(yv[na:])
            c, Jc, Hc = self.constraint_derivs(yv, items)
            gradL = np.zeros(ny)
            gradL[na:] = dU
            gradL -= Jc.T @ lam
            W = np.zeros((ny, ny))
            W[na:, na:] = d2U
            W -= np.einsum("k,kij->ij", lam, Hc)
            K = np.zeros((ny + 3, ny + 3))
            K[:ny, :ny] = W
            K[:ny, ny:] = -Jc.T
            K[ny:, :ny] = -Jc
            F = np.concatenate([gradL, -c])
            # equilibrated singularity check
            d = 1.0 / np.sqrt(np.maximum(np.abs(K).max(axis=1), 1e-300))
            Ks = K * d[:, None] * d[None, :]
            sv = np.linalg.svd(Ks, compute_uv=False)
            if not np.isfinite(sv).all() or sv[-1] <= 1e-13 * sv[0]:
                raise RefereeError(
                    f"{self.name}: singular KKT matrix ({self.contact}, eps={tuple(eps)}, "
                    f"iteration {it}, scaled cond = {sv[0] / max(sv[-1], 1e-300):.3e}); "
                    "the contact/joint freedom is degenerate or over-constrained")
            step = -np.linalg.solve(K, F)
            yv = yv + step[:ny]
            lam = lam + step[ny:]
            sn = float(np.abs(step[:ny]).max())
            hist.append(sn)
            if sn <= tol:
                converged = True
                break
        if not converged:
            raise RefereeError(f"{self.name}: KKT Newton did not converge "
                               f"(eps={tuple(eps)}, last steps {hist[-4:]})")
        U, dU, _ = self.energy_derivs(yv[na:])
        c, Jc, _ = self.constraint_derivs(yv, items)
        gradL = np.zeros(ny)
        gradL[na:] = dU
        gradL -= Jc.T @ lam
        info = {"iterations": len(hist), "steps": hist,
                "constraint_residual": float(np.abs(c).max()),
                "stationarity_residual": float(np.abs(gradL).max())}
        if info["constraint_residual"] > 1e-12:
            raise RefereeError(f"{self.name}: constraint residual "
                               f"{info['constraint_residual']:.3e} after convergence")
        return U, yv, lam, info

    def reduced_energy(self, eps) -> float:
        return self.solve(eps)[0]

    # -- the finger's own energy with the object held still ------------------
    def manifold_energy(self, t, tol: float = 1e-16, maxit: int = 50) -> float:
        """U_i at eps = 0 on the exact constraint manifold c(y; 0) = 0, at tangent
        coordinates t (ny - 3 of them, over an orthonormal basis of ker dc/dy at y = 0).

        y(t) = N0 t + Jc0^T mu, mu found by Newton so that the contact is exactly closed.
        Second differences of this in t are the internal stiffness on which the finger's own
        stability rests, computed from nothing but the exact constraint and energy.
        """
        items = self._items(np.zeros(3))
        _, Jc0, _ = self.constraint_derivs(np.zeros(self.ny), items)
        N0 = np.linalg.svd(Jc0)[2][3:].T
        t = np.asarray(t, dtype=float)
        mu = np.zeros(3)
        for _ in range(maxit):
            yv = N0 @ t + Jc0.T @ mu
            c, Jc, _ = self.constraint_derivs(yv, items)
            if np.abs(c).max() <= tol:
                break
            mu = mu - np.linalg.solve(Jc @ Jc0.T, c)
        else:
            raise RefereeError(f"{self.name}: the contact could not be closed at t = {tuple(t)}")
        yv = N0 @ t + Jc0.T @ mu
        if np.abs(self.constraint_derivs(yv, items)[0]).max() > 1e-13:
            raise RefereeError(f"{self.name}: constraint residual too large at t = {tuple(t)}")
        return self.energy_derivs(yv[self.na:])[0]

    def manifold_hessian(self, h: float = 1e-4) -> np.ndarray:
        """Hessian of :meth:`manifold_energy` at t = 0 by Richardson central differences."""
        n = self.ny - 3
        return fd_gradient_hessian(self.manifold_energy, np.full(n, h))[1]

    def envelope_gradient(self, eps) -> np.ndarray:
        """dU_i*/d eps by the envelope theorem: -lambda^T dc/d eps at the optimum.

        An independent route to G (and, differenced, to H) used to cross-check
        the energy finite differences; not used by referee_finger/referee_planar.
        """
        _, yv, lam, _ = self.solve(eps)
        items = self._items(eps, eps_as_vars=True)
        t = np.concatenate([yv, np.asarray(eps, dtype=float)])
        E, dE, _ = _chain_eval(items, t, self.ny + 3, order=1)
        ce = np.stack([dE[self.ny:, 0, 2], dE[self.ny:, 1, 2], dE[self.ny:, 1, 0]], axis=0)
        return -ce.T @ lam


def _object_energy(grasp: dict, eps) -> float:
    m = float(grasp.get("object_mass", 0.0))
    if m == 0.0:
        return 0.0
    g = np.asarray(grasp.get("gravity", (0.0, 0.0)), dtype=float)
    A = np.asarray(grasp["object_pose"], dtype=float) @ A_t(eps[0], eps[1]) @ A_r(eps[2])
    c = np.asarray(grasp.get("object_com", (0.0, 0.0)), dtype=float)  # in the object frame
    return -m * float(g @ (A @ np.array([c[0], c[1], 1.0]))[:2])


def _problems(grasp: dict, contact: str) -> list[FingerProblem]:
    g = grasp.get("gravity", (0.0, 0.0))
    return [FingerProblem(f, grasp["object_pose"], contact, g, name=f"finger {i + 1}")
            for i, f in enumerate(grasp["fingers"])]


def reduced_energy(grasp: dict, contact: str, eps) -> float:
    """U(eps) = U_o(eps) + sum_i min U_i (the reduced grasp energy)."""
    probs = _problems(grasp, contact)
    return _object_energy(grasp, eps) + sum(p.reduced_energy(eps) for p in probs)


# ---------------------------------------------------------------------------
# Finite differences with Richardson extrapolation
# ---------------------------------------------------------------------------

def _fd_once(fun: Callable[[np.ndarray], float], steps: np.ndarray, f0: float):
    n = len(steps)
    G = np.zeros(n)
    H = np.zeros((n, n))
    fp = np.zeros(n)
    fm = np.zeros(n)
    for k in range(n):
        e = np.zeros(n)
        e[k] = steps[k]
        fp[k] = fun(e)
        fm[k] = fun(-e)
        G[k] = (fp[k] - fm[k]) / (2.0 * steps[k])
        H[k, k] = (fp[k] - 2.0 * f0 + fm[k]) / steps[k] ** 2
    for j in range(n):
        for k in range(j + 1, n):
            def pt(sj, sk):
                e = np.zeros(n)
                e[j] = sj * steps[j]
                e[k] = sk * steps[k]
                return fun(e)
            H[j, k] = H[k, j] = (pt(1, 1) - pt(1, -1) - pt(-1, 1) + pt(-1, -1)) / (
                4.0 * steps[j] * steps[k])
    return G, H


def fd_gradient_hessian(fun: Callable[[np.ndarray], float], steps, full_output: bool = False):
    """Central differences at 0 with steps h and h/2, Richardson-combined (O(h^4)).

    Returns (G, H) or, with full_output, (G, H, info) where info holds the plain
    central-difference estimates at h and h/2 and the Richardson results.
    """
    steps = np.asarray(steps, dtype=float)
    f0 = fun(np.zeros(len(steps)))
    G1, H1 = _fd_once(fun, steps, f0)
    G2, H2 = _fd_once(fun, steps / 2.0, f0)
    G = (4.0 * G2 - G1) / 3.0
    H = (4.0 * H2 - H1) / 3.0
    H = 0.5 * (H + H.T)
    if full_output:
        return G, H, {"G_h": G1, "H_h": H1, "G_h2": G2, "H_h2": H2, "U0": f0}
    return G, H


# ---------------------------------------------------------------------------
# Public entry points
# ---------------------------------------------------------------------------

def referee_finger(finger: dict, object_pose, contact: str, gravity=(0.0, 0.0),
                   h_trans: float = 1e-5, h_rot: float = 1e-4,
                   full_output: bool = False):
    """(G_i, H_i) of one finger's reduced energy min U_i at eps = 0."""
    prob = FingerProblem(finger, object_pose, contact, gravity)
    return fd_gradient_hessian(prob.reduced_energy, (h_trans, h_trans, h_rot),
                               full_output=full_output)


def referee_planar(grasp: dict, contact: str, h_trans: float = 1e-5,
                   h_rot: float = 1e-4, full_output: bool = False):
    """(G (3,), H (3,3)) of the reduced grasp energy U(eps) at eps = 0."""
    probs = _problems(grasp, contact)

    def U(eps):
        return _object_energy(grasp, eps) + sum(p.reduced_energy(eps) for p in probs)

    return fd_gradient_hessian(U, (h_trans, h_trans, h_rot), full_output=full_output)


# ---------------------------------------------------------------------------
# Independent cross-check route: envelope-theorem gradient, differenced once
# ---------------------------------------------------------------------------

def _object_gradient(grasp: dict, eps) -> np.ndarray:
    """d/d eps of U_o = -m_o g^T p_o^b(eps) (exact)."""
    m = float(grasp.get("object_mass", 0.0))
    if m == 0.0:
        return np.zeros(3)
    g = np.asarray(grasp.get("gravity", (0.0, 0.0)), dtype=float)
    R = np.asarray(grasp["object_pose"], dtype=float)[:2, :2]
    c = np.asarray(grasp.get("object_com", (0.0, 0.0)), dtype=float)
    # p_c^b = p_o + R (x, y) + R A_r(zeta) c
    z = float(eps[2])
    dRc = np.array([[-math.sin(z), -math.cos(z)], [math.cos(z), -math.sin(z)]]) @ c
    return np.concatenate([-m * (R.T @ g), [-m * float(g @ (R @ dRc))]])


def envelope_gradient(grasp: dict, contact: str, eps, problems=None) -> np.ndarray:
    """dU/d eps at eps by the envelope theorem (sum of -lambda_i^T dc_i/d eps)."""
    probs = _problems(grasp, contact) if problems is None else problems
    return _object_gradient(grasp, eps) + sum(p.envelope_gradient(eps) for p in probs)


def fd_jacobian(gfun: Callable[[np.ndarray], np.ndarray], steps) -> np.ndarray:
    """Richardson-extrapolated central-difference Jacobian (not symmetrised)."""
    steps = np.asarray(steps, dtype=float)
    n = len(steps)

    def once(hs):
        Jm = np.zeros((n, n))
        for k in range(n):
            e = np.zeros(n)
            e[k] = hs[k]
            Jm[:, k] = (gfun(e) - gfun(-e)) / (2.0 * hs[k])
        return Jm

    return (4.0 * once(steps / 2.0) - once(steps)) / 3.0


def referee_planar_envelope(grasp: dict, contact: str, h_trans: float = 1e-5,
                            h_rot: float = 1e-4):
    """Cross-check (G, H_unsymmetrised): envelope gradient at 0 and its FD Jacobian."""
    probs = _problems(grasp, contact)
    gfun = lambda e: envelope_gradient(grasp, contact, e, problems=probs)  # noqa: E731
    return gfun(np.zeros(3)), fd_jacobian(gfun, (h_trans, h_trans, h_rot))
