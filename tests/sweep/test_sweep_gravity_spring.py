"""The gravity-spring sweep hook: stacked evaluation equal to the point-by-point path of
graspcli.sweep at every point (verdicts exactly, figures to 1e-10 of each point's eigenvalue
scale), invalid and failed points recorded not raised, unsupported fields left to the
point-by-point path."""

import io
import math
import time

import h5py
import numpy as np
import pytest
import yaml
from rich.console import Console

from graspcli import sweep as sw
from graspcli.analyzers import gravity_spring as gs
from graspcli.cli import Environment, run
from graspcli.pipeline import analyze
from graspcli.spec import load_spec
from graspcli.spec.build import spec_from_document
from graspcli.spec.expr import parse_quantity
from graspcli.spec.load import parse_yaml
from graspcli.spec.stack import build_stack
from conftest import SPECS

NAME = "gravity-spring"
RTOL = 1e-10


def _spec(name: str, text: str | None = None):
    path = SPECS / f"{name}.yaml"
    return load_spec(str(path), text=text if text is not None else path.read_text())


CONE = "gravity_spring_cone"  # forces in the spring frame, 2 items, solve_delta_z
ALWAYS = "gravity_spring_always_stable"  # displacements, contacts and COG as points
UNBALANCED_OK = "\nanalyses:\n  gravity-spring:\n    allow_unbalanced: true\n"


def _allowing_unbalanced(name: str):
    """The example with allow_unbalanced: a state off equilibrium is analyzed ("not an equilibrium")."""
    path = SPECS / f"{name}.yaml"
    text = path.read_text()
    text = (text.replace("sweep_points: 181", "sweep_points: 181\n    allow_unbalanced: true") if "analyses:" in text
            else text + UNBALANCED_OK)
    return load_spec(str(path), text=text)


def _axes(spec, fields: dict) -> list:
    """Axes with exact values (no text round trip): {path: values}."""
    data = yaml.safe_load(spec.text)
    return [sw.Axis(path=p, targets=sw.resolve(data, p), values=np.asarray(v, float), units="")
            for p, v in fields.items()]


def _grid(axes) -> np.ndarray:
    mesh = np.meshgrid(*[a.values for a in axes], indexing="ij")
    return np.stack([m.ravel() for m in mesh], axis=-1)


def _both(spec, fields: dict, monkeypatch):
    """(hook figures, point-by-point figures, seconds of each) over the grid of ``fields``."""
    axes = _axes(spec, fields)
    points = _grid(axes)
    doc = parse_yaml(spec.text, spec.source)
    t0 = time.perf_counter()
    hooked, vectorized = sw.evaluate(spec, doc, NAME, axes, points)
    t1 = time.perf_counter()
    assert vectorized
    with monkeypatch.context() as m:
        m.delattr(gs, "sweep")
        single, vectorized = sw.evaluate(spec, doc, NAME, axes, points)
    t2 = time.perf_counter()
    assert not vectorized
    return hooked, single, (t1 - t0, t2 - t1)


def _assert_same(hooked, single):
    np.testing.assert_array_equal(hooked.verdict, single.verdict)
    np.testing.assert_array_equal(hooked.stable, single.stable)
    # a reason exactly where the point-by-point path has one, in its words (the equilibrium
    # message too: with the point's residual, tolerances and hint)
    np.testing.assert_array_equal(hooked.messages != "", single.messages != "")
    np.testing.assert_array_equal(hooked.messages, single.messages)
    np.testing.assert_array_equal(np.isnan(hooked.margin), np.isnan(single.margin))
    if single.eigenvalues is None:  # no point analyzed: the hook still gives its (P, 6) array, all nan
        assert hooked.eigenvalues.shape == (len(single.verdict), 6)
        assert np.all(np.isnan(hooked.eigenvalues))
        return
    lam, ref = hooked.eigenvalues, single.eigenvalues
    assert lam.shape == ref.shape == (len(single.verdict), 6)
    np.testing.assert_array_equal(np.isnan(lam), np.isnan(ref))
    # relative to each point's eigenvalue scale: the margin may be ~0 (marginal points)
    scale = np.nanmax(np.abs(ref), axis=-1, initial=0.0)
    ok = np.isfinite(single.margin)
    assert np.all(np.abs(hooked.margin - single.margin)[ok] <= RTOL * scale[ok])
    assert np.all(np.abs(lam - ref)[ok] <= RTOL * scale[ok, None])
    # the margin is the smallest eigenvalue where stable and clipped to ≤ 0 elsewhere, as the
    # analyzer's margin attr (> 0 exactly where stable)
    lam_min = np.min(lam[ok], axis=-1)
    np.testing.assert_array_equal(hooked.margin[ok], np.where(hooked.stable[ok], lam_min, np.minimum(lam_min, 0)))


