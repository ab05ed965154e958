"""The paper's Examples 5 (ellipsoid, flat fingertips) and 6 (cube, spherical fingertips) as the
spec files in specs/, swept across their stability boundaries: b vs a and c vs a (stable iff
b > a and c > a), R vs d/2 (stable iff R > d/2). The verdict flips exactly at the boundary and
is borderline on it; the closed form of Sec. 4.4 sits beside the numerical spectrum."""

from __future__ import annotations

import copy
import io
import json

import h5py
import numpy as np
import pytest
from rich.console import Console

from graspcli.cli import Environment, run as cli_run
from contact_dynamics_specs import EXAMPLE5, EXAMPLE6, load_example, run

A_SEMI = 0.03  # Example 5's a
D_SIDE = 0.05  # Example 6's d
OFFSETS = (-0.3, -1e-6, 0.0, 1e-6, 0.3)


def expected(s: float) -> str:
    return "unstable" if s < 0 else ("borderline" if s == 0 else "stable")


def ellipsoid(b: float, c: float) -> dict:
    data = load_example(EXAMPLE5)
    sec = data["contact_dynamics"]
    axes = [A_SEMI, b, c]
    sec["inertia"]["ellipsoid"] = axes
    for contact in sec["contacts"]:
        contact["object_curvature"]["ellipsoid"] = axes
    return data


def cube(R: float) -> dict:
    data = load_example(EXAMPLE6)
    for contact in data["contact_dynamics"]["contacts"]:
        contact["finger_curvature"]["sphere"] = R
    return data


def check_special(res):
    assert res.attrs["special_class"] and res.attrs["structural_zeros"] == 4
    pair = res["special_class/eigenvalues"].data
    assert pair.shape == (4, 2)
    assert np.max(np.abs(pair[:, 0] - pair[:, 1])) <= 1e-10 * np.max(np.abs(pair[:, 0]))
    assert res["special_class"].attrs["max_relative_difference"] <= 1e-10


def test_example5_as_given_is_stable_with_the_corrected_curvatures():
    res = run(load_example(EXAMPLE5))
    assert res.attrs["verdict"] == "stable" and res.attrs["stable"] is True
    a, b, c = 0.03, 0.04, 0.05
    for name in ("right", "left"):
        np.testing.assert_allclose(res[f"contacts/{name}/K_r"].data, np.diag([a / b ** 2, a / c ** 2]), rtol=1e-14)
    np.testing.assert_allclose(res["transform/R22"].data, np.diag([1.0, -1.0]), atol=1e-15)
    cond = res["special_class/conditions"].data
    np.testing.assert_allclose(cond[:, 0], [b ** 2 / a, c ** 2 / a], rtol=1e-14)
    np.testing.assert_allclose(cond[:, 1], [a, a], rtol=1e-14)
    check_special(res)
    assert res.attrs["closed_form_verdict"] == "stable"
    assert np.all(res["remaining_eigenvalues"].data.real < 0)


@pytest.mark.parametrize("s", OFFSETS)
def test_example5_flips_at_b_equals_a(s):
    res = run(ellipsoid(A_SEMI * (1 + s), 0.05))
    assert res.attrs["verdict"] == expected(s)
    assert res.attrs["closed_form_verdict"] == expected(s)
    assert res["special_class/conditions_hold"].data.tolist() == [s > 0, True]
    check_special(res)


@pytest.mark.parametrize("s", OFFSETS)
def test_example5_flips_at_c_equals_a(s):
    res = run(ellipsoid(0.04, A_SEMI * (1 + s)))
    assert res.attrs["verdict"] == expected(s)
    assert res["special_class/conditions_hold"].data.tolist() == [True, s > 0]
    check_special(res)


def test_example5_both_axes_shorter_than_a_is_unstable_in_two_modes():
    res = run(ellipsoid(0.025, 0.02))
    assert res.attrs["verdict"] == "unstable"
    assert np.sum(res["remaining_eigenvalues"].data.real > 0) == 2


@pytest.mark.parametrize("s", OFFSETS)
def test_example6_flips_at_R_equals_half_the_side(s):
    res = run(cube(D_SIDE / 2 * (1 + s)))
    assert res.attrs["verdict"] == expected(s)
    assert res.attrs["closed_form_verdict"] == expected(s)
    check_special(res)


