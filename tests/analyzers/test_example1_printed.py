"""The paper's printed Example 1 numbers (eqs. 64–72, Tables 3–6), to 3 significant figures.

Magnitudes are as printed; signs are those the conventions give (README "Conventions"),
checked independently by the brute-force referee. Known misprints: U_αα[1,1] is 9.18e5
(printed 9.15e5; the printed eigenvalues 2.74e6 and 1.66e4 need 9.18e5), and Table 3's
eigenvalues are 3.10e3, −0.347, −1.41e3.
"""

import numpy as np
import pytest

from graspcli.pipeline import analyze
from graspcli.spec import load_spec
from conftest import SPECS


@pytest.fixture(scope="module")
def result():
    return analyze(load_spec(str(SPECS / "example1.yaml")))


def close3(actual, printed):
    """Equal to the printed value at 3 significant figures (entries printed as 0 stay ~0)."""
    actual, printed = np.asarray(actual, float), np.asarray(printed, float)
    scale = np.max(np.abs(printed))
    np.testing.assert_allclose(actual, printed, rtol=5e-3, atol=5e-3 * scale * 1e-3)


def test_sliding_finger_wrenches_balance(result):
    close3(result["sliding/fingers/right/wrench"].data, [10, 0, 0])
    close3(result["sliding/fingers/left/wrench"].data, [-10, 0, 0])
    assert result["sliding"].attrs["equilibrium"]


def test_sliding_conditions_eq65(result):
    c = result["sliding/fingers/right/conditions"]
    close3(c["U_aa"].data, [[9.18e5, -1.28e6], [-1.28e6, 1.84e6]])
    close3(c["U_aa_eigenvalues"].data, [2.74e6, 1.66e4])
    close3(c["schur"].data, [[10.0]])
    assert c.attrs["verdict"] == "stable"


def test_sliding_finger_stiffness_eq66(result):
    close3(result["sliding/fingers/right/stiffness"].data,
           [[1.55e3, 216, 2.16], [216, -707, -7.07], [2.16, -7.07, -0.171]])
    close3(result["sliding/fingers/left/stiffness"].data,
           [[1.55e3, -216, 2.16], [-216, -707, 7.07], [2.16, 7.07, -0.171]])


def test_sliding_grasp_stiffness_eq67_and_table3(result):
    g = result["sliding/grasp"]
    close3(g["stiffness"].data, [[3.10e3, 0, 4.33], [0, -1.41e3, 0], [4.33, 0, -0.341]])
    close3(g["eigenvalues"].data, [3.10e3, -0.347, -1.41e3])
    V = g["eigenvectors"].data
    close3(np.abs(V), [[1.00, 1.40e-3, 0], [0, 0, 1], [1.40e-3, 1.00, 0]])
    assert result["sliding"].attrs["verdict"] == "unstable"


def test_sliding_effects_table4(result):
    e = result["sliding/fingers/right/effects"]
    close3(e["b_kappa_object"].data, [0.216, -0.707, -0.0171])
    close3(e["b_kappa_finger"].data, [0.230, -0.361, -0.00361])
    close3(np.abs(e["b_stiffness"].data), [[8.79, 1.12, 0.0112], [7.77, 0.300, 0.00300],
                                           [5.47, 1.37, 0.0137], [2.35, 1.035, 0.0104]])
    left = result["sliding/fingers/left/effects"]
    close3(left["b_kappa_object"].data, [0.216, 0.707, -0.0171])


def test_rolling_conditions_eq70(result):
    c = result["rolling/fingers/right/conditions"]
    close3(c["U_aa"].data, [[5.32e6]])
    close3(c["schur"].data, [[10.0]])


def test_rolling_finger_stiffness_eq71(result):
    close3(result["rolling/fingers/right/stiffness"].data,
           [[3.25e3, -3.86e3, -76.8], [-3.86e3, 9.06e3, 182], [-76.8, 182, 3.49]])
    close3(result["rolling/fingers/left/stiffness"].data,
           [[3.25e3, 3.86e3, -76.8], [3.86e3, 9.06e3, -182], [-76.8, -182, 3.49]])


def test_rolling_grasp_stiffness_eq72_and_table5(result):
    g = result["rolling/grasp"]
    close3(g["stiffness"].data, [[6.51e3, 0, -154], [0, 1.81e4, 0], [-154, 0, 6.98]])
    close3(g["eigenvalues"].data, [1.81e4, 6.51e3, 3.35])
    close3(np.abs(g["eigenvectors"].data), [[0, 1.00, 2.36e-2], [1, 0, 0], [0, 2.36e-2, 1.00]])
    assert result["rolling"].attrs["verdict"] == "stable"


def test_rolling_effects_table6(result):
    e = result["rolling/fingers/right/effects"]
    close3(np.abs(e["b_kappa"].data), [0.0456, 0.0801, 0.00493])
    close3(np.abs(e["b_stiffness"].data), [[15.8, 15.7, 0.314], [6.13, 3.62, 0.0729],
                                           [3.15, 19.3, 0.386], [5.11, 16.8, 0.335]])


def test_rolling_is_stiffer_than_sliding_eq63(result):
    D = result["rolling/grasp/difference"].data
    assert np.all(np.linalg.eigvalsh(D) >= -1e-9 * np.abs(D).max())
    np.testing.assert_allclose(D, result["rolling/grasp/stiffness"].data - result["sliding/grasp/stiffness"].data,
                               rtol=1e-9, atol=1e-9)


def test_weighted_stiffness_eq69_keeps_the_signs_of_the_eigenvalues(result):
    w = result["rolling/grasp/weighted"]
    M = np.diag([1e-3, 1e-3, np.pi / 180])
    np.testing.assert_allclose(w["stiffness"].data, M @ result["rolling/grasp/stiffness"].data @ M, rtol=1e-12)
    assert np.all(w["eigenvalues"].data > 0)


def variant(old: str, new: str):
    text = (SPECS / "example1.yaml").read_text().replace(old, new)
    return analyze(load_spec("variant.yaml", text=text))


def test_rolling_becomes_unstable_with_100_N_grip_or_soft_joints_sec712():
    grip = variant("normal_force: 10", "normal_force: 100")
    soft = variant("stiffness: 10", "stiffness: 1")
    for r in (grip, soft):
        lam = r["rolling/grasp/eigenvalues"].data
        assert np.sum(lam < 0) == 1 and r["rolling"].attrs["verdict"] == "unstable"


def test_sliding_becomes_stable_with_a_concave_object_surface():
    # the paper's "(κ_o, κ_f) = (100, 50)" does not reproduce under any sign reading; (−100, 200) does
    r = variant("kappa_object: 100", "kappa_object: -100")
    assert r["sliding"].attrs["verdict"] == "stable"
    assert variant("kappa_finger: 200", "kappa_finger: 50")["sliding"].attrs["verdict"] == "unstable"
