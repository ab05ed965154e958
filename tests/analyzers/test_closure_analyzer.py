"""The closure analyzer on specs: Example 1 (two frictionless fingers: not in closure),
Appendix F (four frictionless fingers: form closure), contact sets, planar rolling forces
against their cones, contact-dynamics contacts, the verdict record and the options."""

from __future__ import annotations

import copy
import io
import math

import numpy as np
import pytest
import yaml
from rich.console import Console

from graspcli.cli import Environment, run
from graspcli.errors import SpecError
from graspcli.pipeline import analyze
from graspcli.spec import load_spec
from conftest import SPECS
from tests.analyzers.closure_cases import analyze_contacts, contacts_spec, disc_contacts, disc_epsilon, epsilon


def _closure(path, text=None):
    spec = load_spec(str(path), text=text if text is not None else path.read_text())
    return analyze(spec, ("closure",))["closure"]


def _planar_text(data) -> str:
    return yaml.safe_dump(data, sort_keys=False)


def test_example1s_two_frictionless_fingers_are_not_in_closure_but_their_forces_hold():
    g = _closure(SPECS / "example1.yaml")
    assert g.attrs["verdict"].startswith("unstable") and g.attrs["stable"] is False
    assert g.attrs["force_closure"] is False and g.attrs["form_closure"] is False
    assert g.attrs["margin"] == 0.0 and g.attrs["wrench_rank"] == 1  # two opposed normals on one line
    assert g["forces"].attrs["verdict"].startswith("stable")
    np.testing.assert_allclose(g["contacts/normal"].data, [[-1, 0], [1, 0]], atol=1e-12)
    np.testing.assert_allclose(g["forces/force"].data, [[-10, 0], [10, 0]], atol=1e-12)


def test_appendix_f_four_frictionless_fingers_are_in_form_closure():
    g = _closure(SPECS / "appendix_f_four_fingers.yaml")
    assert g.attrs["verdict"].startswith("stable") and g.attrs["stable"] is True
    assert g.attrs["form_closure"] is True and g.attrs["force_closure"] is True
    assert g["form_closure"].attrs["rank"] == 3
    # equal normal forces balance (the four normals meet in pairs at (±L_o/2, 0))
    assert g["form_closure"].attrs["min_weight"] == pytest.approx(1.0, abs=1e-9)
    N = g["form_closure/normal_wrenches"].data
    np.testing.assert_allclose(N.sum(axis=0), 0.0, atol=1e-12)
    # ε_L1 = the inradius about the origin of the tetrahedron of the four normal wrenches
    # (forces at ±60°, ±120°, moments ±L_o/2 sin 60° / L with L = |p| = L_o √3/2): the
    # facet planes through three of them, by hand
    best = np.inf
    for drop in range(4):
        a, b, c = np.delete(N, drop, axis=0)
        u = np.cross(b - a, c - a)
        u /= np.linalg.norm(u)
        best = min(best, abs(u @ a))
    assert g.attrs["margin"] == pytest.approx(best, rel=1e-12)
    assert g.attrs["margin"] > 0


def test_planar_friction_from_options_turns_two_opposed_fingers_into_force_closure():
    data = yaml.safe_load((SPECS / "example1.yaml").read_text())
    data["analyses"] = {"closure": {"mu": 0.3}}
    g = _closure(SPECS / "example1.yaml", _planar_text(data))
    # Nguyen: the line between the contacts is each one's normal: closure for any μ > 0
    assert g.attrs["stable"] is True and g.attrs["form_closure"] is False
    assert g.attrs["margin"] == pytest.approx(epsilon(g["contacts/position"].data, g["contacts/normal"].data, 0.3))


