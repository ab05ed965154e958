"""The ``/gravity-spring`` result as a user gets it: the example specs, the verdict at the COG,
the stable cone in the report, the equilibrium rule, and bad input through the CLI (exit 2)."""

from __future__ import annotations

import copy
import io
import json
import math

import h5py
import numpy as np
import pytest
import yaml
from rich.console import Console

from graspcli.cli import Environment, run
from graspcli.pipeline import analyze
from graspcli.results import Array, Group
from graspcli.spec import load_spec
from conftest import SPECS

CONE = SPECS / "gravity_spring_cone.yaml"
ALWAYS = SPECS / "gravity_spring_always_stable.yaml"


def call(*argv: str) -> tuple[int, str, str]:
    env = Environment(stdout=Console(file=io.StringIO(), width=140, color_system=None),
                      stderr=Console(file=io.StringIO(), width=140, color_system=None))
    code = run(list(argv), env)
    return code, env.stdout.file.getvalue(), env.stderr.file.getvalue()


def result_of(data: dict, name: str = "variant.yaml") -> Group:
    spec = load_spec(name, text=yaml.safe_dump(data, sort_keys=False, allow_unicode=True))
    return analyze(spec)["gravity-spring"]


@pytest.fixture(scope="module")
def cone() -> Group:
    return analyze(load_spec(str(CONE)))["gravity-spring"]


@pytest.fixture(scope="module")
def always() -> Group:
    return analyze(load_spec(str(ALWAYS)))["gravity-spring"]


@pytest.fixture
def cone_data() -> dict:
    return yaml.safe_load(CONE.read_text())


def test_cone_example_has_a_cone_shaped_stable_region_and_is_stable_at_its_cog(cone):
    a = cone.attrs
    assert a["verdict"] == "stable" and a["stable"] is True and a["hessian_verdict"] == "stable"
    assert a["region"] == "cone" and a["equilibrium"] is True and a["delta_z_solved"] is True
    e2 = float(cone["schur/roots"].data[0])
    assert -1 < e2 < 1
    assert a["beta_g_star"] == pytest.approx(math.acos(e2), rel=1e-14)
    assert f"β_g > {math.degrees(math.acos(e2)):.1f}° from the upward vertical" in a["stable_cone"]
    assert a["stable_set"] == f"cos β_g ∈ [−1, {e2:.6g})"
    np.testing.assert_allclose(cone["region/stable_cos_interval"].data, [-1, e2])


def test_sweep_boundary_falls_at_beta_star_and_both_tests_agree_at_every_point(cone):
    sw = cone["sweep"]
    beta, lam = sw["beta_g"].data, sw["min_eigenvalue"].data
    assert len(beta) == 181 and beta[0] == 0 and beta[-1] == pytest.approx(math.pi)
    star = cone.attrs["beta_g_star"]
    assert abs(sw.attrs["boundary_beta_g"] - star) < beta[1] - beta[0]
    np.testing.assert_array_equal(sw["stable_theorem1"].data, beta > star)
    np.testing.assert_array_equal(sw["stable_hessian"].data, lam > 0)
    assert sw.attrs["agree"] is True
    # each λ_min is the smallest eigenvalue of the Hessian rebuilt at that β_g
    H = cone["hessian/full"].data.copy()
    x0 = math.cos(cone["grasp/cog"].data[2])
    M = float(cone["parameters/M"].data)
    for j in (0, 60, 120, 180):
        Hj = H.copy()
        Hj[3, 3] += M * (x0 - math.cos(beta[j]))
        Hj[4, 4] += M * (x0 - math.cos(beta[j]))
        assert lam[j] == pytest.approx(np.linalg.eigvalsh(Hj)[0], rel=1e-12, abs=1e-12)
    # δ_z re-solved at each β_g, one row per sweep point
    assert sw["delta_z"].data.shape == (181, 3)
    np.testing.assert_allclose(sw["delta_z"].data[120], cone["grasp/displacement"].data[:, 2], rtol=1e-12)


def test_always_stable_example_is_stable_for_every_cog_position(always):
    a = always.attrs
    assert a["region"] == "always stable" and a["verdict"] == "stable" and a["beta_g_star"] == 0.0
    assert a["stable_cone"].startswith("always stable") and a["stable_set"] == "cos β_g ∈ [−1, 1]"
    assert always["schur/roots"].data[0] >= 1
    assert np.all(always["sweep/min_eigenvalue"].data > 0) and np.all(always["sweep/stable_theorem1"].data)
    assert math.isnan(always["sweep"].attrs["boundary_beta_g"])
    assert a["cog_beta_g_deg"] == 0.0  # its COG sits straight above C, and it is still stable
    assert "delta_z" not in always["sweep"].children  # no δ_z solving asked for


