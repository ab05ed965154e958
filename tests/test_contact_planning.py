"""graspcli optimize --move contacts: the modal paper's Sec. 11 planning on its Sec. 12 grasp."""

from __future__ import annotations

import io

import numpy as np
import pytest
from rich.console import Console

from graspcli import contact_planning as cp
from graspcli import optimize as op
from graspcli import pipeline
from graspcli import spatial
from graspcli.cli import Environment, run
from graspcli.io.hdf5 import read_result
from graspcli.spec import load_spec

from tests.conftest import SPECS

CYLINDER = SPECS / "modal_three_finger_cylinder.yaml"


def _cli(args):
    out, err = io.StringIO(), io.StringIO()
    env = Environment(stdout=Console(file=out, width=160), stderr=Console(file=err, width=200))
    return run(args, env), out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def planned(tmp_path_factory):
    out = tmp_path_factory.mktemp("plan") / "better.yaml"
    code, text, err = _cli(["optimize", str(CYLINDER), "--objective", "modal.F", "--move", "contacts", "--surface",
                            "cylinder", "--friction", "0.5", "-o", str(out)])
    assert code == 0, err
    return out, read_result(out.with_suffix(".h5")), text


def test_planning_makes_the_modes_decay_faster_and_the_reanalysis_reports_exactly_that(planned):
    out, root, text = planned
    opt = root["optimize"]
    before = pipeline.analyze(load_spec(str(CYLINDER)), ("modal",))["modal"]
    after = pipeline.analyze(load_spec(str(out)), ("modal",))["modal"]
    assert opt.attrs["objective_before"] == before.attrs["F"]
    assert opt.attrs["objective_after"] == after.attrs["F"]
    # F = −Σ ρ_p s_p: lower is a larger weighted sum of decay rates
    assert after.attrs["F"] < before.attrs["F"] - 100
    assert after.attrs["stable"] and after.attrs["classification"] == "asymptotically stable"
    s = after["pairs/s"].data
    assert after.attrs["F"] == pytest.approx(-np.sum(after["pairs/weights"].data * s), rel=1e-12)
    assert "modal.F (lower is better)" in text


def test_the_planned_contacts_lie_on_the_cylinder_and_the_fingers_reach_them_to_a_nanometre(planned):
    out, _, _ = planned
    model = load_spec(str(out)).sections["modal"]
    original = load_spec(str(CYLINDER)).sections["modal"]
    moved = 0.0
    for c, c0 in zip(model.contacts, original.contacts):
        P = c.position
        assert np.hypot(P[0], P[2]) == pytest.approx(0.03, abs=1e-12)  # eq. (60): on the surface
        tip, _ = cp.fingertip(c.finger, cp.joint_values(c.finger)[None, :])
        assert np.linalg.norm(tip[0] - P) < 1e-9  # forward kinematics of the written joints
        assert np.allclose(c.finger.base, c0.finger.base, atol=1e-15)  # the bases stay where they were
        moved = max(moved, float(np.linalg.norm(P - c0.position)))
    assert moved > 1e-3


def test_the_constraints_hold_for_the_forces_of_the_planned_grasp(planned):
    out, root, _ = planned
    spec = load_spec(str(out))
    model = spec.sections["modal"]
    P = np.array([c.position for c in model.contacts])
    n_out = np.column_stack([P[:, 0], np.zeros(3), P[:, 2]]) / 0.03
    t1 = np.cross(np.array([0.0, 1.0, 0.0]), n_out)  # circumferential direction
    t2 = np.tile([0.0, 1.0, 0.0], (3, 1))
    w = np.concatenate([np.zeros(3), 0.2 * np.array([0, 0, -9.81])])
    g = cp.contact_forces(P, -n_out, t1, t2, w, 1.0)
    assert np.all(g[:, 0] > 0)  # eq. (64): every finger pushes
    assert np.all(0.5 * g[:, 0] - np.abs(g[:, 1:]).T >= -1e-12)  # eqs. (65)–(66)
    stored = root["optimize/constraints/value"].data
    assert np.all(stored >= -1e-9)
    assert stored.reshape(3, 3)[:, 0] == pytest.approx(g[:, 0], rel=1e-9)


def test_contact_forces_balance_the_weight_and_the_squeeze_is_internal():
    rng = np.random.default_rng(3)
    P = rng.normal(size=(4, 3))
    n_in = -P / np.linalg.norm(P, axis=1, keepdims=True)
    w = np.array([0.0, 0.0, 0.0, 0.3, -0.2, -1.962])
    basis = np.eye(3)
    g = cp.contact_forces(P, n_in, basis[[0] * 4], basis[[1] * 4], w, 2.0)
    # independently: least-squares weight share plus the squeeze projected onto W's null space
    W = spatial.grasp_matrix(P)
    f_w = np.linalg.lstsq(W, -w, rcond=None)[0]
    N = np.eye(12) - np.linalg.pinv(W) @ W
    f = f_w + N @ (2.0 * n_in.ravel())
    assert np.allclose(W @ f, -w, atol=1e-12)
    assert g[:, 0] == pytest.approx(np.sum(f.reshape(4, 3) * n_in, axis=1), abs=1e-12)
    assert g[:, 1] == pytest.approx(f.reshape(4, 3)[:, 0], abs=1e-12)


