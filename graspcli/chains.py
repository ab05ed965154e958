"""Serial chains of URDF joints, batched: origin transforms, joint motions, the frames of a chain.

A URDF joint sits at its ``origin`` (a fixed transform from the parent link's frame: the
translation ``xyz`` then the rotation ``rpy`` = R_z(yaw) R_y(pitch) R_x(roll)) and moves its
child about (revolute, continuous) or along (prismatic) a unit ``axis`` given in the joint
frame. :func:`chain_frames` returns the frames in the form the spatial Jacobians of
:mod:`graspcli.spatial` take: frame j−1 has its origin on joint j and its z axis along that
joint's axis, so :func:`graspcli.spatial.point_jacobian` serves D–H and URDF chains alike.

Homogeneous transforms are 4×4 (rotation, translation in m); every function takes a leading
batch shape ``(...)``.
"""

from __future__ import annotations

import numpy as np

from graspcli.spatial import cross_matrix


def rpy_rotation(rpy) -> np.ndarray:
    """R = R_z(yaw) R_y(pitch) R_x(roll) of URDF ``rpy = (roll, pitch, yaw)`` (rad), ``(..., 3, 3)``.

    >>> (np.round(rpy_rotation([0.0, 0.0, np.pi / 2]), 12) + 0.0).tolist()
    [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
    """
    rpy = np.asarray(rpy, float)
    cr, sr = np.cos(rpy[..., 0]), np.sin(rpy[..., 0])
    cp, sp = np.cos(rpy[..., 1]), np.sin(rpy[..., 1])
    cy, sy = np.cos(rpy[..., 2]), np.sin(rpy[..., 2])
    R = np.empty(rpy.shape[:-1] + (3, 3))
    R[..., 0, 0], R[..., 0, 1], R[..., 0, 2] = cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr
    R[..., 1, 0], R[..., 1, 1], R[..., 1, 2] = sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr
    R[..., 2, 0], R[..., 2, 1], R[..., 2, 2] = -sp, cp * sr, cp * cr
    return R


def homogeneous(R, p) -> np.ndarray:
    """[[R, p], [0, 1]] from R (..., 3, 3) and p (..., 3) in m."""
    R, p = np.asarray(R, float), np.asarray(p, float)
    T = np.zeros(np.broadcast_shapes(R.shape[:-2], p.shape[:-1]) + (4, 4))
    T[..., :3, :3] = R
    T[..., :3, 3] = p
    T[..., 3, 3] = 1.0
    return T


def origin_transform(xyz, rpy) -> np.ndarray:
    """A URDF ``<origin xyz rpy>``: Trans(xyz) Rot(rpy), ``(..., 4, 4)``; xyz in m, rpy in rad."""
    return homogeneous(rpy_rotation(rpy), xyz)


def axis_rotation(axis, q) -> np.ndarray:
    """Rotation by q (rad) about the unit ``axis`` (Rodrigues), ``(..., 3, 3)``."""
    q = np.asarray(q, float)[..., None, None]
    K = cross_matrix(axis)
    return np.eye(3) + np.sin(q) * K + (1.0 - np.cos(q)) * (K @ K)


def aligned_rotation(axis) -> np.ndarray:
    """A rotation whose z column is the unit ``axis`` (3,): the frame a joint turns about z in.

    >>> (np.round(aligned_rotation(np.array([1.0, 0.0, 0.0]))[:, 2], 12) + 0.0).tolist()
    [1.0, 0.0, 0.0]
    """
    z = np.asarray(axis, float)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    return np.stack([x, np.cross(z, x), z], axis=-1)


def joint_motion(axis, prismatic: bool, q) -> np.ndarray:
    """The motion of one joint at value q (rad or m), ``(..., 4, 4)``: a rotation about ``axis``
    (revolute, continuous) or a translation q · axis (prismatic), in the joint frame."""
    q = np.asarray(q, float)
    if prismatic:
        return homogeneous(np.broadcast_to(np.eye(3), q.shape + (3, 3)), q[..., None] * np.asarray(axis, float))
    return homogeneous(axis_rotation(axis, q), np.zeros(q.shape + (3,)))


def chain_frames(base, origins, axes, prismatic, q, tip) -> np.ndarray:
    """Frames of a serial chain of N moving joints, ``(..., N+1, 4, 4)``, in the frame of ``base``.

    ``base`` (..., 4, 4) is the chain's first link in the output frame; ``origins`` (N, 4, 4)
    joint j's origin in the previous moving link (fixed joints folded in); ``axes`` (N, 3) unit
    axes in the joint frames; ``prismatic`` (N,) bool; ``q`` (..., N) joint values (rad, m);
    ``tip`` (4, 4) the tip frame in the last link. Frame j−1 (j = 1…N) lies on joint j with its
    z axis along the joint's axis (as D–H frame j−1 does, for :func:`graspcli.spatial.point_jacobian`);
    frame N is the tip frame. Each frame is rigid with the link before its joint, so frame j is
    carried by joint j.
    """
    origins = np.asarray(origins, float)
    axes = np.asarray(axes, float)
    q = np.asarray(q, float)
    N = origins.shape[0]
    T = np.asarray(base, float)
    T = np.broadcast_to(T, np.broadcast_shapes(T.shape, q.shape[:-1] + (4, 4)))
    frames = []
    for j in range(N):
        T = T @ origins[j]
        A = np.eye(4)
        A[:3, :3] = aligned_rotation(axes[j])
        frames.append(T @ A)
        T = T @ joint_motion(axes[j], bool(prismatic[j]), q[..., j])
    frames.append(T @ np.asarray(tip, float))
    return np.stack(frames, axis=-3)


def link_frames(base, origins, axes, prismatic, q) -> np.ndarray:
    """The frames of the chain's moving links (the child link of each joint), ``(..., N, 4, 4)``,
    in the frame of ``base``; arguments as :func:`chain_frames`."""
    origins = np.asarray(origins, float)
    q = np.asarray(q, float)
    T = np.asarray(base, float)
    T = np.broadcast_to(T, np.broadcast_shapes(T.shape, q.shape[:-1] + (4, 4)))
    out = []
    for j in range(origins.shape[0]):
        T = T @ origins[j] @ joint_motion(np.asarray(axes, float)[j], bool(prismatic[j]), q[..., j])
        out.append(T)
    return np.stack(out, axis=-3) if out else np.zeros(q.shape[:-1] + (0, 4, 4))


def link_pose(base, origins, axes, prismatic, q, tip) -> np.ndarray:
    """The tip frame of a chain alone, ``(..., 4, 4)`` (the last of :func:`chain_frames`)."""
    return chain_frames(base, origins, axes, prismatic, q, tip)[..., -1, :, :]
