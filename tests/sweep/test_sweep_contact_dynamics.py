"""The contact-dynamics sweep hook: stacked evaluation equal to the point-by-point fallback,
invalid and failed points marked, geometry falling back, and the bisected stability boundary
of the paper's Examples 5 and 6 at its analytic value (b = a, c = a; R = d/2)."""

from __future__ import annotations

import time

import numpy as np
import pytest
import yaml

from graspcli.analyzers import contact_dynamics as cd
from graspcli.spec import load_spec
from graspcli.spec.load import parse_yaml
from graspcli.sweep import Axis, evaluate, parse_range, parse_values, run_sweep
from conftest import SPECS

NAME = "contact-dynamics"
EXAMPLE5 = (SPECS / "contact_dynamics_example5_ellipsoid.yaml").read_text()
EXAMPLE6 = (SPECS / "contact_dynamics_example6_cube.yaml").read_text()
A_SEMI, D_SIDE = 0.03, 0.05  # Example 5's a, Example 6's cube side d


def general_grasp(dissipation: str = "coupled", **options) -> str:
    """Two contacts on an ellipsoid, not opposed, forces along the chord (in equilibrium for any
    centre of mass) with tangential parts in C_i, an off-centre centre of mass, a full inertia
    matrix, a principal-form and a matrix-form fingertip and per-contact rolling resistance."""
    axes = np.array([0.03, 0.04, 0.05])
    contacts = []
    points = []
    for u, v in ((0.3, 0.2), (2.9, -0.5)):
        x = axes * np.array([np.cos(u) * np.cos(v), np.sin(u) * np.cos(v), np.sin(v)])
        g = x / axes ** 2
        points.append((x, g / np.linalg.norm(g)))
    chord = points[1][0] - points[0][0]
    chord /= np.linalg.norm(chord)
    fingers = ({"principal": [-8.0, -6.0], "direction": 0.4}, {"matrix": [[-10.0, 1.0], [1.0, -8.0]]})
    for i, ((x, n), sign) in enumerate(zip(points, (6.0, -6.0))):
        t = np.cross(n, [0.3, -0.5, 0.8])
        t /= np.linalg.norm(t)
        C = np.column_stack([t, np.cross(n, t), n])
        contacts.append({"name": f"c{i + 1}", "position": x.tolist(), "normal": n.tolist(), "tangent": t.tolist(),
                         "object_curvature": {"ellipsoid": axes.tolist()}, "finger_curvature": fingers[i],
                         "force": (C.T @ (sign * chord)).tolist(), "rolling_resistance": (0.002, 0.0007)[i]})
    data = {"format_version": 1, "name": "general",
            "contact_dynamics": {"inertia": [[2.0e-4, 1.0e-5, -2.0e-5], [1.0e-5, 1.6e-4, 3.0e-6],
                                             [-2.0e-5, 3.0e-6, 1.2e-4]],
                                 "center_of_mass": [0.003, -0.002, 0.004], "contacts": contacts},
            "analyses": {NAME: {"dissipation": dissipation, **options}}}
    return yaml.safe_dump(data, sort_keys=False)


def with_options(text: str, **options) -> str:
    data = yaml.safe_load(text)
    data["analyses"] = {NAME: options}
    return yaml.safe_dump(data, sort_keys=False)


def with_tangential_force(text: str) -> str:
    data = yaml.safe_load(text)
    data["contact_dynamics"]["contacts"][0]["tangential_force"] = [0.0, 0.0]
    return yaml.safe_dump(data, sort_keys=False)


def axis(kind: str, assignment: str) -> Axis:
    """The axis of ``PATH=START:STOP:N`` ("range") or ``PATH=v1,v2`` ("values") over the concrete
    paths of the section (``[*]``: both contacts). Made here, not by sweep.make_axis, so that these
    tests pin down the hook alone; the CLI's path handling is tested at the end."""
    path, _, text = assignment.partition("=")
    full = path if path.startswith("contact_dynamics.") else f"contact_dynamics.{path}"
    targets = [full.replace("[*]", f"[{i}]") for i in (0, 1)] if "[*]" in full else [full]
    values = parse_range(text) if kind == "range" else parse_values(text)
    return Axis(path=path, targets=targets, values=values, units="")