def test_a_point_no_finger_reaches_is_infeasible_not_clipped():
    spec = load_spec(str(CYLINDER))
    problem = cp.contact_problem(spec, "modal.F", "cylinder", friction=0.5)
    x = np.array([v.start for v in problem.variables])
    far = x.copy()
    far[1] = 0.5  # contact A half a metre along the axis: beyond its 150 mm finger
    ev = problem.evaluate(np.vstack([x, far]))
    assert ev.valid.tolist() == [True, False]
    assert "finger of contact A does not reach the point (" in ev.messages[1] and "0.5, -0.03) m" in ev.messages[1]
    finger = spec.sections["modal"].contacts[0].finger
    q, reached = cp.inverse_kinematics(finger, np.array([[0.0, 0.5, -0.03], [0.0, 0.005, -0.03]]))
    assert reached.tolist() == [False, True]
    tip, _ = cp.fingertip(finger, q[1:])
    assert np.linalg.norm(tip[0] - [0.0, 0.005, -0.03]) <= cp.IK_TOLERANCE


@pytest.mark.parametrize("kind, extent, level", [
    ("cylinder", None, lambda P: np.hypot(P[..., 0], P[..., 2]) / 0.03),
    ("sphere", None, lambda P: np.linalg.norm(P, axis=-1) / 0.03),
    ("ellipsoid", [0.03, 0.05, 0.03], lambda P: np.sum((P / [0.03, 0.05, 0.03]) ** 2, axis=-1)),
    ("box", [0.03, 0.05, 0.03], lambda P: np.max(np.abs(P) / [0.03, 0.05, 0.03], axis=-1)),
    ("plane", None, lambda P: 1 + (P @ [-1.0, 0.0, -1.0] / np.sqrt(2) - 0.03 / np.sqrt(2))),
])
def test_the_surface_parameterisation_satisfies_the_surface_equation(kind, extent, level):
    P0 = np.array([[0.0, 0.0, -0.03], [-0.03, 0.0, 0.0]])  # on every one of these surfaces
    surf = cp._Surface(kind, P0, "y" if kind == "cylinder" else None, "x.yaml", extent, [-1, 0, -1])
    c0 = surf.coordinates(P0)
    assert surf.points(c0)[0] == pytest.approx(P0, abs=1e-15)
    lo, hi = surf.bounds(c0, 0.01)
    c = lo + np.random.default_rng(1).uniform(0, 1, (50,) + c0.shape) * (hi - lo)
    P, n, t1, t2 = surf.points(c)
    assert level(P) == pytest.approx(1.0, abs=1e-14)  # eq. (60)
    for a, b in ((n, t1), (n, t2), (t1, t2)):
        assert np.sum(a * b, axis=-1) == pytest.approx(0, abs=1e-14)
    assert np.linalg.norm(n, axis=-1) == pytest.approx(1, abs=1e-14)
    # the normal points out: a small step along it leaves the surface outwards
    assert np.all(level(P + 1e-6 * n) > 1)
    assert surf.points(surf.coordinates(P))[0] == pytest.approx(P, abs=1e-15)


def test_contacts_on_box_faces_stay_on_their_faces(tmp_path):
    text = CYLINDER.read_text().replace('["-0.03 * sqrt(3) / 2", 0, 15 mm]', "[-30 mm, 0, 10 mm]").replace(
        '["0.03 * sqrt(3) / 2", 0, 15 mm]', "[30 mm, 0, 10 mm]")
    spec = tmp_path / "box.yaml"
    spec.write_text(text)
    out = tmp_path / "box_planned.yaml"
    code, _, err = _cli(["optimize", str(spec), "--objective", "modal.F", "--move", "contacts", "--surface", "box",
                         "--extent", "30 mm,50 mm,30 mm", "--friction", "0.8", "-o", str(out)])
    assert code == 0, err
    model = load_spec(str(out)).sections["modal"]
    faces = [(2, -0.03), (0, -0.03), (0, 0.03)]
    for c, (axis, value) in zip(model.contacts, faces):
        assert c.position[axis] == value
        assert np.all(np.abs(c.position) <= [0.03, 0.05, 0.03])
        tip, _ = cp.fingertip(c.finger, cp.joint_values(c.finger)[None, :])
        assert np.linalg.norm(tip[0] - c.position) < 1e-9
    code, _, err = _cli(["optimize", str(spec), "--objective", "modal.F", "--move", "contacts", "--surface", "box",
                         "--friction", "0.8", "-o", str(out)])
    assert code == 2 and "--extent" in err


def test_no_friction_leaves_no_feasible_plan_exit_3_and_nothing_written(tmp_path):
    out = tmp_path / "f0.yaml"
    code, _, err = _cli(["optimize", str(CYLINDER), "--objective", "modal.F", "--move", "contacts", "--surface",
                         "cylinder", "--friction", "0", "-o", str(out)])
    assert code == 3 and "satisfies the constraints" in err and "no sliding" in err
    assert not out.exists()


