"""Appendix F (Table A1, eq. A35): the four-finger grasp's sliding stiffness.

The paper prints H = diag(9.71e3, 1.89e4, 1.69). The spec's reading of the damaged placement
table (see its header) reproduces H22 and H33 to three figures; H11 comes out 9.41e3, taken to
be a misprint of 9.71e3 (no reading of the table that keeps H22 and H33 gives 9.71e3).
"""

from __future__ import annotations

import numpy as np

from graspcli.analyzers import sliding
from graspcli.spec import load_spec

from tests.conftest import SPECS


def test_sliding_stiffness_is_the_printed_diagonal_with_H11_misprinted():
    spec = load_spec(str(SPECS / "appendix_f_four_fingers.yaml"))
    res = sliding.analyze(spec, {})
    H = res["grasp/stiffness"].data
    np.testing.assert_allclose(np.diag(H), [9.41e3, 1.89e4, 1.69], rtol=5e-3)
    off = H - np.diag(np.diag(H))
    assert np.abs(off).max() <= 1e-12 * np.abs(H).max()
    assert res.attrs["verdict"] == "stable" and res.attrs["margin"] == np.diag(H).min()