def _counts(figs) -> dict:
    kinds = list(figs.verdict)
    return {k: kinds.count(k) for k in set(kinds)}


def test_cog_beta_sweep_with_delta_z_solved_equals_point_by_point_including_marginal_and_range_edges(monkeypatch):
    spec = _spec(CONE)
    star = analyze(spec)[NAME].attrs["beta_g_star"]
    beta = np.concatenate([np.linspace(-0.2, math.pi + 0.2, 31),
                           [star, star * (1 - 1e-9), star * (1 + 1e-7), star * (1 - 1e-7),
                            0.0, -5e-13, -2e-12, math.pi, math.pi + 5e-13, math.pi + 2e-12]])
    hooked, single, _ = _both(spec, {"gravity_spring.cog.beta": beta}, monkeypatch)
    _assert_same(hooked, single)
    v = dict(zip(beta, hooked.verdict))
    why = dict(zip(beta, hooked.messages))
    assert v[star] == v[star * (1 - 1e-9)] == "marginal"
    assert v[star * (1 + 1e-7)] == "stable" and v[star * (1 - 1e-7)] == "unstable"
    # the builder's slack on 0 ≤ β_g ≤ π: 1e-12
    assert v[math.pi + 5e-13] == "stable" and v[-5e-13] == "unstable"
    assert v[math.pi + 2e-12] == v[-2e-12] == "invalid"
    assert why[-2e-12] == ("gravity_spring.cog.beta: β_g is the polar angle from the upward vertical: expected "
                           "0 ≤ β_g ≤ π, got -2e-12 rad")  # the builder's words
    assert set(_counts(hooked)) == {"stable", "unstable", "marginal", "invalid"}


def test_stiffness_by_cog_radius_grid_equals_point_by_point_with_non_positive_values_invalid(monkeypatch):
    spec = _spec(CONE)
    fields = {"gravity_spring.fingers[*].stiffness[2]": [-500.0, 0.0, 200.0, 900.0, 3000.0],
              "gravity_spring.cog.r": [-0.05, 0.0, 0.02, 0.1, 0.3, 1.0]}
    hooked, single, _ = _both(spec, fields, monkeypatch)
    _assert_same(hooked, single)
    grid, why = hooked.verdict.reshape(5, 6), hooked.messages.reshape(5, 6)
    assert np.all(grid[:2] == "invalid") and np.all(grid[:, :2] == "invalid")
    assert why[0, 3] == "gravity_spring.fingers[0].stiffness[2]: must be > 0, got -500" and why[3, 1] == "gravity_spring.cog.r: must be > 0, got 0"
    assert set(grid[2:, 2:].ravel()) <= {"stable", "unstable"} and np.any(hooked.stable)


def test_in_plane_stiffness_and_tangential_stiffness_of_single_fingers_equal_point_by_point(monkeypatch):
    spec = _spec(CONE)
    fields = {"gravity_spring.fingers[0].stiffness[0]": np.geomspace(50, 5000, 7),
              "gravity_spring.fingers[2].stiffness[1]": [-1.0, 30.0, 300.0, 3000.0, 3e5],
              "gravity_spring.cog.beta": [0.5, 1.2, 2.5]}
    hooked, single, _ = _both(spec, fields, monkeypatch)
    _assert_same(hooked, single)
    assert _counts(hooked)["invalid"] == 7 * 3


def test_mass_by_cog_azimuth_grid_equals_point_by_point(monkeypatch):
    spec = _spec(CONE)
    fields = {"object.mass": [-1.0, 0.0, 0.5, 4.0, 40.0], "gravity_spring.cog.alpha": np.linspace(0, 2 * math.pi, 8)}
    hooked, single, _ = _both(spec, fields, monkeypatch)
    _assert_same(hooked, single)
    assert np.all(hooked.verdict.reshape(5, 8)[:2] == "invalid")  # the schema (m < 0), the builder (m = 0)
    assert np.all(hooked.stable.reshape(5, 8)[2:])