def cylinder_on_sphere(text: str) -> str:
    """Example 6 with a spherical object face (R = 0.1 m) and cylindrical fingertips (R = 30 mm,
    axis along x by default) and the box inertia given by its principal moments instead."""
    data = yaml.safe_load(text)
    for contact in data["contact_dynamics"]["contacts"]:
        contact["object_curvature"] = {"sphere": 0.1}
        contact["finger_curvature"] = {"cylinder": "30 mm"}
    moment = 0.1 * (2 * 0.05 ** 2) / 12
    data["contact_dynamics"]["inertia"] = {"principal": [moment, moment, moment]}
    return yaml.safe_dump(data, sort_keys=False)


def grid(text: str, assignments: list[tuple[str, str]]):
    """(spec, doc, axes, points) of the full grid over ``assignments`` [(kind, PATH=...)]."""
    spec = load_spec("sweep.yaml", text=text)
    axes = [axis(kind, a) for kind, a in assignments]
    mesh = np.meshgrid(*[a.values for a in axes], indexing="ij")
    return spec, parse_yaml(text, "sweep.yaml"), axes, np.stack([m.ravel() for m in mesh], -1)


def both_ways(monkeypatch, text, assignments):
    """The figures with the hook and with it hidden (the per-point fallback), and the rates."""
    spec, doc, axes, points = grid(text, assignments)
    t0 = time.perf_counter()
    fast, vectorized = evaluate(spec, doc, NAME, axes, points)
    t1 = time.perf_counter()
    # the per-point path warns about an overflow before it raises NumericalError ("failed")
    with monkeypatch.context() as m, np.errstate(all="ignore"):
        m.delattr(cd, "sweep")
        slow, per_point = evaluate(spec, doc, NAME, axes, points)
    t2 = time.perf_counter()
    assert vectorized and not per_point
    return fast, slow, len(points) / (t1 - t0), len(points) / (t2 - t1)


def diagonal_inertia(text: str) -> str:
    """Example 6 with the box inertia written as its diagonal [I1, I2, I3]."""
    data = yaml.safe_load(text)
    moment = 0.1 * (2 * 0.05 ** 2) / 12
    data["contact_dynamics"]["inertia"] = [moment, moment, moment]
    return yaml.safe_dump(data, sort_keys=False)


def shape_once(text: str) -> str:
    """Example 5 with the ellipsoid given once (contact_dynamics.shape) instead of per contact and
    in the inertia."""
    data = yaml.safe_load(text)
    section = data["contact_dynamics"]
    section["shape"] = {"ellipsoid": section.pop("inertia")["ellipsoid"], "mass": 0.2}
    for contact in section["contacts"]:
        del contact["object_curvature"]
    return yaml.safe_dump(data, sort_keys=False, allow_unicode=True)


