"""The modal analyzer's vectorized sweep hook: the point-by-point figures, as stacked arrays."""

import dataclasses
import io
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest
import scipy.optimize
import yaml

from conftest import SPECS
from graspcli.analyzers import modal
from graspcli.analyzers import planar as pl
from graspcli.spec import load_spec
from graspcli.spec.load import parse_yaml
from graspcli.sweep import evaluate, make_axis, run_sweep

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "analyzers"))
from modal_cases import cylinder_data  # noqa: E402  (helper module beside the analyzer tests)

CYLINDER_FILE = (SPECS / "modal_three_finger_cylinder.yaml").read_text()
PLANAR_FILE = (SPECS / "modal_planar_example1.yaml").read_text()


def _without_response(text: str) -> str:
    # the free response is no sweep figure; leaving it out keeps the point-by-point reference fast
    d = yaml.safe_load(text)
    d["modal"].pop("response")
    return yaml.safe_dump(d)


CYLINDER = _without_response(CYLINDER_FILE)
PLANAR = _without_response(PLANAR_FILE)


def _series() -> str:
    d = cylinder_data(masses=True)
    d["modal"]["source"] = "series"
    for c in d["modal"]["contacts"]:
        c["stiffness"] = [800, 900, 1000]
        c["damping"] = [[1, 0.1, 0], [0.1, 2, 0], [0, 0, 3]]
    return yaml.safe_dump(d)


def _contacts() -> str:
    d = cylinder_data()
    d["modal"]["source"] = "contacts"
    for c in d["modal"]["contacts"]:
        c.pop("finger")
        c["stiffness"] = 500
        c["damping"] = [0.5, 0.6, 0.7]
    d["modal"]["contacts"][2]["stiffness"] = [[500, 20, 0], [20, 400, 0], [0, 0, 300]]
    return yaml.safe_dump(d)


def _hand_level() -> str:
    d = cylinder_data()
    for c in d["modal"]["contacts"]:
        for j in c["finger"]["joints"]:
            j.pop("stiffness")
            j.pop("damping")
    d["modal"]["joint_stiffness"] = [10, 11, 12, 13, 14, 15, 16, 17, 18]
    d["modal"]["joint_damping"] = 0.02
    return yaml.safe_dump(d)


def _planar(contact="rolling", gravity=False, undamped=False) -> str:
    d = yaml.safe_load(PLANAR)
    d["modal"]["contact_model"] = contact
    d["analyses"] = {"modal": {}}
    if undamped:
        for f in d["planar"]["fingers"]:
            f["joint_defaults"]["damping"] = 0
    if gravity:
        # link weights under gravity; the tangential forces ±m g / 2 carry the object's weight
        d["gravity"] = [0, -9.81]
        for f, sign in zip(d["planar"]["fingers"], (1, -1)):
            f["contact"]["tangential_force"] = sign * 0.05 * 9.81 / 2
            for j, joint in enumerate(f["joints"]):
                joint.update(mass=0.01 * (j + 1), com=[0.01, 0.001])
    return yaml.safe_dump(d)


def _grid(text: str, assignments):
    spec = load_spec("variant.yaml", text=text)
    data = yaml.safe_load(text)
    axes = [make_axis(data, a, "values" if "," in a.partition("=")[2] else "range") for a in assignments]
    mesh = np.meshgrid(*[a.values for a in axes], indexing="ij")
    return spec, axes, np.stack([m.ravel() for m in mesh], axis=-1)


def _both(monkeypatch, text, assignments):
    """(hook figures, point-by-point figures, points, timings) of the modal analyzer on a grid."""
    spec, axes, points = _grid(text, assignments)
    doc = parse_yaml(spec.text, spec.source)
    t0 = time.perf_counter()
    hook, vectorized = evaluate(spec, doc, "modal", axes, points)
    t1 = time.perf_counter()
    with monkeypatch.context() as m:
        m.delattr(modal, "sweep")
        with np.errstate(all="ignore"):  # the per-point free responses of unstable points overflow
            ref, ref_vectorized = evaluate(spec, doc, "modal", axes, points)
    t2 = time.perf_counter()
    assert vectorized and not ref_vectorized
    return hook, ref, points, (len(points) / (t1 - t0), len(points) / (t2 - t1))


