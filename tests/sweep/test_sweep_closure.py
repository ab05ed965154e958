"""The closure sweep hook: μ, torque length and contact positions stacked, equal to the
point-by-point path at every point; the closure boundary μ* by bisection."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from graspcli import sweep as sw
from graspcli.spec import load_spec
from graspcli.spec.load import parse_yaml
from conftest import SPECS

THREE = SPECS / "closure_three_finger_frictional.yaml"


def _spec(path, text=None):
    return load_spec(str(path), text=text if text is not None else path.read_text())


def _both(spec, ranges, lists=()):
    axes = sw.make_axes(spec, ranges, lists)
    doc = parse_yaml(spec.text, spec.source)
    mesh = np.meshgrid(*[a.values for a in axes], indexing="ij")
    points = np.stack([m.ravel() for m in mesh], axis=-1)
    fast, vectorized = sw.evaluate(spec, doc, "closure", axes, points)
    rows = [{t: float(points[i, k]) for k, a in enumerate(axes) for t in a.targets} for i in range(len(points))]
    slow = [sw._points_figures(doc, spec.source, spec.text, "closure", [r])[0] for r in rows]  # one by one
    return fast, vectorized, slow


def _assert_same(fast, slow):
    np.testing.assert_array_equal(fast.verdict, [s["verdict"] for s in slow])
    np.testing.assert_array_equal(fast.stable, [s["stable"] for s in slow])
    np.testing.assert_allclose(fast.margin, [s["margin"] for s in slow], rtol=1e-9, atol=1e-12)


def test_mu_sweep_of_the_three_finger_spec_is_vectorized_and_equals_the_point_by_point_path():
    fast, vectorized, slow = _both(_spec(THREE), ("contacts.mu=0:1.5:31",))
    assert vectorized
    _assert_same(fast, slow)


def test_the_closure_boundary_of_the_three_finger_spec_is_mu_star_tan_30_degrees():
    spec = _spec(THREE)
    root = sw.run_sweep(spec, sw.make_axes(spec, ("contacts.mu=0.1:1.5:15",)), ("closure",))
    pts = root["sweep/closure/boundary/axis_0"].data
    assert pts.shape == (1, 1)
    # a point within closure_rtol (1e-9) of ε = 0 is marginal, not stable: with dε/dμ ≈ 0.5 at μ*
    # the located boundary sits up to 2e-9 above it
    assert pts[0, 0] == pytest.approx(math.tan(math.pi / 6), abs=5e-9)
    assert root["sweep/closure"].attrs["vectorized"] is True


def test_per_contact_mu_positions_and_torque_length_sweeps_equal_the_point_by_point_path():
    spec = _spec(THREE)
    fast, vectorized, slow = _both(spec, ("contacts.points[1].position[0]=-0.02:0.02:5",
                                          "analyses.closure.torque_length=0.01:0.1:3"),
                                   ("contacts.points[0].mu=0.2,0.6,1.2",))
    assert vectorized
    _assert_same(fast, slow)


def test_planar_spec_mu_option_sweep_is_vectorized_and_negative_mu_is_an_invalid_point():
    data = yaml.safe_load((SPECS / "example1.yaml").read_text())
    data["analyses"] = {"closure": {"mu": 0.2}}
    spec = _spec(SPECS / "example1.yaml", yaml.safe_dump(data))
    fast, vectorized, slow = _both(spec, ("analyses.closure.mu=-0.1:0.4:6",))
    assert vectorized
    _assert_same(fast, slow)
    assert fast.verdict[0] == "invalid" and "must be >= 0" in fast.messages[0]
    # two opposed fingers: in closure for every μ > 0 (Nguyen), not at μ = 0
    np.testing.assert_array_equal(fast.stable, [False, False, True, True, True, True])


def test_swept_normals_are_built_as_one_stack_and_equal_the_point_by_point_path():
    spec = _spec(THREE)
    fast, vectorized, slow = _both(spec, ("contacts.points[0].normal[1]=0.2:0.8:3",))
    assert vectorized
    _assert_same(fast, slow)


def test_fields_the_hook_does_not_stack_fall_back_to_the_point_by_point_path():
    spec = _spec(THREE, THREE.read_text().replace("closure: {}", "closure: {closure_rtol: 1e-9}"))
    fast, vectorized, slow = _both(spec, ("analyses.closure.closure_rtol=1e-9:1e-6:3",))
    assert not vectorized
    _assert_same(fast, slow)


def test_planar_fields_that_leave_the_contacts_alone_are_stacked_with_the_builders_rules():
    spec = _spec(SPECS / "appendix_f_four_fingers.yaml")
    fast, vectorized, slow = _both(spec, ("fingers[0].contact.kappa_object=-300:100:5",
                                          "fingers[1].contact.normal_force=-5:10:4"),
                                   ("fingers[2].joints[1].stiffness=-1,5",))
    assert vectorized
    _assert_same(fast, slow)
    assert np.any(fast.verdict == "invalid") and np.any(fast.stable)
