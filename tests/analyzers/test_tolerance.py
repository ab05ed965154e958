"""The equilibrium tolerance is relative to the grasp's own force scale at every magnitude a
spec can state (with the absolute floor only where the residual is rounding), in every
analyzer that checks equilibrium."""

from __future__ import annotations


import numpy as np
import pytest

from conftest import SPECS
from conftest import validate_text as validate
from graspcli.analyzers import gravity_spring, tolerance as tol

EX1 = (SPECS / "example1.yaml").read_text()
CD5 = (SPECS / "contact_dynamics_example5_ellipsoid.yaml").read_text()
EXPONENTS = [-300, -250, -150, -50, -10, 0, 10, 50, 150, 250, 300]


def test_norm_neither_underflows_nor_overflows_where_numpy_linalg_norm_does():
    for scale in (1e-300, 1e-160, 1.0, 1e160, 1e300):
        v = np.array([3.0, 4.0]) * scale
        assert tol.norm(v) == pytest.approx(5 * scale, rel=1e-15)
    assert np.linalg.norm(np.array([3e-300, 4e-300])) == 0.0  # the failure this replaces
    assert tol.norm(np.zeros((4, 0))).shape == (4,)


def test_within_is_relative_with_the_smallest_normal_double_as_floor():
    assert tol.within(1e-306, 1e-300, 1e-6) and not tol.within(2e-306, 1e-300, 1e-6)
    assert tol.within(tol.FLOOR, 0.0, 1e-6) and not tol.within(2 * tol.FLOOR, 0.0, 1e-6)


@pytest.mark.parametrize("exponent", EXPONENTS)
def test_a_balanced_planar_grasp_is_balanced_at_every_magnitude(tmp_path, exponent):
    code, out = validate(tmp_path, EX1.replace("normal_force: 10", f"normal_force: 1e{exponent}"))
    assert code == 0, out


@pytest.mark.parametrize("exponent", EXPONENTS)
def test_an_unbalanced_planar_grasp_is_unbalanced_at_every_magnitude(tmp_path, exponent):
    text = EX1.replace("normal_force: 10", f"normal_force: 1.2e{exponent}", 1)
    code, out = validate(tmp_path, text.replace("normal_force: 10", f"normal_force: 1e{exponent}"))
    assert code == 2 and "not in wrench equilibrium" in out, out


@pytest.mark.parametrize("exponent", [-300, -150, 0, 150])
def test_contact_dynamics_equilibrium_at_every_magnitude(tmp_path, exponent):
    code, out = validate(tmp_path, CD5.replace("normal_force: 5", f"normal_force: 5e{exponent}"))
    assert code == 0, out
    unbalanced = CD5.replace("normal_force: 5", f"normal_force: 6e{exponent}", 1)
    code, out = validate(tmp_path, unbalanced.replace("normal_force: 5", f"normal_force: 5e{exponent}"))
    assert code == 2 and "not in equilibrium" in out, out


@pytest.mark.parametrize("exponent", [-300, -150, 0, 150, 300])
def test_gravity_spring_balanced_states_scale_with_the_forces(exponent):
    s = 10.0 ** exponent
    r = np.array([0.05, 0.05, 0.05])
    forces = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 1.0], [0.0, 0.0, 1.0]]) * s
    balanced = np.array([0.0, 0.0, 1e-9, 0.0, 0.0, 0.0]) * s  # 1e-9 of the force scale: within 1e-6
    unbalanced = np.array([0.0, 0.0, 1e-3, 0.0, 0.0, 0.0]) * s
    for residual, expected in ((balanced, True), (unbalanced, False)):
        got = gravity_spring.balanced_states(forces, residual, r, 0.0, 0.0, 9.8, 1e-6)
        assert bool(got) is expected, (exponent, residual)