def _assert_same(hook, ref):
    """Verdicts exactly, a message exactly where a point is invalid or failed, stable, and
    margin and roots to 1e-10 of the point's largest root (zero roots are round-off in both)."""
    np.testing.assert_array_equal(hook.verdict, ref.verdict)
    np.testing.assert_array_equal(hook.messages != "", np.isin(ref.verdict, ["invalid", "failed"]))
    np.testing.assert_array_equal(hook.messages, ref.messages)  # the builder's and the analyzer's words
    np.testing.assert_array_equal(hook.stable, ref.stable)
    assert ref.eigenvalues is not None and hook.eigenvalues.shape == ref.eigenvalues.shape
    scale = np.nanmax(np.abs(ref.eigenvalues), axis=-1, initial=0.0)
    np.testing.assert_array_equal(np.isnan(hook.margin), np.isnan(ref.margin))
    ok = ~np.isnan(ref.margin)
    assert np.all(np.abs(hook.margin[ok] - ref.margin[ok]) <= 1e-10 * scale[ok])
    np.testing.assert_array_equal(np.isnan(hook.eigenvalues), np.isnan(ref.eigenvalues))
    diff = np.abs(np.nan_to_num(hook.eigenvalues) - np.nan_to_num(ref.eigenvalues))
    assert np.all(diff <= 1e-10 * scale[:, None])
    assert (hook.margin_name, hook.margin_units, hook.eigen_units) == ("slowest decay rate s_min", "1/s", "1/s")


CASES = {
    "joints: joint_defaults stiffness of every finger × one finger's damping": (CYLINDER, [
        "modal.contacts[*].finger.joint_defaults.stiffness=-2:20:12",
        "modal.contacts[0].finger.joint_defaults.damping=0:0.05:4"]),
    "joints (with a response): a per-joint stiffness beside the defaults it overrides": (CYLINDER_FILE, [
        "modal.contacts[1].finger.joint_defaults.stiffness=5:15:5",
        "modal.contacts[1].finger.joints[2].stiffness=0.5:30:6"]),
    "joints: undamped, with zero stiffness (drifting, defective zero roots)": (
        CYLINDER.replace("damping: 0.02", "damping: 0.0"), [
            "modal.contacts[*].finger.joint_defaults.stiffness=-1:20:8",
            "modal.contacts[0].finger.joint_defaults.stiffness=0:20:5"]),
    "joints: hand-level stiffness entry × damping number": (_hand_level(), [
        "modal.joint_stiffness[4]=-5:40:9", "modal.joint_damping=-0.01:0.05:4"]),
    "series: contact stiffness diagonal entry × full damping diagonal entry": (_series(), [
        "modal.contacts[0].stiffness[1]=-100:2000:6", "modal.contacts[1].damping[2][2]=-0.5:3:5"]),
    "series: per-joint stiffness × link mass": (_series(), [
        "modal.contacts[*].finger.joints[1].stiffness=-1:30:7", "modal.contacts[2].finger.joints[0].mass=-0.01:0.2:4"]),
    "series: object mass × inertia tensor entry": (_series(), [
        "object.mass=-0.1:1:6", "object.inertia[1][1]=-1e-4:5e-4:6"]),
    "contacts: stiffness number × damping list entry": (_contacts(), [
        "modal.contacts[0].stiffness=-100:1000:8", "modal.contacts[1].damping[0]=-0.5:1:5"]),
    "contacts: full stiffness diagonal entry × every damping": (_contacts(), [
        "modal.contacts[2].stiffness[0][0]=-100:1000:8", "modal.contacts[*].damping=0:1:3"]),
    "planar rolling: joint_defaults stiffness × curvature (κ_o + κ_f ≤ 0 invalid)": (_planar(), [
        "planar.fingers[*].joint_defaults.stiffness=-1:30:8", "planar.fingers[*].contact.kappa_object=-300:100:5"]),
    "planar rolling: one finger's normal force (unbalanced: invalid) × object inertia": (_planar(), [
        "planar.fingers[0].contact.normal_force=5:15:5", "object.inertia=-1e-5:3e-5:5"]),
    "planar rolling: normal force (H loses definiteness) × joint damping": (_planar(), [
        "planar.fingers[*].contact.normal_force=1:120:10", "planar.fingers[*].joints[*].damping=0:0.02:4"]),
    "planar rolling undamped: normal force × one joint's damping": (_planar(undamped=True), [
        "planar.fingers[*].contact.normal_force=1:120:8", "planar.fingers[0].joints[1].damping=0:0.02:3"]),
    "planar sliding: tangential force (≠ 0 invalid) × fingertip curvature": (_planar("sliding"), [
        "planar.fingers[*].contact.tangential_force=-1:1:5", "planar.fingers[*].contact.kappa_finger=20:300:6"]),
    "planar gravity: link masses (S_g) × normal force, in equilibrium": (_planar(gravity=True), [
        "planar.fingers[0].joints[*].mass=-0.01:0.05:5", "planar.fingers[*].contact.normal_force=2:30:6"]),
    "planar gravity: object mass (only m = 0.05 kg balanced) × a link mass": (_planar(gravity=True), [
        "object.mass=0.03,0.05,0.07", "planar.fingers[1].joints[3].mass=0:0.1:8"]),
}


