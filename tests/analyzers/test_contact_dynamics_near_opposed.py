"""Nearly opposed contacts keep the near-zero modes in the deciding spectrum (review finding:
with a loose 'opposed' tolerance a genuinely nonzero, possibly unstable, pair was removed as a
structural zero)."""

import math

import pytest

from graspcli.pipeline import analyze
from graspcli.spec import load_spec
from conftest import SPECS

A_, B_ = 0.03, 0.04


def left_contact(theta: float) -> str:
    x, y = -A_ * math.cos(theta), B_ * math.sin(theta)
    nx, ny = x / A_**2, y / B_**2
    norm = math.hypot(nx, ny)
    nx, ny = nx / norm, ny / norm
    return (f"      position: [{x!r}, {y!r}, 0]\n      normal: [{nx!r}, {ny!r}, 0]\n"
            f"      tangent: [{ny!r}, {-nx!r}, 0]\n")


def spec_at(theta: float):
    text = (SPECS / "contact_dynamics_example5_ellipsoid.yaml").read_text()
    text = text.replace("      position: [-30 mm, 0, 0]\n      normal: [-1, 0, 0]\n      tangent: [0, 1, 0]"
                        "             # y = (−x) × y = −z: R22 = diag(1, −1) as in Sec. 4.4\n", left_contact(theta))
    text = text.replace("  contact-dynamics: {}", "  contact-dynamics: {allow_unbalanced: true}")
    assert "position: [-30 mm" not in text
    return load_spec("near.yaml", text=text)


def test_exactly_opposed_contacts_remove_four_structural_zeros():
    assert analyze(spec_at(0.0))["contact-dynamics"].attrs["structural_zeros"] == 4


@pytest.mark.parametrize("theta", [3e-5, 1e-4, 1e-3])
def test_nearly_opposed_contacts_are_not_treated_as_opposed(theta):
    g = analyze(spec_at(theta))["contact-dynamics"]
    assert g.attrs["structural_zeros"] == 2
    # the near-zero pair is part of the deciding spectrum, not silently removed
    assert g["remaining_eigenvalues"].data.size == 6
