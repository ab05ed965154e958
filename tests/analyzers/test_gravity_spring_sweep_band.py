"""The built-in β_g sweep judges Theorem 1 and the eigenvalues with the verdict's marginal band."""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

from graspcli.analyzers import gravity_spring
from graspcli.spec import load_spec

from tests.conftest import SPECS

TEXT = (SPECS / "gravity_spring_cone.yaml").read_text()


def _analyze(mass: float):
    spec = load_spec("cone.yaml", TEXT.replace("  mass: 4\n", f"  mass: {mass!r}\n"))
    return gravity_spring.analyze(spec, dict(spec.analyses["gravity-spring"]))


def test_cone_edge_on_a_grid_point_is_marginal_not_a_disagreement():
    """The mass is tuned so that β_g* is 47° to round-off, a point of the 1° grid: λ_min there
    is zero within eigen_rtol, Theorem 1's margin too, and the sweep still agrees."""
    target = math.radians(47.0)
    mass = brentq(lambda m: _analyze(m).attrs["beta_g_star"] - target, 3.0, 5.0, xtol=1e-15, rtol=1e-15)
    res = _analyze(mass)
    sw = res["sweep"]
    beta = sw["beta_g"].data
    k = int(np.argmin(np.abs(beta - target)))
    assert abs(beta[k] - target) < 1e-12 and abs(res.attrs["beta_g_star"] - target) < 1e-12
    lam = sw["min_eigenvalue"].data
    assert abs(lam[k]) <= 1e-9 * np.abs(res["hessian/eigenvalues"].data).max()
    assert sw.attrs["agree"] is True and sw.attrs["marginal_points"] >= 1
    # away from the edge both say the same, strictly
    away = np.abs(beta - target) > math.radians(0.5)
    np.testing.assert_array_equal(sw["stable_theorem1"].data[away], sw["stable_hessian"].data[away])
    np.testing.assert_array_equal(sw["stable_hessian"].data[away], lam[away] > 0)