def test_result_blocks_eigen_results_and_parameters_are_consistent(cone):
    H = cone["hessian/full"].data
    np.testing.assert_array_equal(H[:3, :3], cone["hessian/K_pp"].data)
    np.testing.assert_array_equal(H[:3, 3:], cone["hessian/K_pphi"].data)
    np.testing.assert_array_equal(H[3:, 3:], cone["hessian/K_phiphi"].data)
    lam, V = cone["hessian/eigenvalues"].data, cone["hessian/eigenvectors"].data
    np.testing.assert_allclose(V @ np.diag(lam) @ V.T, H, atol=1e-12 * np.max(np.abs(H)))
    assert np.all(np.diff(lam) <= 0)
    M = float(cone["parameters/M"].data)
    spec = load_spec(str(CONE))
    g = spec.sections["gravity_spring"]
    assert M == pytest.approx(g.cog_r * g.mass * 9.8, rel=1e-15)
    np.testing.assert_allclose(cone["parameters/normalised"].data * M, cone["parameters/sums"].data, rtol=1e-14)
    at, bt, ct, dt = cone["schur/tilde"].data
    x = math.cos(g.cog_beta)
    np.testing.assert_allclose(cone["schur/minors"].data,
                               [at - x, (x - at) * (x - bt) - dt**2, ct * ((x - at) * (x - bt) - dt**2)], rtol=1e-14)
    S = cone["schur/complement"].data
    np.testing.assert_allclose(S, H[3:, 3:] - H[:3, 3:].T @ np.linalg.solve(H[:3, :3], H[:3, 3:]),
                               rtol=1e-12, atol=1e-12 * np.max(np.abs(S)))
    assert cone["decoupling"].attrs["holds"] is False and "e_y" in cone["decoupling"].children


def test_every_array_has_units(cone, always):
    for group in (cone, always):
        for path, node in group.walk():
            if isinstance(node, Array):
                assert (node.units if isinstance(node.units, str) else node.units.size), path


def test_symmetric_example_is_decoupled_and_its_roots_equal_the_plain_ones(always):
    assert always["decoupling"].attrs["holds"] is True and always.attrs["decoupled"] is True
    np.testing.assert_allclose(always["decoupling/roots"].data, always["schur/roots"].data, rtol=1e-12)
    assert "e_y" not in always["decoupling"].children  # g = h = 0: e_y is undefined


def test_cog_inside_the_unstable_cone_is_unstable(cone_data, cone):
    data = copy.deepcopy(cone_data)
    star = math.degrees(cone.attrs["beta_g_star"])
    data["gravity_spring"]["cog"]["beta"] = f"{star - 5} deg"
    res = result_of(data)
    assert res.attrs["verdict"] == "unstable" and res.attrs["hessian_verdict"] == "unstable"
    assert res.attrs["stable"] is False
    assert res["hessian/eigenvalues"].data[-1] < 0
    assert res.attrs["beta_g_star"] == pytest.approx(cone.attrs["beta_g_star"], rel=1e-12)  # the region is the grasp's


def test_cog_exactly_on_the_cone_is_marginal(cone_data, cone):
    data = copy.deepcopy(cone_data)
    data["gravity_spring"]["cog"]["beta"] = repr(float(cone.attrs["beta_g_star"]))
    res = result_of(data)
    assert res.attrs["verdict"] == "marginal" and res.attrs["stable"] is False
    assert res.attrs["hessian_verdict"] == "not guaranteed"


def test_never_stable_when_the_radial_preload_beats_the_tangential_stiffness(cone_data):
    data = copy.deepcopy(cone_data)
    for f in data["gravity_spring"]["fingers"]:
        f["force"] = [f"200*({f['force'][0]})", 0]  # a squeeze 200× stronger: k_x δ_x > k_y r
    res = result_of(data)
    assert res["schur/tilde"].data[2] <= 0
    assert res.attrs["region"] == "never" and res.attrs["verdict"] == "unstable"
    assert res.attrs["stable_set"] == "empty" and math.isnan(res.attrs["beta_g_star"])
    assert not np.any(res["sweep/stable_hessian"].data)
    assert res.attrs["stable_set_empty"] is True and res["region"].attrs["stable_set_empty"] is True


def test_stable_set_empty_is_a_plain_false_where_some_cog_direction_is_stable(cone, always):
    for res in (cone, always):
        assert res.attrs["stable_set_empty"] is False and res["region"].attrs["stable_set_empty"] is False


def test_coarse_table_marks_its_stable_column_bool_and_the_report_prints_true_false():
    code, stdout, _ = call("analyze", str(CONE))
    assert code == 0
    rows = [line.split() for line in stdout.splitlines() if line.strip().startswith(("0°", "20°", "180°"))]
    assert [r[-1] for r in rows] == ["false", "false", "true"]  # Theorem 1 at β_g = 0°, 20°, 180°
    res = analyze(load_spec(str(CONE)))["gravity-spring"]
    assert res["sweep/coarse"].units[0].tolist() == ["rad", "1", "mixed", "bool"]
    assert set(np.unique(res["sweep/coarse"].data[:, 3])) <= {0.0, 1.0}