def test_contacts_off_the_surface_and_wrong_analyzers_are_input_errors(tmp_path):
    code, _, err = _cli(["optimize", str(CYLINDER), "--objective", "modal.F", "--move", "contacts", "--surface",
                         "cylinder", "--axis", "z", "--friction", "0.5", "-o", str(tmp_path / "x.yaml")])
    assert code == 2 and "do not lie on one cylinder about the z axis" in err
    code, _, err = _cli(["optimize", str(SPECS / "example1.yaml"), "--objective", "rolling.margin", "--move",
                         "contacts", "--surface", "cylinder", "--friction", "0.5", "-o", str(tmp_path / "x.yaml")])
    assert code == 2 and "modal analyzer" in err
    code, _, err = _cli(["optimize", str(CYLINDER), "--objective", "modal.F", "--move", "contacts",
                         "-o", str(tmp_path / "x.yaml")])
    assert code == 2 and "--surface and --friction" in err


def test_kkt_holds_at_the_example_plan_with_an_active_friction_constraint():
    # specs/modal_three_finger_cylinder_planned.yaml is the multi-start optimum (docs/optimize.md)
    spec = load_spec(str(CYLINDER))
    problem = cp.contact_problem(spec, "modal.F", "cylinder", friction=0.5)
    planned = load_spec(str(SPECS / "modal_three_finger_cylinder_planned.yaml")).sections["modal"]
    P = np.array([c.position for c in planned.contacts])
    surf = cp._Surface("cylinder", P, "y", "x.yaml")
    x = surf.coordinates(P).ravel()
    start = np.array([v.start for v in problem.variables])
    x[::2] = start[::2] + np.angle(np.exp(1j * (x[::2] - start[::2])))  # the angles near their starts
    x = np.clip(x, problem.lo, problem.hi)  # the written values are the bounds to rounding
    grad, mult, active, residual = op.kkt(problem, x, -1.0)
    assert "C: no sliding along t1 (65)" in active and "A.height ≤ 0.01" in active
    assert residual < 1e-6 and np.all(mult >= 0)
    ev = problem.evaluate(x[None, :])
    assert ev.objective[0] == pytest.approx(pipeline.analyze(load_spec(str(SPECS / "modal_three_finger_cylinder_planned.yaml")),
                                                             ("modal",))["modal"].attrs["F"], rel=1e-9)


def test_points_built_without_the_schema_give_the_same_figures_as_validated_ones():
    spec = load_spec(str(CYLINDER))
    problem = cp.contact_problem(spec, "modal.F", "cylinder", friction=0.5)
    assert problem.validate is False  # positions and joint angles: numbers the schema does not bound
    x = np.array([v.start for v in problem.variables])
    X = np.vstack([x, x + 0.1 * (problem.hi - x)])
    fast = problem.evaluate(X)
    problem.validate = True
    slow = problem.evaluate(X)
    assert np.array_equal(fast.objective, slow.objective) and np.array_equal(fast.margin, slow.margin)
    assert not op.unbounded_numbers(["planar.fingers[0].joints[0].stiffness"])  # ≥ 0 in the schema


def test_an_implicit_surface_keeps_the_contacts_on_it_as_equality_constraints(tmp_path):
    out = tmp_path / "implicit.yaml"
    code, text, err = _cli(["optimize", str(CYLINDER), "--objective", "modal.F", "--move", "contacts", "--surface",
                            "implicit", "--equation", "x^2 + z^2 - 0.03^2", "--friction", "0.5", "-o", str(out)])
    assert code == 0, err
    root = read_result(out.with_suffix(".h5"))
    opt = root["optimize"]
    model = load_spec(str(out)).sections["modal"]
    for c in model.contacts:
        assert abs(np.hypot(c.position[0], c.position[2]) - 0.03) < 1e-9  # eq. (60) as a constraint
        tip, _ = cp.fingertip(c.finger, cp.joint_values(c.finger)[None, :])
        assert np.linalg.norm(tip[0] - c.position) < 1e-9
    assert opt.attrs["objective_after"] < opt.attrs["objective_before"] - 100
    assert opt.attrs["objective_after"] == pipeline.analyze(load_spec(str(out)), ("modal",))["modal"].attrs["F"]
    assert "A: on the surface (60)" in opt.attrs["kkt_active"] and opt.attrs["kkt_residual"] < 1e-6
    values = opt["constraints/value"].data
    assert np.all(np.abs(values[:3]) < 1e-9) and np.all(values[3:] > -1e-9)
    code, _, err = _cli(["optimize", str(CYLINDER), "--objective", "modal.F", "--move", "contacts", "--surface",
                         "implicit", "--equation", "x^2 + y^2 - 0.03^2", "--friction", "0.5", "-o", str(out)])
    assert code == 2 and "do not lie on the surface 'x^2 + y^2 - 0.03^2' = 0" in err
    code, _, err = _cli(["optimize", str(CYLINDER), "--objective", "modal.F", "--move", "contacts", "--surface",
                         "implicit", "--equation", "x^2 + w", "--friction", "0.5", "-o", str(out)])
    assert code == 2 and "unknown name 'w'" in err