def test_an_in_plane_force_off_balance_is_invalid_unless_allowed(monkeypatch):
    spec = _spec(CONE)
    given = parse_quantity("-sqrt(2)*5")  # the spec's f_x of finger 1, as the builder reads it
    fields = {"gravity_spring.fingers[0].force[0]": [given * 1.5, given * (1 + 1e-3), given, given * 0.5]}
    hooked, single, _ = _both(spec, fields, monkeypatch)
    _assert_same(hooked, single)
    assert list(hooked.verdict) == ["invalid"] * 2 + ["stable", "invalid"]
    assert hooked.messages[0].startswith("gravity_spring.fingers: the grasp is not in equilibrium (eqs. 5–6)")
    assert hooked.messages[0] == single.messages[0] and "Σf + mg = (" in hooked.messages[0]
    assert hooked.messages[0] != hooked.messages[1]  # each point's own residual
    assert np.isnan(hooked.margin[[0, 1, 3]]).all()
    # with allow_unbalanced the same points are analyzed: "not an equilibrium", with eigenvalues
    hooked, single, _ = _both(_allowing_unbalanced(CONE), fields, monkeypatch)
    _assert_same(hooked, single)
    assert list(hooked.verdict) == ["not an equilibrium"] * 2 + ["stable", "not an equilibrium"]
    assert np.all(np.isfinite(hooked.margin)) and np.all(hooked.messages == "")


def test_contact_angle_and_radius_sweeps_equal_point_by_point(monkeypatch):
    spec = _spec(CONE)
    # a spring-frame force keeps its direction relative to α_i: moving a contact unbalances the plane
    fields = {"gravity_spring.fingers[2].contact.r": [-0.02, 0.0, 0.03, 0.06, 0.2],
              "gravity_spring.fingers[1].contact.alpha": [math.radians(a) for a in (100, 135, 170)]}
    hooked, single, _ = _both(spec, fields, monkeypatch)
    _assert_same(hooked, single)
    grid = hooked.verdict.reshape(5, 3)
    assert np.all(grid[:2] == "invalid") and np.all(grid[2:, ::2] == "invalid") and np.all(grid[2:, 1] == "stable")
    hooked, single, _ = _both(_allowing_unbalanced(CONE), fields, monkeypatch)
    _assert_same(hooked, single)
    assert np.all(hooked.verdict.reshape(5, 3)[2:, ::2] == "not an equilibrium")


def test_point_form_cog_and_contacts_equal_point_by_point_with_origin_invalid(monkeypatch):
    spec = _spec(ALWAYS)
    hooked, single, _ = _both(spec, {"gravity_spring.cog.point[2]": np.linspace(-0.1, 0.1, 21),
                                     "gravity_spring.fingers[0].stiffness[1]": [100.0, 1000.0]}, monkeypatch)
    _assert_same(hooked, single)
    assert np.all(hooked.verdict[20:22] == "invalid")  # the COG at C
    assert hooked.messages[20] == "gravity_spring.cog.point: the centre of gravity must not be at C (r_g > 0)"
    assert {"stable", "unstable"} <= set(hooked.verdict)
    for spec, off in ((spec, "invalid"), (_allowing_unbalanced(ALWAYS), "not an equilibrium")):
        hooked, single, _ = _both(spec, {"gravity_spring.cog.point[0]": np.linspace(-0.1, 0.1, 21)}, monkeypatch)
        _assert_same(hooked, single)
        assert list(hooked.verdict).count(off) == 20 and hooked.verdict[10] == "stable"
        fields = {"gravity_spring.fingers[0].contact.point[0]": np.linspace(-0.1, 0.1, 11),
                  "gravity_spring.fingers[0].contact.point[1]": [-0.05, 0.0, 0.05]}
        hooked, single, _ = _both(spec, fields, monkeypatch)
        _assert_same(hooked, single)
        assert hooked.verdict[5 * 3 + 1] == "invalid" and hooked.messages[5 * 3 + 1].endswith("(r_i > 0)")