@pytest.mark.parametrize("mu, holds", [(0.5, True), (0.2, False)])
def test_a_rolling_grasps_tangential_force_is_checked_against_its_cone(mu, holds):
    data = yaml.safe_load((SPECS / "example1.yaml").read_text())
    data["planar"]["fingers"][0]["contact"]["tangential_force"] = 3.0  # f_y in Σ_Lf of the right finger
    data["analyses"] = {"closure": {"mu": mu}}
    g = _closure(SPECS / "example1.yaml", _planar_text(data))
    f = g["forces"]
    assert f["ratio"].data[0] == pytest.approx(3.0 / (mu * 10.0))
    assert f["friction_margin"].data[0] == pytest.approx(mu * 10.0 - 3.0)
    # the right finger's Σ_Lf is Σ_Lo turned by π: f_y = 3 N on the finger is +3 N along y_o on the object
    np.testing.assert_allclose(f["force"].data[0], [-10.0, 3.0], atol=1e-12)
    assert f.attrs["within_cones"] is holds
    assert g.attrs["forces_verdict"].startswith("stable" if holds else "unstable")
    if not holds:
        assert "'right'" in g.attrs["forces_verdict"]


def test_per_contact_friction_overrides_the_default_and_names_are_checked():
    data = yaml.safe_load((SPECS / "example1.yaml").read_text())
    data["analyses"] = {"closure": {"mu": 0.3, "per_contact": {"left": {"model": "frictionless"}}}}
    g = _closure(SPECS / "example1.yaml", _planar_text(data))
    np.testing.assert_array_equal(g["contacts/mu"].data, [0.3, 0.0])
    # a frictionless contact's cone is its normal ray: the line between the contacts is on it, not
    # strictly inside (Nguyen), and the tangential force and the moment stay tied (rank 2)
    assert g.attrs["stable"] is False and g.attrs["wrench_rank"] == 2
    data["analyses"]["closure"]["per_contact"] = {"middle": {"mu": 0.1}}
    with pytest.raises(SpecError, match="no contact named 'middle'") as exc:
        _closure(SPECS / "example1.yaml", _planar_text(data))
    assert exc.value.path == "analyses.closure.per_contact.middle"


@pytest.mark.parametrize("n, mu", [(3, 0.4), (3, 1.7), (5, 0.9)])
def test_a_contact_set_on_a_disc_gives_the_closed_form_epsilon(n, mu):
    p, nrm = disc_contacts(n, radius=0.025, phase=0.3)
    g = analyze_contacts(p, nrm, mu)
    assert g.attrs["margin"] == pytest.approx(disc_epsilon(n, mu), rel=1e-9)
    assert g.attrs["torque_length"] == pytest.approx(0.025)
    assert g.attrs["epsilon_linf"] >= g.attrs["epsilon_l1"]  # the L1 set lies inside the L∞ set
    assert g.attrs["stable"] is True and g.attrs["margin"] > 0


def test_torque_length_option_and_object_com_change_the_moments_as_stated():
    p, nrm = disc_contacts(3, radius=0.025)
    g = analyze_contacts(p, nrm, 0.5, options={"torque_length": "50 mm"})
    assert g.attrs["torque_length"] == pytest.approx(0.05)
    assert g.attrs["margin"] == pytest.approx(disc_epsilon(3, 0.5, c=0.5 * 0.025 / 0.05), rel=1e-9)
    # the moments are about object.com: moving it moves the default L and ε
    text = yaml.safe_load(contacts_spec(p, nrm, 0.5))
    text["object"] = {"com": [0.01, 0]}
    g2 = analyze(load_spec("<t>", yaml.safe_dump(text)))["closure"]
    np.testing.assert_allclose(g2["contacts/center"].data, [0.01, 0])
    assert g2.attrs["torque_length"] == pytest.approx(np.max(np.linalg.norm(p - [0.01, 0], axis=-1)))
    assert g2.attrs["margin"] == pytest.approx(epsilon(p, nrm, 0.5, center=np.array([0.01, 0.0])), rel=1e-12)


