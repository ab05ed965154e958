"""Planar rigid-body kinematics on stacks of matrices (paper Appendix A).

Pure functions on ndarrays. Every function accepts a leading batch shape ``(...)``: a
transform is ``(..., 3, 3)``, a vector ``(..., 2)``; one grasp is a batch of one.

Conventions (paper Appendix A.1):

- ``A_t(x)`` translation, ``A_r(ζ)`` rotation, ``A_tr(ε) = A_t(x) A_r(ζ)``; ``A_tx(L) = A_t(L u1)``.
- ``Ω = Rot(π/2)``: ``Ω p`` turns ``p`` by +90°; the planar cross product is ``a × b = aᵀ Ω b``
  up to sign: ``cross(a, b) = a_x b_y − a_y b_x``.
- A twist is ``(v_x, v_y, ω)`` of a frame's origin, expressed in that frame (body twist).
"""

from __future__ import annotations

import numpy as np

OMEGA = np.array([[0.0, -1.0], [1.0, 0.0]])  # Rot(π/2)


def rot2(theta) -> np.ndarray:
    """Rotation matrices Rot(θ), shape ``(..., 2, 2)``; θ in rad.

    >>> np.round(rot2(np.pi / 2), 12).tolist()
    [[0.0, -1.0], [1.0, 0.0]]
    """
    theta = np.asarray(theta, dtype=float)
    c, s = np.cos(theta), np.sin(theta)
    return np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)


def transform(R: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Homogeneous ``[[R, p], [0, 0, 1]]`` from ``R (..., 2, 2)`` and ``p (..., 2)`` (m)."""
    R = np.asarray(R, dtype=float)
    p = np.asarray(p, dtype=float)
    shape = np.broadcast_shapes(R.shape[:-2], p.shape[:-1])
    A = np.zeros(shape + (3, 3))
    A[..., :2, :2] = R
    A[..., :2, 2] = p
    A[..., 2, 2] = 1.0
    return A


def a_t(x, y=0.0) -> np.ndarray:
    """Translation A_t((x, y)) (m)."""
    x, y = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float))
    return transform(np.broadcast_to(np.eye(2), x.shape + (2, 2)), np.stack([x, y], -1))


def a_r(theta) -> np.ndarray:
    """Rotation A_r(θ) about the frame origin (rad)."""
    theta = np.asarray(theta, dtype=float)
    return transform(rot2(theta), np.zeros(theta.shape + (2,)))


def a_tr(eps) -> np.ndarray:
    """Pose displacement A_tr(ε) = A_t(x, y) A_r(ζ) for ε = (x, y, ζ) (paper A2)."""
    eps = np.asarray(eps, dtype=float)
    return transform(rot2(eps[..., 2]), eps[..., :2])


def inverse(A: np.ndarray) -> np.ndarray:
    """Inverse of homogeneous transforms: ``[[Rᵀ, −Rᵀ p], [0, 1]]``."""
    R = A[..., :2, :2]
    Rt = np.swapaxes(R, -1, -2)
    return transform(Rt, -np.einsum("...ij,...j->...i", Rt, A[..., :2, 2]))


def angle(A: np.ndarray) -> np.ndarray:
    """Rotation angle of homogeneous transforms, in (−π, π] (rad)."""
    return np.arctan2(A[..., 1, 0], A[..., 0, 0])


def surface_frame(alpha, kappa) -> np.ndarray:
    """Moving contact frame on a surface of curvature κ after arc length α (paper eqs. 16–17).

    A_C^L(α) = A_tx(−1/κ) A_r(κα) A_tx(1/κ): position ((cos κα − 1)/κ, sin κα / κ), angle κα;
    the flat limit κ → 0 gives position (0, α), angle 0. α in m, κ in 1/m.

    >>> (np.round(surface_frame(0.01, 0.0)[:2, 2], 12) + 0.0).tolist()
    [0.0, 0.01]
    """
    alpha, kappa = np.broadcast_arrays(np.asarray(alpha, float), np.asarray(kappa, float))
    phi = kappa * alpha
    # (1 − cos φ)/φ and sin φ / φ evaluated stably near φ = 0
    small = np.abs(phi) < 1e-4
    safe = np.where(small, 1.0, phi)
    one_minus_cos_over = np.where(small, phi / 2 - phi**3 / 24, (1 - np.cos(phi)) / safe)
    sinc = np.where(small, 1 - phi**2 / 6, np.sin(phi) / safe)
    p = np.stack([-alpha * one_minus_cos_over, alpha * sinc], -1)
    return transform(rot2(phi), p)


def twist_map(A_b_a: np.ndarray) -> np.ndarray:
    """B_b^a = [[R_b^a, −Ω p_b^a], [0, 1]] (paper A.1).

    Maps a body twist of frame b to the twist of the point at the origin of frame a rigidly
    attached to b, expressed in frame a. ``A_b_a`` is the pose of b in a.
    """
    B = np.zeros(A_b_a.shape)
    B[..., :2, :2] = A_b_a[..., :2, :2]
    B[..., :2, 2] = -np.einsum("ij,...j->...i", OMEGA, A_b_a[..., :2, 2])
    B[..., 2, 2] = 1.0
    return B


def chain_frames(base: np.ndarray, fixed: list[np.ndarray]) -> np.ndarray:
    """Joint frames A_ij^b (j = 1..N) of a chain at its initial state, shape ``(..., N, 3, 3)``.

    ``fixed[j]`` is A_ij^{i,j−1} with the joint displacement zero (paper eq. A4).
    """
    frames = []
    A = base
    for F in fixed:
        A = A @ F
        frames.append(A)
    return np.stack(frames, axis=-3)


def finger_jacobian(joint_frames: np.ndarray, tip_frame: np.ndarray, prismatic: np.ndarray) -> np.ndarray:
    """Body Jacobian of the fingertip frame Σ_Lf in Σ_Lf, shape ``(..., 3, N)`` (paper eq. 23).

    Column j is the twist of Σ_Lf per unit velocity of joint j: revolute ``(−Ω p_ij^Lf ; 1)``,
    prismatic ``(R_ij^Lf u1 ; 0)``, where ``p_ij^Lf``, ``R_ij^Lf`` is joint frame ij seen from Σ_Lf.
    Units: m/rad and 1 (revolute), 1 and 0 (prismatic).

    >>> F = chain_frames(np.eye(3), [a_r(0.0), a_t(1.0) @ a_r(0.0)])
    >>> (np.round(finger_jacobian(F, a_t(2.0), np.array([False, True])), 12) + 0.0).tolist()
    [[0.0, 1.0], [2.0, 0.0], [1.0, 0.0]]
    """
    rel = np.einsum("...ij,...njk->...nik", inverse(tip_frame), joint_frames)  # A_ij^Lf
    p = rel[..., :2, 2]  # (..., N, 2)
    x_axis = rel[..., :2, 0]
    v_rev = -np.einsum("ij,...nj->...ni", OMEGA, p)
    prismatic = np.asarray(prismatic, dtype=bool)
    v = np.where(prismatic[..., None], x_axis, v_rev)
    w = np.where(prismatic, 0.0, 1.0) * np.ones(v.shape[:-1])
    return np.swapaxes(np.concatenate([v, w[..., None]], axis=-1), -1, -2)


def cross2(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Planar cross product a_x b_y − a_y b_x."""
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