def test_collinear_contacts_are_invalid(monkeypatch):
    text = (SPECS / f"{ALWAYS}.yaml").read_text().replace("contact: {point: [0, 0.05]}", "contact: {point: [0.02, 0.05]}")
    text = text.replace("contact: {r: 0.05, alpha: 270 deg}", "contact: {point: [-0.02, -0.05]}") + UNBALANCED_OK
    spec = _spec(ALWAYS, text=text)
    # moving north and south onto the x-axis puts all four contacts on one line; a spread of
    # 1e-12 m over 0.1 m is below the builder's 1e-9 relative, 1e-8 m is not
    fields = {"gravity_spring.fingers[1].contact.point[1]": [0.0, 1e-12, 1e-8, 0.05],
              "gravity_spring.fingers[3].contact.point[1]": [0.0, -0.05]}
    hooked, single, _ = _both(spec, fields, monkeypatch)
    _assert_same(hooked, single)
    grid = hooked.verdict.reshape(4, 2)
    assert np.all(grid[:2, 0] == "invalid") and "invalid" not in set(grid[2:].ravel()) | set(grid[:, 1])
    assert hooked.messages[0] == ("gravity_spring.fingers: the contacts are collinear: the vertical forces cannot "
                                  "balance a moment about their line (expected n ≥ 3 contacts not on one line)")


def test_displacement_sweep_equals_point_by_point(monkeypatch):
    spec = _allowing_unbalanced(ALWAYS)
    given = parse_quantity("-3*9.81/2000")  # δ_z of every finger in the spec
    hooked, single, _ = _both(spec, {"gravity_spring.fingers[*].displacement[0]": np.linspace(-0.01, 0.05, 16),
                                     "gravity_spring.fingers[1].displacement[2]": [-0.03, given, 0.0]},
                              monkeypatch)
    _assert_same(hooked, single)
    grid = hooked.verdict.reshape(16, 3)
    assert np.all(grid[:, ::2] == "not an equilibrium")
    # the radial squeeze k_x δ_x takes from the tilt stiffness: stable up to δ_x ≈ 0.021 m here
    assert grid[0, 1] == "stable" and grid[-1, 1] == "unstable"


def test_solved_delta_z_at_each_point_is_the_analyzers_and_balances_the_grasp():
    spec = _spec(CONE)
    rng = np.random.default_rng(7)
    n = 12
    overrides = {"gravity_spring.cog.beta": rng.uniform(0, math.pi, n),
                 "gravity_spring.cog.alpha": rng.uniform(-math.pi, math.pi, n),
                 "gravity_spring.cog.r": rng.uniform(0.01, 0.3, n),
                 "gravity_spring.fingers[1].stiffness[2]": rng.uniform(100, 5000, n),
                 "gravity_spring.fingers[0].force[1]": rng.uniform(-1e-9, 1e-9, n),
                 "object.mass": rng.uniform(0.1, 20, n)}
    doc = parse_yaml(spec.text, spec.source)
    stack = build_stack(spec, overrides)
    sg = gs.stacked_grasp([stack.spec.sections[gs.SECTION]], stack.size, stack.rejections.text())
    assert np.all(sg.valid)
    delta = gs.swept_delta(sg, True)
    # independent of the kernel: the vertical forces balance the weight and its tilting moments
    f_z = -sg.k[..., 2] * delta[..., 2]
    p_c = gs.contact_points(sg.r, sg.alpha)
    p_g = gs.cog_point(sg.cog_r, sg.cog_alpha, sg.cog_beta)
    mg = sg.mass * sg.g
    np.testing.assert_allclose(f_z.sum(-1), mg, rtol=1e-12)
    np.testing.assert_allclose((f_z * p_c[..., 0]).sum(-1), mg * p_g[:, 0], rtol=1e-10, atol=1e-12 * mg.max())
    np.testing.assert_allclose((f_z * p_c[..., 1]).sum(-1), mg * p_g[:, 1], rtol=1e-10, atol=1e-12 * mg.max())
    for i in range(n):
        point = {p: float(v[i]) for p, v in overrides.items()}
        single = analyze(spec_from_document(sw._variant(doc, point), spec.source, spec.text))[NAME]
        assert single.attrs["delta_z_solved"] and single.attrs["equilibrium"]
        np.testing.assert_allclose(delta[i], single["grasp/displacement"].data, rtol=1e-12, atol=1e-18)