@pytest.mark.parametrize("case", list(CASES))
def test_hook_gives_the_point_by_point_figures(case, monkeypatch):
    text, assignments = CASES[case]
    hook, ref, points, (fast, slow) = _both(monkeypatch, text, assignments)
    assert np.any(~np.isin(ref.verdict, ["invalid", "failed"]))  # not a comparison of rejections only
    _assert_same(hook, ref)
    print(f"{case}: {len(points)} points, {fast:.0f} points/s vectorized, {slow:.0f} points/s point by point")


def test_every_kind_of_verdict_occurs_in_the_cases(monkeypatch):
    # the equality cases above are only worth as much as the verdicts they cover
    seen = set()
    for text, assignments in CASES.values():
        spec, axes, points = _grid(text, assignments)
        figs, _ = evaluate(spec, parse_yaml(spec.text, spec.source), "modal", axes, points)
        seen |= {v.split(":")[0] + (": defective" if "defective" in v else "") for v in figs.verdict}
    assert seen >= {"asymptotically stable", "marginally stable", "unstable", "unstable: defective", "invalid"}


def test_a_singular_internal_stiffness_is_a_failed_point_not_a_crash(monkeypatch):
    # U_tt of the rolling finger 0 is singular at one joint stiffness s* (all four joints)
    spec = load_spec("v.yaml", text=PLANAR)
    fi = pl.finger_inputs(spec.planar.fingers[0], spec.planar.object_pose, spec.gravity)

    def det(s):
        red = pl.reduce_finger(dataclasses.replace(fi, stiffness=np.full(4, s)), "rolling", strict=False)
        return np.linalg.det(red.U[3:, 3:])

    s_star = scipy.optimize.brentq(det, 0.02, 0.04, xtol=1e-300, rtol=1e-15)
    values = ",".join(repr(v) for v in (0.02, s_star, 0.05, 1.0, 10.0))
    hook, ref, points, _ = _both(monkeypatch, PLANAR, [f"planar.fingers[0].joints[*].stiffness={values}",
                                                       "planar.fingers[1].joints[*].stiffness=5,10"])
    _assert_same(hook, ref)
    failed = points[:, 0] == s_star
    assert np.all(hook.verdict[failed] == "failed") and np.all(np.char.find(hook.messages[failed], "U_tt") >= 0)
    assert not np.any(hook.stable[failed]) and np.all(np.isnan(hook.margin[failed]))
    assert not np.any(np.char.startswith(hook.verdict[~failed], "failed"))


def test_invalid_points_are_marked_not_raised():
    spec = load_spec("v.yaml", text=CYLINDER)
    values = np.array([-1.0, 0.0, 10.0])
    got = modal.sweep(spec, {}, {f"modal.contacts[{i}].finger.joint_defaults.stiffness": values for i in range(3)})
    assert list(got.verdict[:1]) == ["invalid"] and not got.stable[0] and np.isnan(got.margin[0])
    assert np.all(np.isnan(got.eigenvalues[0]))
    assert got.messages[0] == "modal.contacts[0].finger.joint_defaults.stiffness: must be >= 0, got -1"  # as the builder words it
    # zero joint stiffness is valid input: K = 0, the damped object settles where it is pushed
    assert got.verdict[1].startswith("marginally stable: not asymptotically: 6 zero root(s)") and not got.stable[1]
    assert got.verdict[2] == "asymptotically stable" and got.margin[2] > 0 and list(got.messages[1:]) == ["", ""]