CASES = {
    "diagonal inertia": (diagonal_inertia(EXAMPLE6), [("range", "inertia[1]=-1e-5:1e-4:6")], {"stable", "invalid"}),
    "shape given once, pushes": (shape_once(EXAMPLE5), [("range", "contacts[*].normal_force=-1:8:4")],
                                 {"stable", "invalid"}),
    # Example 6: R across d/2 and through a concave fingertip (K_r not positive definite: invalid)
    "sphere radius": (EXAMPLE6, [("range", "contacts[*].finger_curvature.sphere=-0.02:0.05:36")],
                      {"stable", "unstable", "invalid"}),
    "both pushes x shared rolling resistance": (
        EXAMPLE6, [("range", "contacts[*].normal_force=-2:10:7"),
                   ("values", "contact_dynamics.rolling_resistance=-0.001,0,0.001,0.002,0.005")],
        {"stable", "borderline", "invalid"}),
    "one push, unbalanced allowed": (with_options(EXAMPLE6, allow_unbalanced=True),
                                     [("range", "contacts[0].normal_force=0.5:12:24")], {"stable"}),
    "one push, out of equilibrium by default": (
        EXAMPLE6, [("values", "contacts[0].normal_force=1,2,3,4,5,6,7,8,9,10,11,12,13,14,15,16,17,18,19,20")],
        {"stable", "invalid"}),
    # opposed contacts, centre of mass midway: a tangential force only unbalances the grasp
    "tangential force": (with_options(with_tangential_force(EXAMPLE6), allow_unbalanced=True),
                         [("range", "contacts[0].tangential_force[0]=-2:2:21")], {"stable"}),
    "overflowing push": (EXAMPLE6, [("values", "contacts[*].normal_force=1,4,1e300,1e308")], {"stable", "failed"}),
    "box inertia": (EXAMPLE6, [("range", "inertia.box[0]=-0.02:0.1:7"), ("values", "inertia.mass=0,0.05,0.1,1")],
                    {"stable", "invalid"}),
    "cylinder fingertip x principal inertia": (
        cylinder_on_sphere(EXAMPLE6), [("range", "contacts[*].finger_curvature.cylinder=-0.05:0.05:6"),
                                       ("values", "contacts[0].finger_curvature.axis=0,0.5,1.5708"),
                                       ("values", "inertia.principal[1]=-1e-5,4.2e-5")],
        {"stable", "unstable", "invalid"}),
    # Example 5: b and c across a (the curvature only; the inertia keeps its semi-axes)
    "ellipsoid b x c": (EXAMPLE5, [("range", "contacts[*].object_curvature.ellipsoid[1]=0.02:0.04:6"),
                                   ("range", "contacts[*].object_curvature.ellipsoid[2]=0.025:0.05:6")],
                        {"stable", "unstable", "borderline"}),
    "ellipsoid a off the surface": (EXAMPLE5, [("values", "contacts[*].object_curvature.ellipsoid[0]="
                                                          "0.02,0.025,0.03,0.035,0.04")], {"stable", "invalid"}),
    "solid inertia and mass": (EXAMPLE5, [("range", "inertia.ellipsoid[2]=-0.01:0.08:6"),
                                          ("range", "inertia.mass=-0.1:1:5")], {"stable", "invalid"}),
    # a general grasp: principal and matrix fingertips, force form, inertia matrix, centre of mass
    "principal fingertip": (general_grasp(), [("range", "contacts[0].finger_curvature.principal[0]=-20:80:6"),
                                              ("range", "contacts[0].finger_curvature.direction=0:3:5")],
                            {"stable", "unstable", "invalid"}),
    "matrix fingertip": (general_grasp(), [("range", "contacts[1].finger_curvature.matrix[0][0]=-30:100:6"),
                                           ("values", "contacts[1].finger_curvature.matrix[0][1]=-5,1,5,20")],
                         {"stable", "unstable", "invalid"}),
    "force and centre of mass, local dissipation": (
        general_grasp("local", allow_unbalanced=True),
        [("range", "contacts[0].force[2]=-8:2:6"), ("range", "center_of_mass[0]=-0.04:0.04:5")],
        {"stable", "invalid"}),
    "inertia matrix": (general_grasp(), [("range", "inertia[0][0]=-1e-4:4e-4:6"),
                                         ("values", "inertia[0][1]=0,1e-5,2e-5")], {"stable", "invalid"}),
    "per-contact rolling resistance": (general_grasp("local"),
                                       [("range", "contacts[1].rolling_resistance=-0.001:0.004:26")],
                                       {"stable", "invalid"}),
}


def assert_same_figures(fast, slow):
    # a point the builder rejects is "invalid", a NumericalError "failed": both say why
    np.testing.assert_array_equal(fast.verdict, slow.verdict)
    np.testing.assert_array_equal(fast.stable, slow.stable)
    np.testing.assert_array_equal(fast.messages != "", slow.messages != "")
    np.testing.assert_allclose(fast.margin, slow.margin, rtol=1e-10, atol=0)
    assert fast.eigenvalues.shape == slow.eigenvalues.shape
    scale = np.max(np.abs(np.nan_to_num(slow.eigenvalues)), axis=-1, keepdims=True)
    np.testing.assert_array_equal(np.isnan(fast.eigenvalues), np.isnan(slow.eigenvalues))
    diff = np.abs(np.nan_to_num(fast.eigenvalues) - np.nan_to_num(slow.eigenvalues))
    assert np.all(diff <= 1e-10 * scale)


@pytest.mark.parametrize("case", CASES)
def test_hook_gives_the_point_by_point_figures(monkeypatch, case):
    text, assignments, verdicts = CASES[case]
    fast, slow, fast_rate, slow_rate = both_ways(monkeypatch, text, assignments)
    assert_same_figures(fast, slow)
    assert set(fast.verdict) == verdicts  # the grid crosses what it is meant to cross
    assert np.all(fast.margin[fast.stable] > 0)
    assert (fast.margin_name, fast.margin_units, fast.eigen_units) == ("−max Re λ of the remaining spectrum",
                                                                      "1/s", "1/s")
    print(f"{case}: {len(fast.verdict)} points, {fast_rate:.0f} points/s stacked, {slow_rate:.0f} point by point")