def test_example6_as_given_is_stable():
    res = run(load_example(EXAMPLE6))
    assert res.attrs["verdict"] == "stable"
    np.testing.assert_allclose(res["contacts/right/K_r"].data, np.eye(2) / 0.03, rtol=1e-14)
    np.testing.assert_allclose(res["inertia/M"].data, np.eye(3) * 0.1 * 0.05 ** 2 / 6, rtol=1e-14)


def test_without_rolling_resistance_the_spectrum_is_marginal():
    data = load_example(EXAMPLE6)
    data["contact_dynamics"]["rolling_resistance"] = 0
    res = run(data)
    lam = res["remaining_eigenvalues"].data
    assert res.attrs["verdict"] == "borderline" and res.attrs["closed_form_verdict"] == "borderline"
    assert np.max(np.abs(lam.real)) <= 1e-12 * np.max(np.abs(lam)) and np.all(np.abs(lam.imag) > 0)


def test_the_tolerance_sets_the_width_of_the_borderline_band():
    """R = d/2 (1 ± 1e-9): the slow eigenvalue −(R − d/2)/κ_f is ~1e-10 of the spectrum's scale,
    inside the default band (borderline) and resolved with stability_rtol 1e-12."""
    for s, resolved in ((1e-9, "stable"), (-1e-9, "unstable")):
        data = cube(D_SIDE / 2 * (1 + s))
        assert run(data).attrs["verdict"] == "borderline"
        tight = run(data, stability_rtol=1e-12)
        assert tight.attrs["verdict"] == resolved and tight.attrs["stability_rtol"] == 1e-12
        assert tight.attrs["stability_tolerance"] == pytest.approx(1e-12 * np.max(np.abs(
            tight["remaining_eigenvalues"].data)), rel=1e-12)


def test_local_dissipation_keeps_the_verdict_and_shows_the_printed_lambda3():
    res = run(load_example(EXAMPLE5), dissipation="local")
    assert res.attrs["verdict"] == "stable" and res.attrs["structural_zeros"] == 2
    sc = res["special_class"]
    m = sc["m"].data
    printed = -m * sc.attrs["F_n"] * sc.attrs["rolling_resistance"]
    lam = res["remaining_eigenvalues"].data
    for value in printed:
        assert np.min(np.abs(lam - value)) <= 1e-10 * abs(value)
    pair = sc["eigenvalues"].data
    assert pair.shape == (6, 2) and np.max(np.abs(pair[:, 0] - pair[:, 1])) <= 1e-10 * np.max(np.abs(pair))


def call(*argv):
    env = Environment(stdout=Console(file=io.StringIO(), width=120, color_system=None),
                      stderr=Console(file=io.StringIO(), width=120, color_system=None))
    code = cli_run(list(argv), env)
    return code, env.stdout.file.getvalue(), env.stderr.file.getvalue()


@pytest.mark.parametrize("path", [EXAMPLE5, EXAMPLE6])
def test_example_specs_run_through_the_cli_and_store_complex_eigenvalues(tmp_path, path):
    out = tmp_path / "r.h5"
    code, stdout, stderr = call("analyze", str(path), "-o", str(out))
    assert code == 0, stderr
    assert "verdict: stable" in stdout and "1/k_x > r" in stdout and "closed form" in stdout
    with h5py.File(out) as f:
        g = f["contact-dynamics"]
        assert g.attrs["verdict"] == "stable"
        lam = g["remaining_eigenvalues"][()]
        assert np.iscomplexobj(lam) and lam.shape == (4,)
        assert g["A"].shape == (8, 8) and g["A"].attrs["units"][4][0] == "1/s²"
        for name in ("contacts/right/K_r", "contacts/left/torque/attractive", "contacts/left/torque/repulsive",
                     "transform/R0", "transform/p0", "eigenvalues", "equilibrium/torque_residual"):
            assert "units" in g[name].attrs, name
    code, stdout, _ = call("analyze", str(path), "--format", "json")
    tree = json.loads(stdout)["contact-dynamics"]
    first = tree["remaining_eigenvalues"]["data"][0]
    assert set(first) == {"re", "im"} and tree["remaining_eigenvalues"]["dtype"] == "complex128"