def test_spatial_soft_contacts_and_the_linf_cap():
    p, nrm = disc_contacts(3, radius=0.02, dimension=3)
    g = analyze_contacts(p, nrm, 0.5, dimension="spatial", model="soft", gamma="2 mm",
                         options={"edges": 6, "linf_max_points": 10})
    assert g.attrs["dimension"] == "spatial" and g.attrs["cone_edges"] == 6
    assert g["wrenches/primitive"].data.shape == (3, 8, 6)  # 6 edges + 2 torsional wrenches
    assert g.attrs["mu_effective_factor"] == pytest.approx(math.cos(math.pi / 6))
    assert math.isnan(g.attrs["epsilon_linf"]) and "not computed" in g.attrs["epsilon_linf_note"]
    point = analyze_contacts(p, nrm, 0.5, dimension="spatial", options={"edges": 6})
    assert g.attrs["margin"] > point.attrs["margin"]


def test_the_verdict_record_has_margin_positive_exactly_when_stable():
    rng = np.random.default_rng(7)
    for _ in range(12):
        p = rng.uniform(-0.03, 0.03, size=(3, 2))
        n = -p + 0.01 * rng.normal(size=p.shape)
        g = analyze_contacts(p, n, float(rng.uniform(0, 1)))
        for key in ("verdict", "stable", "margin", "margin_name", "margin_units", "reason"):
            assert key in g.attrs
        assert g.attrs["stable"] == (g.attrs["margin"] > 0) == g.attrs["verdict"].startswith("stable")
        assert g.attrs["reason"].split(":")[0] == g.attrs["verdict"].split(":")[0]


def test_contact_dynamics_contacts_are_analysed_with_their_given_forces():
    g = _closure(SPECS / "contact_dynamics_example6_cube.yaml")
    assert g.attrs["source"] == "contact_dynamics" and g.attrs["dimension"] == "spatial"
    f = g["forces"]
    assert np.all(f["normal_force"].data > 0)  # both fingertips push
    assert g.attrs["stable"] is False  # two frictionless contacts never close a 6-D wrench space


def test_runs_by_default_with_the_stiffness_analyzers_on_a_planar_spec_without_analyses():
    data = yaml.safe_load((SPECS / "example1.yaml").read_text())
    del data["analyses"]
    root = analyze(load_spec("<t>", yaml.safe_dump(data)))
    assert {"sliding", "rolling", "closure"} <= set(root.children)


def _cli(args):
    out, err = io.StringIO(), io.StringIO()
    env = Environment(stdout=Console(file=out, width=100), stderr=Console(file=err, width=200))
    return run(args, env), out.getvalue(), err.getvalue()


def test_the_result_goes_to_hdf5_and_json_with_units(tmp_path):
    import h5py

    out = tmp_path / "c.h5"
    code, _, err = _cli(["analyze", str(SPECS / "closure_three_finger_frictional.yaml"), "-o", str(out)])
    assert code == 0, err
    with h5py.File(out) as h5:
        g = h5["closure"]
        assert g.attrs["stable"] and g.attrs["margin"] > 0
        assert g["forces/friction_margin"].attrs["units"] == "N"
        np.testing.assert_allclose(g["forces/ratio"][()], [0.5, 0.0, 0.5], atol=1e-12)


@pytest.mark.parametrize("path", sorted(SPECS.glob("*.yaml")), ids=lambda p: p.stem)
def test_closure_runs_on_every_example_spec_that_has_contacts(path):
    """Planar fingers, contact-dynamics contacts or a contacts section: closure analyzes them
    (as `--analyzer closure`), with the whole verdict record; the others have no contacts."""
    from graspcli import pipeline
    from graspcli.spec import load_spec

    spec = load_spec(str(path))
    has_contacts = bool({"planar", "contact_dynamics", "contacts"} & set(spec.sections))
    if not has_contacts:
        with pytest.raises(SpecError):
            pipeline.analyze(spec, ("closure",))
        return
    g = pipeline.analyze(spec, ("closure",))["closure"]
    assert {"verdict", "stable", "margin", "reason"} <= set(g.attrs)
    assert (g.attrs["margin"] > 0) == bool(g.attrs["stable"])
