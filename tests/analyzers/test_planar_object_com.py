"""The object's weight acts at ``object.com`` (Appendix B.1): G_o and H_o against the referee.

The referee's energy is U_o = −m gᵀ p_c(ε) with the exact centre-of-mass position, so its
finite differences check the weight's moment in G and its ζ-stiffness in H independently.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

from graspcli.errors import SpecError

from tests.analyzers import planar_cases as pc


@functools.lru_cache(maxsize=None)
def _referee(case: str, contact: str):
    return pc.referee.referee_planar(pc.model_to_referee(pc.load_case(case)), contact)


@pytest.mark.parametrize("case", ["offset_com", "offset_com_sideways"])
@pytest.mark.parametrize("contact", ["sliding", "rolling"])
def test_weight_at_the_centre_of_mass_matches_the_referee_energy(case, contact):
    spec, res = pc.package(case, contact)
    G_ref, H_ref = _referee(case, contact)
    G, H = res["grasp/wrench"].data, res["grasp/stiffness"].data
    H_o = res["grasp/object_stiffness"].data
    m, c = spec.object.mass, spec.planar.object_com
    g_o = spec.planar.object_pose[:2, :2].T @ spec.gravity
    assert H_o[2, 2] == pytest.approx(m * g_o @ c, rel=1e-12) and np.count_nonzero(H_o) == 1
    # the ζζ entry on its own scale: the weight's term is far above the agreement
    assert abs(H[2, 2] - H_ref[2, 2]) <= 1e-3 * abs(H_o[2, 2])
    assert pc.rel_dev(H, H_ref) <= 1e-6
    assert np.abs(G - G_ref).max() <= 1e-6 * np.abs(res["grasp/object_wrench"].data).max()


def test_sideways_centre_of_mass_gives_the_weight_a_moment():
    spec, res = pc.package("offset_com_sideways", "sliding")
    G_o = res["grasp/object_wrench"].data
    m, c = spec.object.mass, spec.planar.object_com
    g_o = spec.planar.object_pose[:2, :2].T @ spec.gravity
    np.testing.assert_allclose(G_o, [-m * g_o[0], -m * g_o[1], -m * (c[0] * g_o[1] - c[1] * g_o[0])], rtol=1e-12)
    assert abs(G_o[2]) > 1e-4 and res.attrs["equilibrium"] is False


def test_a_planar_grasp_refuses_a_three_component_centre_of_mass():
    d = pc.case_data("offset_com")
    d["object"]["com"] = [0.0, 0.0, 0.01]
    with pytest.raises(SpecError) as err:
        pc.load_data(d, "com.yaml")
    assert err.value.path == "object.com" and "2-component" in err.value.message