@pytest.mark.parametrize("text, path", [
    (CYLINDER, "modal.contacts[0].finger.joints[1].theta"),  # geometry: J, G change
    (_contacts(), "modal.contacts[2].stiffness[0][1]"),  # off-diagonal: the builder's symmetry check
    (CYLINDER, "modal.weights[0]"),  # no leaf of K, C, I
    (PLANAR, "planar.fingers[0].joints[0].transform[0].rz"),  # the chain must still meet its contact
    (CYLINDER, "modal.contacts[0].finger.joint_defaults.mass"),  # not a field of joint_defaults
])
def test_fields_the_hook_does_not_vectorize_return_none(text, path):
    spec = load_spec("v.yaml", text=text)
    assert modal.sweep(spec, {}, {path: np.array([0.1, 0.2])}) is None


def test_unsupported_fields_fall_back_to_point_by_point_evaluation():
    spec, axes, points = _grid(_series(), ["modal.contacts[0].finger.joints[1].theta=0.7:0.8:3"])
    figs, vectorized = evaluate(spec, parse_yaml(spec.text, spec.source), "modal", axes, points)
    assert not vectorized
    assert list(figs.verdict) == ["asymptotically stable"] * 3 and figs.eigenvalues.shape == (3, 12)


def test_stacked_pairing_is_pair_roots_on_every_system():
    rng = np.random.default_rng(7)
    for n in (3, 6):
        B = 300
        A = rng.normal(size=(B, n, n))
        I = A @ np.swapaxes(A, -1, -2) + n * np.eye(n)
        V = rng.normal(size=(B, n, n))
        K = V @ (rng.uniform(-0.2, 1.0, size=(B, n, 1)) * 10 ** rng.uniform(0, 3, size=(B, n, 1))
                 * np.swapaxes(V, -1, -2))
        D = rng.normal(size=(B, n, n))
        # damping from none to heavy: complex, real (overdamped) and mixed root sets
        C = D @ np.swapaxes(D, -1, -2) * 10 ** rng.uniform(-3, 2.5, size=(B, 1, 1))
        # proportional overdamping: real pairs that must be matched by their shared mode shape
        C[:50] = 3.0 * I[:50] + 2.0 * np.abs(K[:50]).max() ** 0.5 * K[:50] / np.abs(K[:50]).max()
        lam, _, Y = modal.quadratic_eigen(I, C, K)
        pairs, ok = modal.pair_roots_batched(lam, Y)
        assert np.all(ok)
        n_real = np.sum(lam.imag == 0, axis=-1)
        assert np.any(n_real == 2 * n) and np.any((n_real > 0) & (n_real < 2 * n)) and np.any(n_real == 0)
        for b in range(B):
            np.testing.assert_array_equal(pairs[b], modal.pair_roots(lam[b], Y[b]))


def test_stacked_classification_is_classify_on_every_system():
    rng = np.random.default_rng(11)
    n, B = 3, 240
    I = np.broadcast_to(np.diag([1.0, 2.0, 3.0]), (B, n, n)).copy()
    R = np.linalg.qr(rng.normal(size=(B, n, n)))[0]
    k = rng.choice([0.0, 1.0, 4.0, -1.0], size=(B, n)) * rng.uniform(0.5, 2.0, size=(B, 1))
    k[:40] = 2.0  # K ∝ E, I ∝ E below: repeated frequencies, clusters of two roots
    K = R @ (k[..., None] * np.swapaxes(R, -1, -2))
    c = rng.choice([0.0, 0.0, 0.3, 1.0], size=(B, n))
    C = R @ (c[..., None] * np.swapaxes(R, -1, -2))  # damping on some of K's directions only
    I[:50] = np.eye(n)
    # a damped zero root beside undamped modes: K = diag(0, 1, 4), C = diag(1, 0, 0) turned
    k[40:50], c[40:50] = [0.0, 1.0, 4.0], [1.0, 0.0, 0.0]
    K[40:50] = R[40:50] @ (k[40:50, :, None] * np.swapaxes(R[40:50], -1, -2))
    C[40:50] = R[40:50] @ (c[40:50, :, None] * np.swapaxes(R[40:50], -1, -2))
    lam, _, Y = modal.quadratic_eigen(I, C, K)
    order = np.stack([modal.pair_roots(lam[b], Y[b]).reshape(-1) for b in range(B)])
    lam = np.take_along_axis(lam, order, -1)
    kind, verdict = modal.classify_batched(lam, I, C, K)
    for b in range(B):
        cls, reason = modal.classify(lam[b], I[b], C[b], K[b])
        assert kind[b] == cls
        assert verdict[b] == (cls if cls == "asymptotically stable" else f"{cls}: {reason}")
    said = {v.split(":")[0] + (" defective" if "defective" in v else "") for v in verdict}
    assert said == {"asymptotically stable", "stable", "unstable", "unstable defective"}
    assert any("undamped" in v and "zero root" in v for v in verdict)