def test_invalid_points_are_marked_not_raised():
    spec = load_spec("e6.yaml", text=EXAMPLE6)
    radii = np.array([-0.03, -0.01, 0.0, 0.01, 0.03])
    figs = cd.sweep(spec, {}, {f"contact_dynamics.contacts[{i}].finger_curvature.sphere": radii for i in (0, 1)})
    # a concave fingertip on a flat face, and R = 0, are rejected by the builder
    assert list(figs.verdict) == ["invalid", "invalid", "invalid", "unstable", "stable"]
    assert list(figs.stable) == [False, False, False, False, True]
    assert np.all(np.isnan(figs.margin[:3])) and np.all(np.isnan(figs.eigenvalues[:3]))
    assert np.all(np.isfinite(figs.margin[3:]))
    # the message names the field and the check, as the builder's SpecError does
    assert "finger_curvature" in figs.messages[0] and "positive definite" in figs.messages[0]
    assert figs.messages[2] == ("contact_dynamics.contacts[0].finger_curvature.sphere: the radius must be nonzero "
                                "(use 'flat' for a plane)")
    assert list(figs.messages[3:]) == ["", ""]


@pytest.mark.filterwarnings("error")
def test_numerical_breakdown_at_a_point_is_failed_not_raised():
    spec = load_spec("e6.yaml", text=EXAMPLE6)
    figs = cd.sweep(spec, {}, {f"contact_dynamics.contacts[{i}].normal_force": np.array([4.0, 1e308])
                               for i in (0, 1)})
    assert list(figs.verdict) == ["stable", "failed"]
    assert figs.messages[1] == "the dynamics matrix A has non-finite entries"
    assert np.isnan(figs.margin[1]) and not figs.stable[1]


@pytest.mark.parametrize("path", ["contacts[0].position[0]", "contacts[1].normal[1]", "contacts[0].tangent[2]"])
def test_geometry_fields_are_not_vectorized_and_fall_back(path):
    spec, doc, axes, points = grid(EXAMPLE6, [("range", f"{path}=-0.001:0.001:3")])
    assert cd.sweep(spec, {}, {t: points[:, 0] for t in axes[0].targets}) is None
    figs, vectorized = evaluate(spec, doc, NAME, axes, points)
    assert not vectorized and len(figs.verdict) == 3


def test_a_leaf_the_curvature_form_does_not_have_falls_back():
    # 'axis' goes with cylinder: on a sphere it is invalid per point, left to the fallback
    spec, doc, axes, points = grid(EXAMPLE6, [("values", "contacts[0].finger_curvature.axis=0,1")])
    figs, vectorized = evaluate(spec, doc, NAME, axes, points)
    assert not vectorized and all(v.startswith("invalid") for v in figs.verdict)


def boundary(text, assignments):
    spec, _, axes, _ = grid(text, assignments)
    root = run_sweep(spec, axes, (NAME,))
    g = root[f"sweep/{NAME}"]
    assert g.attrs["vectorized"]
    return g


def test_bisection_finds_example5_boundary_at_b_equal_a_and_c_equal_a():
    # stable iff 1/k = b²/a > r = a (and c²/a > a): the boundary is b = a (c = a), whatever the other
    g = boundary(EXAMPLE5, [("range", "contacts[*].object_curvature.ellipsoid[1]=0.02:0.045:5"),
                            ("range", "contacts[*].object_curvature.ellipsoid[2]=0.0225:0.06:4")])
    along_b, along_c = g["boundary/axis_0"].data, g["boundary/axis_1"].data
    # the 3 grid lines with c > a cross b = a; the 3 with b > a cross c = a (elsewhere all unstable)
    assert len(along_b) == 3 and len(along_c) == 3
    assert np.all(along_b[:, 1] > A_SEMI) and np.all(along_c[:, 0] > A_SEMI)
    # borderline within stability_rtol·max|λ| of 0 shifts the flip by ~1e-9 relative into b > a
    np.testing.assert_allclose(along_b[:, 0], A_SEMI, rtol=1e-8)
    np.testing.assert_allclose(along_c[:, 1], A_SEMI, rtol=1e-8)
    assert np.all(along_b[:, 0] >= A_SEMI) and np.all(along_c[:, 1] >= A_SEMI)


def test_bisection_finds_example6_boundary_at_R_equal_half_the_side(monkeypatch):
    assignments = [("range", "contacts[*].finger_curvature.sphere=0.01:0.05:5")]
    g = boundary(EXAMPLE6, assignments)
    found = g["boundary/axis_0"].data
    np.testing.assert_allclose(found[:, 0], D_SIDE / 2, rtol=1e-8)
    # the same boundary point by point
    monkeypatch.delattr(cd, "sweep")
    spec, _, axes, _ = grid(EXAMPLE6, assignments)
    slow = run_sweep(spec, axes, (NAME,))[f"sweep/{NAME}/boundary/axis_0"].data
    np.testing.assert_allclose(found, slow, rtol=1e-12)


