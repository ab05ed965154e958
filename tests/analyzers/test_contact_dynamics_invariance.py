"""The spectrum is a property of the grasp, not of the frames: invariant under rotating either
contact's tangent axes (curvature directions and tangential forces re-expressed) and under
swapping the two contacts — through the spec, for a general and for an opposed grasp."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from graspcli.analyzers import contact_dynamics as cd
from contact_dynamics_specs import EXAMPLE5, GeneralGrasp, load_example, run

RTOL = 1e-10


def same_spectrum(a, b):
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape
    assert np.max(np.abs(cd.match_spectra(a, b) - a)) <= RTOL * np.max(np.abs(a))


@pytest.fixture(scope="module")
def general():
    return run(GeneralGrasp().spec())


def test_general_grasp_is_in_equilibrium_with_two_structural_zeros(general):
    assert general.attrs["equilibrium"] and general.attrs["structural_zeros"] == 2
    assert not general.attrs["opposed"] and not general.attrs["special_class"]
    assert general["remaining_eigenvalues"].data.shape == (6,)
    assert general.attrs["invariance_residual"] < 1e-14
    # tangential forces are present in both contact frames: the repulsive F_t r_tᵀ part is exercised
    for name in ("c1", "c2"):
        assert np.linalg.norm(general[f"contacts/{name}/force"].data[:2]) > 1.0


@pytest.mark.parametrize("alphas", [(0.9, 0.0), (0.0, -2.3), (1.7, 4.0)])
@pytest.mark.parametrize("dissipation", ["coupled", "local"])
def test_rotating_either_contacts_tangent_axes_leaves_the_eigenvalues_unchanged(general, alphas, dissipation):
    base = general if dissipation == "coupled" else run(GeneralGrasp().spec(dissipation=dissipation))
    turned = run(GeneralGrasp().spec(alphas=alphas, dissipation=dissipation))
    same_spectrum(base["remaining_eigenvalues"].data, turned["remaining_eigenvalues"].data)
    assert not np.allclose(base["A"].data, turned["A"].data)  # the frames did change


def test_swapping_the_contacts_leaves_the_eigenvalues_unchanged(general):
    swapped = run(GeneralGrasp().spec(order=(1, 0)))
    assert list(swapped["contacts"].children) == ["c2", "c1"]
    same_spectrum(general["remaining_eigenvalues"].data, swapped["remaining_eigenvalues"].data)
    np.testing.assert_allclose(swapped["contacts/c1/torque/T"].data, general["contacts/c1/torque/T"].data, rtol=1e-13)


def test_opposed_grasp_invariant_under_tangent_rotation_and_swap():
    data = load_example(EXAMPLE5)
    data["contact_dynamics"]["contacts"][0]["finger_curvature"] = {"cylinder": 0.05, "axis": 0.3}
    base = run(data)
    assert base.attrs["structural_zeros"] == 4 and not base.attrs["special_class"]
    turned = copy.deepcopy(data)
    c = turned["contact_dynamics"]["contacts"][0]
    a = 0.8  # new tangent = cos a · y + sin a · z of the object; the cylinder axis turns by −a in it
    c["tangent"] = [0.0, float(np.cos(a)), float(np.sin(a))]
    c["finger_curvature"] = {"cylinder": 0.05, "axis": 0.3 - a}
    same_spectrum(base["remaining_eigenvalues"].data, run(turned)["remaining_eigenvalues"].data)
    swapped = copy.deepcopy(data)
    swapped["contact_dynamics"]["contacts"].reverse()
    same_spectrum(base["remaining_eigenvalues"].data, run(swapped)["remaining_eigenvalues"].data)


def test_a_wrongly_re_expressed_curvature_changes_the_eigenvalues(general):
    """The invariance check can fail: turning the tangent without turning the fingertip's
    cylinder axis describes another grasp."""
    data = GeneralGrasp().spec(alphas=(0.9, 0.0))
    data["contact_dynamics"]["contacts"][0]["finger_curvature"]["axis"] += 0.9
    other = run(data)["remaining_eigenvalues"].data
    ref = general["remaining_eigenvalues"].data
    assert np.max(np.abs(cd.match_spectra(ref, other) - ref)) > 1e-3 * np.max(np.abs(ref))
