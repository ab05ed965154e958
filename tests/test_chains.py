"""URDF chains' forward kinematics and Jacobians against Pinocchio, the field's rigid-body library.

Random chains (revolute, prismatic and fixed joints with random origins and unaligned axes) are
written as URDF text; Pinocchio builds its model from that text with its own URDF parser, our
side parses it with graspcli.spec.urdf and composes graspcli.chains.chain_frames, and both give
the tip frame and the tip point's Jacobian (world-aligned) at random joint values: 1e-12.
"""

from __future__ import annotations

import numpy as np
import pytest

from graspcli.chains import aligned_rotation, axis_rotation, chain_frames, joint_motion, rpy_rotation
from graspcli.spatial import point_jacobian
from graspcli.spec.urdf import chain, parse_urdf

pin = pytest.importorskip("pinocchio")


def random_urdf(rng, n_joints: int, fixed_every: int = 3) -> tuple[str, list[str]]:
    """A serial chain base → … → tip of random joints; (URDF text, moving joint names)."""
    links = ["base"]
    joints, moving = [], []
    for k in range(n_joints):
        kind = "fixed" if (k % fixed_every == fixed_every - 1) else rng.choice(["revolute", "prismatic"])
        child = f"l{k}"
        xyz = rng.uniform(-0.1, 0.1, 3)
        rpy = rng.uniform(-np.pi, np.pi, 3)
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        limit = ' <limit lower="-10" upper="10" effort="1" velocity="1"/>' if kind != "fixed" else ""
        joints.append(f'<joint name="j{k}" type="{kind}"><parent link="{links[-1]}"/><child link="{child}"/>'
                      f'<origin xyz="{" ".join(repr(float(v)) for v in xyz)}" '
                      f'rpy="{" ".join(repr(float(v)) for v in rpy)}"/>'
                      f'<axis xyz="{" ".join(repr(float(v)) for v in axis)}"/>{limit}</joint>')
        links.append(child)
        if kind != "fixed":
            moving.append(f"j{k}")
    body = "".join(f'<link name="{name}"/>' for name in links) + "".join(joints)
    return f'<?xml version="1.0"?><robot name="random">{body}</robot>', moving


def pinocchio_tip(text: str, q: np.ndarray, tip: str):
    model = pin.buildModelFromXML(text)
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    fid = model.getFrameId(tip)
    T = data.oMf[fid].homogeneous
    J = pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    return T, J, model


@pytest.mark.parametrize("seed", range(12))
def test_random_chain_tip_frame_and_jacobian_match_pinocchio(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 10))
    text, moving = random_urdf(rng, n)
    robot = parse_urdf(text.encode(), "random.urdf")
    c = chain(robot, "base", f"l{n - 1}", need_moving=False)
    assert c.names == tuple(moving)
    q = rng.uniform(-2.0, 2.0, len(moving))
    frames = chain_frames(np.eye(4), c.origins, c.axes, c.prismatic, q, c.tip)
    Jv, Jw = point_jacobian(frames, np.zeros(3), c.prismatic)
    T_ref, J_ref, model = pinocchio_tip(text, q, f"l{n - 1}")
    assert model.nq == len(moving)  # every moving joint is one Pinocchio coordinate, in chain order
    np.testing.assert_allclose(frames[-1], T_ref, rtol=0, atol=1e-12)
    np.testing.assert_allclose(Jv, J_ref[:3], rtol=0, atol=1e-12)
    np.testing.assert_allclose(Jw, J_ref[3:], rtol=0, atol=1e-12)


def test_stacked_joint_values_give_the_frames_of_each_point():
    rng = np.random.default_rng(99)
    text, moving = random_urdf(rng, 7)
    robot = parse_urdf(text.encode(), "random.urdf")
    c = chain(robot, "base", "l6")
    Q = rng.uniform(-2.0, 2.0, (5, len(moving)))
    stacked = chain_frames(np.eye(4), c.origins, c.axes, c.prismatic, Q, c.tip)
    for q, F in zip(Q, stacked):
        T_ref, _, _ = pinocchio_tip(text, q, "l6")
        np.testing.assert_allclose(F[-1], T_ref, rtol=0, atol=1e-12)


def test_rpy_is_the_extrinsic_xyz_rotation_of_urdf():
    rng = np.random.default_rng(3)
    rpy = rng.uniform(-np.pi, np.pi, 3)
    ref = pin.rpy.rpyToMatrix(*rpy)
    np.testing.assert_allclose(rpy_rotation(rpy), ref, rtol=0, atol=1e-14)


def test_joint_motion_about_an_axis_is_the_matrix_exponential():
    from scipy.linalg import expm

    from graspcli.spatial import cross_matrix

    axis = np.array([1.0, 2.0, -0.5]) / np.linalg.norm([1.0, 2.0, -0.5])
    np.testing.assert_allclose(axis_rotation(axis, 0.7), expm(0.7 * cross_matrix(axis)), rtol=0, atol=1e-14)
    np.testing.assert_allclose(joint_motion(axis, True, 0.3)[:3, 3], 0.3 * axis, rtol=0, atol=1e-15)


@pytest.mark.parametrize("axis", [[0, 0, 1], [0, 0, -1], [1, 0, 0], [0.9, 0.1, 0.0], [0.3, -0.4, 0.866]])
def test_aligned_rotation_is_a_rotation_with_the_axis_as_z(axis):
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    R = aligned_rotation(a)
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-14)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-14)
    np.testing.assert_allclose(R[:, 2], a, atol=1e-15)