def test_given_state_far_from_equilibrium_is_exit_2_unless_delta_z_is_solved(tmp_path, cone_data):
    data = copy.deepcopy(cone_data)
    data["gravity_spring"]["solve_delta_z"] = False
    for f in data["gravity_spring"]["fingers"]:
        f["force"] = [f["force"][0], 0, 4.0]
    spec = tmp_path / "unbalanced.yaml"
    spec.write_text(yaml.safe_dump(data, sort_keys=False))
    code, _, stderr = call("analyze", str(spec))
    assert code == 2 and "gravity_spring.fingers" in stderr and "not in equilibrium" in stderr
    assert "solve_delta_z" in stderr and "Traceback" not in stderr
    data["gravity_spring"]["solve_delta_z"] = True
    spec.write_text(yaml.safe_dump(data, sort_keys=False))
    code, stdout, stderr = call("analyze", str(spec))
    assert code == 0, stderr
    assert "stable" in stdout


def test_in_plane_imbalance_cannot_be_fixed_by_delta_z(tmp_path, cone_data):
    data = copy.deepcopy(cone_data)
    data["gravity_spring"]["fingers"][0]["force"] = [-5, 0]
    spec = tmp_path / "in_plane.yaml"
    spec.write_text(yaml.safe_dump(data, sort_keys=False))
    code, _, stderr = call("analyze", str(spec))
    assert code == 2 and "δ_z cannot balance F_x, F_y, M_z" in stderr


def test_allow_unbalanced_reports_the_residual_and_no_stable_verdict(cone_data):
    data = copy.deepcopy(cone_data)
    data["gravity_spring"]["fingers"][0]["force"] = [-5, 0]
    data["analyses"]["gravity-spring"]["allow_unbalanced"] = True
    res = result_of(data)
    assert res.attrs["equilibrium"] is False and res.attrs["stable"] is False
    assert res.attrs["verdict"] == "not an equilibrium"
    F = res["equilibrium/residual"].data
    assert F[0] == pytest.approx(5 * (math.sqrt(2) - 1), rel=1e-12)  # the missing part of finger 1's squeeze


def test_short_report_shows_the_stable_cone_plainly():
    code, stdout, _ = call("analyze", str(CONE))
    assert code == 0
    assert "verdict: stable" in stdout and "stable_cone" in stdout
    assert "from the upward vertical" in stdout and "cone about +z" in stdout
    assert "every 20°" in stdout  # the coarse sweep table
    code, stdout, _ = call("analyze", str(ALWAYS))
    assert code == 0 and "always stable" in stdout


def test_hdf5_and_json_carry_the_group(tmp_path):
    out = tmp_path / "gs.h5"
    code, _, stderr = call("analyze", str(CONE), "-o", str(out))
    assert code == 0, stderr
    with h5py.File(out) as f:
        assert f["gravity-spring"].attrs["region"] == "cone"
        assert f["gravity-spring/hessian/full"].shape == (6, 6)
        assert f["gravity-spring/sweep/min_eigenvalue"].shape == (181,)
        assert "units" in f["gravity-spring/schur/tilde"].attrs
    code, stdout, _ = call("analyze", str(ALWAYS), "--format", "json", "--analyzer", "gravity-spring")
    tree = json.loads(stdout)
    assert code == 0 and tree["gravity-spring"]["attrs"]["region"] == "always stable"


def base_text() -> str:
    return CONE.read_text()


BAD = {
    "n < 3": ("    - name: f3\n      stiffness: [600, 300, 1000]\n      contact: {r: 0.06, alpha: 225 deg}\n"
              "      force: [-5, 0]\n      force_frame: spring\n", "", "gravity_spring.fingers", "at least 3"),
    "collinear": ("alpha: 225 deg", "alpha: 315 deg", "gravity_spring.fingers", "collinear"),
    "non-positive stiffness": ("stiffness: [600, 300, 1000]", "stiffness: [600, 0, 1000]",
                               "gravity_spring.fingers[1].stiffness[1]", "must be > 0"),
    "r_g <= 0": ("cog: {r: 0.1,", "cog: {r: -0.1,", "gravity_spring.cog.r", "must be > 0"),
    "COG both ways": ("beta: 120 deg}", "beta: 120 deg, point: [0, 0, -0.1]}", "gravity_spring.cog", "not both"),
    "forces and displacements": ("      force_frame: spring\n    - name: f2",
                                 "      force_frame: spring\n      displacement: [0.001, 0]\n    - name: f2",
                                 "gravity_spring.fingers[0]", "not both"),
}


@pytest.mark.parametrize("kind", list(BAD))
def test_bad_input_through_the_cli_exits_2_with_the_field_path(tmp_path, kind):
    old, new, field, fragment = BAD[kind]
    text = base_text()
    assert old in text
    if kind == "collinear":  # every contact on the 135° line through C
        text = text.replace(old, new).replace("contact: {r: 0.04, alpha: 0 deg}", "contact: {r: 0.04, alpha: 135 deg}")
    else:
        text = text.replace(old, new, 1)
    spec = tmp_path / "bad.yaml"
    spec.write_text(text)
    out = tmp_path / "out.h5"
    code, stdout, stderr = call("analyze", str(spec), "-o", str(out))
    assert code == 2, stderr
    assert stderr.startswith(f"error: {spec}") and field in stderr and fragment in stderr, stderr
    assert "Traceback" not in stderr and len(stderr.strip().splitlines()) <= 2
    assert not out.exists()