def test_stacked_rate_against_point_by_point(monkeypatch):
    spec, doc, axes, points = grid(EXAMPLE5, [("range", "contacts[*].object_curvature.ellipsoid[1]=0.02:0.04:50"),
                                              ("range", "contacts[*].object_curvature.ellipsoid[2]=0.02:0.05:40")])
    t0 = time.perf_counter()
    fast, vectorized = evaluate(spec, doc, NAME, axes, points)
    t1 = time.perf_counter()
    with monkeypatch.context() as m:
        m.delattr(cd, "sweep")
        slow, _ = evaluate(spec, doc, NAME, axes, points[::40])
    t2 = time.perf_counter()
    assert vectorized and fast.verdict.shape == (2000,)
    every_40th = {k: getattr(fast, k)[::40] for k in ("verdict", "stable", "margin", "eigenvalues", "messages")}
    assert_same_figures(type(fast)(**every_40th), slow)
    print(f"2000 points stacked: {2000 / (t1 - t0):.0f} points/s; 50 points one by one: {50 / (t2 - t1):.0f} points/s")


def test_chunks_of_the_stacked_evaluation_join_into_the_whole_grid(monkeypatch):
    import graspcli.sweep as sw

    text, assignments, _ = CASES["principal fingertip"]
    spec, doc, axes, points = grid(text, assignments)
    whole, _ = evaluate(spec, doc, NAME, axes, points)
    monkeypatch.setattr(sw, "CHUNK", 7)  # 30 points: chunks of 7, 7, 7, 7, 2
    parts, vectorized = evaluate(spec, doc, NAME, axes, points)
    assert vectorized
    assert_same_figures(parts, whole)


def test_sweep_command_maps_example5_over_b_and_c_with_the_hook(tmp_path):
    import io

    import h5py
    from rich.console import Console

    from graspcli.cli import Environment, run

    env = Environment(stdout=Console(file=io.StringIO(), width=120, color_system=None),
                      stderr=Console(file=io.StringIO(), width=200, color_system=None))
    out = tmp_path / "map.h5"
    code = run(["sweep", str(SPECS / "contact_dynamics_example5_ellipsoid.yaml"),
                "--vary", "contacts[*].object_curvature.ellipsoid[1]=0.02:0.045:11",
                "--vary", "contacts[*].object_curvature.ellipsoid[2]=0.02:0.06:9", "-o", str(out)], env)
    assert code == 0, env.stderr.file.getvalue()
    with h5py.File(out) as f:
        g = f[f"sweep/{NAME}"]
        assert g.attrs["vectorized"]
        verdict = g["verdict"][()].astype(str)
        b, c = f["sweep/axes/0"][()], f["sweep/axes/1"][()]
        expected = np.where((b[:, None] > A_SEMI) & (c[None, :] > A_SEMI), "stable", "")
        np.testing.assert_array_equal(verdict == "stable", expected == "stable")
        assert g["eigenvalues"].shape == (11, 9, 8)
        np.testing.assert_allclose(g["boundary/axis_0"][()][:, 0], A_SEMI, rtol=1e-8)
        np.testing.assert_allclose(g["boundary/axis_1"][()][:, 1], A_SEMI, rtol=1e-8)
    assert "stable fraction: 36.4 %" in env.stdout.file.getvalue()


def test_a_swept_shape_falls_back_and_moves_curvature_and_inertia_together():
    text = shape_once(EXAMPLE5)
    spec, doc, axes, points = grid(text, [("values", "shape.ellipsoid[1]=0.035,0.045")])
    figs, vectorized = evaluate(spec, doc, NAME, axes, points)
    assert not vectorized
    for b, margin in zip((0.035, 0.045), figs.margin):
        data = yaml.safe_load(EXAMPLE5)
        section = data["contact_dynamics"]
        section["inertia"]["ellipsoid"][1] = b
        for contact in section["contacts"]:
            contact["object_curvature"]["ellipsoid"][1] = b
        one = cd.analyze(load_spec("e5.yaml", text=yaml.safe_dump(data, allow_unicode=True)), {})
        assert margin == pytest.approx(one.attrs["margin"], rel=1e-12)
