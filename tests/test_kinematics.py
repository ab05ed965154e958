"""Planar kinematics against finite differences of forward kinematics, on stacks."""

import numpy as np
import pytest

from graspcli import kinematics as kin


def forward(base, fixed, prismatic, q):
    A = base
    for F, p, qj in zip(fixed, prismatic, q):
        A = A @ F @ (kin.a_t(qj) if p else kin.a_r(qj))
    return A


def test_finger_jacobian_is_the_body_twist_of_the_tip_by_finite_differences():
    rng = np.random.default_rng(3)
    fixed = [kin.a_t(*rng.normal(0, 0.02, 2)) @ kin.a_r(rng.normal()) for _ in range(5)]
    prismatic = np.array([False, True, False, False, True])
    base, tip = kin.a_tr([0.01, -0.02, 0.3]), kin.a_t(0.02, 0.005) @ kin.a_r(0.4)
    frames = kin.chain_frames(base, fixed)
    A0 = frames[-1] @ tip
    J = kin.finger_jacobian(frames, A0, prismatic)
    h = 1e-6
    for j in range(5):
        dq = np.zeros(5)
        dq[j] = h
        Ap = forward(base, fixed, prismatic, dq) @ tip
        Am = forward(base, fixed, prismatic, -dq) @ tip
        body = kin.inverse(A0) @ (Ap - Am) / (2 * h)  # [[Ω ω, v], [0, 0]]
        np.testing.assert_allclose([body[0, 2], body[1, 2], body[1, 0]], J[:, j], atol=1e-8)


def test_functions_work_on_stacks_of_matrices():
    theta = np.linspace(0, 1, 7)
    A = kin.a_tr(np.stack([theta, -theta, theta], -1))
    assert A.shape == (7, 3, 3)
    np.testing.assert_allclose(kin.inverse(A) @ A, np.broadcast_to(np.eye(3), (7, 3, 3)), atol=1e-14)
    np.testing.assert_allclose(kin.angle(A), theta, atol=1e-15)


@pytest.mark.parametrize("kappa", [-50.0, 1e-9, 0.0, 100.0])
def test_surface_frame_moves_along_the_curve_and_is_smooth_through_flat(kappa):
    alpha = 1e-3
    A = kin.surface_frame(alpha, kappa)
    # unit speed along the tangent, turning at rate κ
    eps = 1e-7
    d = (kin.surface_frame(eps, kappa)[:2, 2] - kin.surface_frame(-eps, kappa)[:2, 2]) / (2 * eps)
    np.testing.assert_allclose(d, [0.0, 1.0], atol=1e-7)
    assert kin.angle(A) == pytest.approx(kappa * alpha, abs=1e-15)
    np.testing.assert_allclose(kin.surface_frame(alpha, kappa)[:2, 2], kin.surface_frame(alpha, kappa + 1e-12)[:2, 2],
                               atol=1e-15)


def test_twist_map_moves_a_rigid_body_twist_to_another_point():
    A_b_a = kin.a_t(0.3, -0.1) @ kin.a_r(0.7)  # frame b seen from a
    B = kin.twist_map(A_b_a)
    v_b, w = np.array([0.2, -0.5]), 1.3
    # velocity of a's origin as a point of body b, in a's axes: R v_b + ω × (0 − p_b^a)
    expected = A_b_a[:2, :2] @ v_b + w * kin.OMEGA @ (-A_b_a[:2, 2])
    np.testing.assert_allclose((B @ np.r_[v_b, w])[:2], expected, atol=1e-15)