def test_delta_z_is_re_solved_at_every_cog_so_a_moving_cog_stays_balanced(monkeypatch):
    base = _spec(ALWAYS)
    solved = _spec(ALWAYS, text=base.text.replace("gravity_spring:\n", "gravity_spring:\n  solve_delta_z: true\n"))
    fields = {"gravity_spring.cog.point[0]": np.linspace(-0.04, 0.04, 9),
              "gravity_spring.cog.point[1]": [-0.02, 0.0, 0.03]}
    for spec in (base, solved):
        hooked, single, _ = _both(spec, fields, monkeypatch)
        _assert_same(hooked, single)
        # without solving, only the COG over C is in equilibrium; solving balances every position
        assert list(hooked.verdict).count("invalid") == (26 if spec is base else 0)
    assert np.all(hooked.stable)


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # the overflow is the point
def test_a_numerical_breakdown_is_a_failed_point_not_a_crash(monkeypatch):
    spec = _allowing_unbalanced(ALWAYS)
    hooked, single, _ = _both(spec, {"gravity_spring.fingers[0].stiffness[2]": [500.0, 1e300]}, monkeypatch)
    _assert_same(hooked, single)
    assert list(hooked.verdict) == ["stable", "failed"]
    assert hooked.messages[1] == "gravity-spring: the Hessian or the Schur complement is not finite"
    assert not hooked.stable[1] and np.isnan(hooked.margin[1]) and np.all(np.isnan(hooked.eigenvalues[1]))


def test_invalid_points_are_marked_by_the_hook_itself_not_raised():
    spec = _spec(CONE)
    figs = gs.sweep(spec, dict(spec.analyses[NAME]), {"gravity_spring.fingers[1].stiffness[0]":
                                                      np.array([-5.0, 0.0, 600.0, np.inf])})
    assert list(figs.verdict) == ["invalid", "invalid", "stable", "invalid"]
    # in the builder's words, as analyze says them for a spec with that value
    assert list(figs.messages) == ["gravity_spring.fingers[1].stiffness[0]: must be > 0, got -5",
                                   "gravity_spring.fingers[1].stiffness[0]: must be > 0, got 0", "",
                                   "gravity_spring.fingers[1].stiffness[0]: expected a finite number, got inf"]
    assert list(figs.stable) == [False, False, True, False]
    assert np.isnan(figs.margin[[0, 1, 3]]).all() and figs.margin[2] > 0
    assert np.isnan(figs.eigenvalues[[0, 1, 3]]).all() and np.isfinite(figs.eigenvalues[2]).all()
    single = analyze(spec)[NAME]
    assert (figs.margin_name, figs.margin_units) == (single.attrs["margin_name"], single.attrs["margin_units"])
    assert figs.eigen_units == single["hessian/eigenvalues"].units


@pytest.mark.parametrize("spec_name, path", [
    (CONE, "analyses.gravity-spring.sweep_points"),  # an option: not read as a number by the builder
    (ALWAYS, "gravity_spring.cog.r"),  # the COG is given as a point
    (ALWAYS, "gravity_spring.fingers[0].contact.r"),  # the contact is given as a point
    (CONE, "gravity_spring.fingers[0].contact.point[0]"),  # the contact is given as (r, alpha)
    (CONE, "gravity_spring.fingers[0].force[2]"),  # a 2-item force
    (CONE, "gravity_spring.fingers[0].displacement[0]"),  # the state is a force
    (CONE, "planar.fingers[0].contact.kappa_object"),  # another section
])
def test_unsupported_fields_return_none(spec_name, path):
    spec = _spec(spec_name)
    assert gs.sweep(spec, dict(spec.analyses.get(NAME, {})), {path: np.array([1.0, 2.0])}) is None


def test_swept_gravity_is_built_by_the_section_once_and_matches_point_by_point(monkeypatch):
    spec = _allowing_unbalanced(ALWAYS)
    hooked, single, _ = _both(spec, {"gravity[2]": [-9.81, -1.0, 0.0], "gravity[0]": [0.0, 1.0]}, monkeypatch)
    _assert_same(hooked, single)
    assert list(hooked.verdict) == ["stable", "invalid", "not an equilibrium", "invalid", "invalid", "invalid"]
    assert hooked.messages[1].startswith("gravity: expected [0, 0, -g] with g > 0") and "got [1.0, 0.0, -9.81]" in \
        hooked.messages[1]


def test_a_swept_option_falls_back_to_point_by_point():
    path = SPECS / f"{CONE}.yaml"
    spec = load_spec(str(path), text=path.read_text().replace("sweep_points: 181",
                                                              "sweep_points: 181\n    equilibrium_rtol: 1e-6"))
    axes = _axes(spec, {"analyses.gravity-spring.equilibrium_rtol": [1e-6, 1e-3]})
    figs, vectorized = sw.evaluate(spec, parse_yaml(spec.text, spec.source), NAME, axes, _grid(axes))
    assert not vectorized
    assert list(figs.verdict) == ["stable", "stable"]


