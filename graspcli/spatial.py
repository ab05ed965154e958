"""Spatial grasp geometry and finger kinematics, batched: the grasp matrix W of the contact
points, D–H frames and transforms, point and contact Jacobians, joint-space inertia.

Conventions (docs/modal.md): q = (φ_x, φ_y, φ_z, x, y, z) (rad, rad, rad, m, m, m), the small
rotation first; W = [[P_1×] … [P_k×]; E_3 … E_3] (eq. 3 of the modal paper), [P×] the
cross-product matrix, so that Wᵀ q are the contact displacements φ × P_i + x. Homogeneous
transforms are 4×4; every function takes a leading batch shape ``(...)``.
"""

from __future__ import annotations

import numpy as np

# Levi-Civita: [p×]_ab = −ε_abc p_c, so cross_matrix is one matmul (fast on small stacks).
_EPS = np.zeros((3, 3, 3))
_EPS[0, 1, 2] = _EPS[1, 2, 0] = _EPS[2, 0, 1] = 1.0
_EPS[0, 2, 1] = _EPS[2, 1, 0] = _EPS[1, 0, 2] = -1.0
_CROSS_MAP = -np.moveaxis(_EPS, 2, 0).reshape(3, 9)  # p (…, 3) @ _CROSS_MAP → [p×] flattened
# W_i = [[P_i×]; E] (6 × 3) flattened: P_i @ _W_MAP + _W_CONST
_W_MAP = np.concatenate([_CROSS_MAP, np.zeros((3, 9))], axis=1)
_W_CONST = np.concatenate([np.zeros(9), np.eye(3).ravel()])
_E3 = np.eye(3)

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
