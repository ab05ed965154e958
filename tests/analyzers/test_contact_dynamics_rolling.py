"""Contact kinematics and torques against a geometric simulation: an ellipsoid rolling without
slip on a spherical fingertip, the contact found from the geometry (contact_dynamics_rolling_sim).

First order is shown by the error shrinking at least in proportion to the rotation: from
rotation h to h/10 the relative errors must fall at least tenfold (within 2 %; at the
ellipsoid's vertex the second-order term vanishes by symmetry and they fall a hundredfold) and
be small at the smaller one.
"""

from __future__ import annotations

import numpy as np
import pytest

from graspcli.analyzers import contact_dynamics as cd
from graspcli.spec.contact_dynamics import ellipsoid_curvature
from contact_dynamics_rolling_sim import RollingEllipsoid
from contact_dynamics_specs import ellipsoid_point, floats, run, tangent_basis

AXES = np.array([0.03, 0.045, 0.06])
RHO = 0.02  # fingertip radius, m
COM = np.array([0.004, -0.006, 0.003])  # off the ellipsoid's centre: a general lever arm
FORCE = np.array([1.2, -0.7, -5.0])  # in the contact frame: a tangential part too
CASES = [((0.4, 0.3), 0.7, (0.6, -0.8)), ((2.2, -0.9), 2.1, (-0.3, 0.95)), ((0.0, 0.0), 0.0, (1.0, 0.0)),
         ((-1.3, 1.1), -0.4, (0.2, 0.5))]


def contact_setup(angles, alpha):
    x0, n = ellipsoid_point(AXES, *angles)
    t = tangent_basis(n, alpha)
    C = np.column_stack([t, np.cross(n, t), n])
    K_r = ellipsoid_curvature(AXES, np.zeros(3), x0, C) + np.eye(2) / RHO
    return x0, C, K_r


def simulate(x0, C, dtheta):
    """Body displacement of the contact, fingertip displacement and torque change, all in C."""
    sim = RollingEllipsoid(AXES, x0, RHO)
    F_world = C @ FORCE  # the finger's force is constant in the finger's (world) frame
    tau0, on_finger0 = sim.torque_about(COM, F_world), sim.finger_contact()
    sim.roll(C @ np.array([dtheta[0], dtheta[1], 0.0]))  # no spin about the normal
    return (C.T @ (sim.contact_body - x0), C.T @ (sim.finger_contact() - on_finger0),
            C.T @ (sim.torque_about(COM, F_world) - tau0))


def errors(x0, C, K_r, T, direction, h):
    dtheta = h * np.asarray(direction) / np.linalg.norm(direction)
    ds_obj, ds_finger, dtau = simulate(x0, C, dtheta)
    ds = cd.rolling_displacement_map(K_r) @ dtheta
    tau = T @ dtheta
    rel = lambda a, b: np.linalg.norm(a - b) / np.linalg.norm(b)
    return np.array([rel(ds_obj[:2], ds), rel(ds_finger[:2], ds), rel(dtau[:2], tau)])


def first_order(x0, C, K_r, T, direction):
    big, small = errors(x0, C, K_r, T, direction, 1e-4), errors(x0, C, K_r, T, direction, 1e-5)
    assert np.all(small < 1e-5), small
    assert np.all(big / small > 9.8), big / small


@pytest.mark.parametrize("angles, alpha, direction", CASES)
def test_contact_moves_by_K_r_inv_J_dtheta_on_both_surfaces_and_torque_by_T_dtheta(angles, alpha, direction):
    x0, C, K_r = contact_setup(angles, alpha)
    F = FORCE
    T = cd.attractive_torque_matrix(K_r, F) + cd.repulsive_torque_matrix(cd.lever_arm(C, x0, COM), F)
    first_order(x0, C, K_r, T, direction)


def test_rolling_keeps_the_contact_on_the_surface_and_the_normal_direction_unchanged():
    """The simulated contact stays on the ellipsoid and moves tangentially: its normal
    component is second order (a sanity check of the referee itself)."""
    x0, C, K_r = contact_setup((0.4, 0.3), 0.7)
    for h in (1e-3, 1e-4):
        ds, _, _ = simulate(x0, C, h * np.array([0.6, -0.8]))
        assert abs(ds[2]) < 2 * h * np.linalg.norm(ds[:2])
        assert np.linalg.norm(ds[:2]) == pytest.approx(h * np.linalg.norm(cd.rolling_displacement_map(K_r)
                                                                            @ np.array([0.6, -0.8])), rel=1e-2)


def test_dropping_either_torque_part_breaks_the_agreement():
    """The check can fail: attractive or repulsive alone misses the simulated torque."""
    x0, C, K_r = contact_setup((0.4, 0.3), 0.7)
    r = cd.lever_arm(C, x0, COM)
    dtheta = 1e-5 * np.array([0.6, -0.8])
    _, _, dtau = simulate(x0, C, dtheta)
    for T in (cd.attractive_torque_matrix(K_r, FORCE), cd.repulsive_torque_matrix(r, FORCE)):
        assert np.linalg.norm(dtau[:2] - T @ dtheta) > 0.05 * np.linalg.norm(dtau[:2])


def test_analyzer_matrices_from_a_spec_match_the_rolling_simulation():
    """Through the spec (ellipsoid shorthand at a general point, spherical fingertip, centre of
    mass and force as above): the analyzer's K_r⁻¹J and T_i agree with the geometry."""
    x0, C, _ = contact_setup((2.2, -0.9), 2.1)
    x1, n1 = ellipsoid_point(AXES, -0.5, 0.4)
    contact = lambda x, n, t, F: {"position": floats(x), "normal": floats(n), "tangent": floats(t),
                                  "object_curvature": {"ellipsoid": floats(AXES)},
                                  "finger_curvature": {"sphere": RHO}, "force": floats(F)}
    data = {"contact_dynamics": {
        "inertia": {"ellipsoid": floats(AXES), "mass": 0.3}, "center_of_mass": floats(COM),
        "rolling_resistance": 0.001,
        "contacts": [contact(x0, C[:, 2], C[:, 0], FORCE), contact(x1, n1, tangent_basis(n1, 0.0), [0, 0, -5.0])]}}
    res = run(data, allow_unbalanced=True)
    g = res["contacts/1"]
    np.testing.assert_allclose(g["frame"].data, C, atol=1e-12)
    K_r = g["K_r"].data
    np.testing.assert_allclose(g["displacement_map"].data, cd.rolling_displacement_map(K_r), rtol=1e-14)
    first_order(x0, C, K_r, g["torque/T"].data, (-0.3, 0.95))
    assert res.attrs["equilibrium"] is False