def test_modal_boundary_in_normal_force_is_where_K_loses_definiteness():
    # with complete joint damping a root turns positive where K = H loses definiteness (the
    # rolling analyzer's boundary, λ_min(H) = 0); just past it the growing root is far below
    # root_rtol, and the energy argument (K indefinite, C ⪰ 0: unstable) decides there
    spec, axes, _ = _grid(PLANAR, ["planar.fingers[*].contact.normal_force=10:120:4"])
    root = run_sweep(spec, axes, ("rolling", "modal"))
    f_modal = root["sweep/modal/boundary/axis_0"].data
    f_rolling = root["sweep/rolling/boundary/axis_0"].data
    assert root["sweep/modal"].attrs["vectorized"] and f_modal.shape == f_rolling.shape == (1, 1)
    # equal up to the two zero tolerances (eigen_rtol on H as it is, on the equilibrated K here)
    assert abs(f_modal[0, 0] - f_rolling[0, 0]) < 1e-5 * f_rolling[0, 0]
    just_past = float(f_modal[0, 0]) * (1 + 1e-6)
    at = modal.analyze(load_spec("v.yaml", text=PLANAR.replace("normal_force: 10", f"normal_force: {just_past!r}")), {})
    assert at.attrs["classification"] == "unstable" and at.attrs["stiffness"] == "indefinite"


def test_cli_sweep_of_the_example_spec_over_two_fields_writes_the_vectorized_grid(tmp_path):
    from rich.console import Console

    from graspcli.cli import Environment, run

    env = Environment(stdout=Console(file=io.StringIO(), width=120, color_system=None),
                      stderr=Console(file=io.StringIO(), width=120, color_system=None))
    out = tmp_path / "modal.h5"
    code = run(["sweep", str(SPECS / "modal_three_finger_cylinder.yaml"), "--analyzer", "modal",
                "--vary", "modal.contacts[*].finger.joint_defaults.stiffness=-1:20:22",
                "--vary", "modal.contacts[*].finger.joint_defaults.damping=0:0.05:11", "-o", str(out)], env)
    assert code == 0, env.stderr.file.getvalue()
    assert "stable fraction" in env.stdout.file.getvalue()
    with h5py.File(out) as f:
        g = f["sweep/modal"]
        assert bool(g.attrs["vectorized"])
        assert g["verdict"].shape == (22, 11) and g["eigenvalues"].shape == (22, 11, 12)
        assert g["margin"].attrs["units"] == "1/s" and g["eigenvalues"].attrs["units"] == "1/s"
        verdict = g["verdict"].asstr()[()].astype(str)
        assert np.all(verdict[0] == "invalid")  # stiffness −1 N·m/rad
        assert g["message"].asstr()[0, 0] == "modal.contacts[0].finger.joint_defaults.stiffness: must be >= 0, got -1"
        # K = 0: undamped the object drifts, damped it settles where pushed (zero roots)
        assert verdict[1, 0].startswith("unstable: a defective root")
        assert np.all(np.char.startswith(verdict[1, 1:], "marginally stable: not asymptotically: 6 zero root(s)"))
        # K ≻ 0: undamped modes, or every mode decaying
        assert np.all(np.char.startswith(verdict[2:, 0], "marginally stable: not asymptotically: 12 undamped"))
        assert np.all(verdict[2:, 1:] == "asymptotically stable")
        # the boundaries of asymptotic stability, refined by bisection (the edge of valid input,
        # K < 0, is none; marginally stable points are not stable): K → 0⁺ on every damped line,
        # C → 0⁺ on every line with K > 0 (K's edge is blurred by root_rtol: a root −K/c this
        # close to zero counts as zero, docs/modal.md)
        edge = g["boundary/axis_0"][()]
        assert edge.shape == (10, 2) and np.all((0 < edge[:, 0]) & (edge[:, 0] < 1e-5)) and np.all(edge[:, 1] > 0)
        edge = g["boundary/axis_1"][()]
        assert edge.shape == (20, 2) and np.all(edge[:, 0] >= 1) and np.all((0 < edge[:, 1]) & (edge[:, 1] < 1e-5))