def test_batched_verdicts_equal_the_per_point_ones_on_random_grasps():
    rng = np.random.default_rng(3)
    n_cases, n = 300, 4
    r = rng.uniform(0.01, 0.2, (n_cases, n))
    alpha = rng.uniform(-math.pi, math.pi, (n_cases, n))
    k = rng.uniform(10, 5000, (n_cases, n, 3))
    delta = rng.normal(0, 5e-3, (n_cases, n, 3))
    M = rng.uniform(0.05, 50, n_cases)
    params = gs.normalised_parameters(gs.stiffness_sums(r, alpha, k, delta), M)
    tilde = gs.schur_parameters(params)
    e2 = gs.quadratic_roots(tilde[:, 0], tilde[:, 1], tilde[:, 3])[:, 0]
    x = rng.uniform(-1, 1, n_cases)
    x[::5] = np.clip(e2[::5], -1, 1)  # on the boundary: marginal where −1 ≤ ẽ2 ≤ 1
    H = gs.grasp_hessian(params * M[:, None], M, x)
    theorem = gs.theorem1_verdicts(params, tilde, x, 1e-9)
    eigen = gs.scaled_definiteness_verdicts(H, 1e-9)
    for i in range(n_cases):
        assert theorem[i] == gs._theorem1_verdict(params[i], tilde[i], float(e2[i]), float(x[i]), 1e-9)[0]
        assert eigen[i] == gs.scaled_definiteness(H[i], 1e-9)[0]
    assert {"stable", "unstable", "marginal"} <= set(theorem)


def test_the_hook_is_much_faster_than_point_by_point(monkeypatch):
    spec = _spec(CONE)
    fields = {"gravity_spring.cog.beta": np.linspace(0, math.pi, 25),
              "gravity_spring.fingers[*].stiffness[2]": np.linspace(500, 3000, 2)}
    hooked, single, (t_hook, t_point) = _both(spec, fields, monkeypatch)
    _assert_same(hooked, single)
    print(f"\ngravity-spring sweep, 50 points: hook {50 / t_hook:,.0f} points/s, "
          f"point by point {50 / t_point:,.0f} points/s")


def test_sweep_command_on_the_cone_example_finds_beta_star_for_each_vertical_stiffness(tmp_path):
    env = Environment(stdout=Console(file=io.StringIO(), width=160, color_system=None),
                      stderr=Console(file=io.StringIO(), width=160, color_system=None))
    out = tmp_path / "cone.h5"
    kz = [800.0, 1500.0, 3000.0]
    code = run(["sweep", str(SPECS / f"{CONE}.yaml"), "--vary", "cog.beta=0:pi:19",
                "--values", "fingers[0].stiffness[2]=" + ",".join(map(str, kz)), "-o", str(out)], env)
    assert code == 0, env.stderr.file.getvalue()
    assert "stable fraction" in env.stdout.file.getvalue()
    with h5py.File(out) as f:
        g = f["sweep/gravity-spring"]
        assert g.attrs["vectorized"]
        assert g["verdict"].shape == (19, 3) and g["eigenvalues"].shape == (19, 3, 6)
        boundary = g["boundary/axis_0"][()]
    spec = _spec(CONE)
    assert boundary.shape == (3, 2)
    for value, row in zip(kz, sorted(boundary, key=lambda b: b[1])):
        text = spec.text.replace("stiffness: [800, 400, 1500]", f"stiffness: [800, 400, {value!r}]")
        single = analyze(_spec(CONE, text=text))[NAME]
        at, bt, _, dt = single["schur/tilde"].data
        e2 = single["schur"].attrs["e2_tilde"]
        assert row[1] == value
        # "stable" starts just past β_g* = arccos ẽ2 (Theorem 1), where ẽ2 − cos β_g exceeds its
        # zero band eigen_rtol·max(1, |ã|, |b̃|, |d̃|)
        edge = math.acos(e2 - 1e-9 * max(1.0, abs(at), abs(bt), abs(dt)))
        assert single.attrs["beta_g_star"] < row[0]
        assert abs(row[0] - edge) <= 1e-11
