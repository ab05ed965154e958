"""graspcli optimize, design form: agreement with a grid search, KKT conditions, the optimum
written into the spec text and re-analyzed, stacked gradients, infeasible requests."""

from __future__ import annotations

import hashlib
import io

import numpy as np
import pytest
from rich.console import Console

from graspcli import optimize as op
from graspcli import sweep as sw
from graspcli.analyzers import ANALYZERS
from graspcli.cli import Environment, run
from graspcli.spec import load_spec
from graspcli.spec.load import parse_yaml

from tests.conftest import SPECS

EXAMPLE1 = SPECS / "example1.yaml"
MODAL = SPECS / "modal_three_finger_cylinder.yaml"


def _cli(args):
    out, err = io.StringIO(), io.StringIO()
    env = Environment(stdout=Console(file=out, width=160), stderr=Console(file=err, width=200))
    return run(args, env), out.getvalue(), err.getvalue()


def _grid(spec, analyzer, assignments):
    axes = sw.make_axes(spec, assignments)
    mesh = np.meshgrid(*[a.values for a in axes], indexing="ij")
    points = np.stack([m.ravel() for m in mesh], axis=-1)
    figs, _ = sw.evaluate(spec, parse_yaml(spec.text, spec.source), analyzer, axes, points)
    return axes, points, figs


def test_modal_damping_optimum_agrees_with_a_grid_search_within_its_resolution():
    # the slowest decay rate peaks inside the range (near critical damping of the slow mode)
    spec = load_spec(str(MODAL))
    problem = op.design_problem(spec, "modal.margin", ("contacts[*].finger.joint_defaults.damping=0.001:1",))
    outcome = op.solve(problem, multi_start=4, seed=1)
    axes, points, figs = _grid(spec, "modal", ("contacts[*].finger.joint_defaults.damping=0.001:1:400",))
    i = int(np.nanargmax(figs.margin))
    step = axes[0].values[1] - axes[0].values[0]
    assert 0 < i < len(points) - 1  # an interior optimum: the test is about the optimiser, not a bound
    assert abs(outcome.x[0] - points[i, 0]) <= step
    assert outcome.best_eval.objective[0] >= figs.margin[i] - 1e-9 * abs(figs.margin[i])


def test_bound_optimum_agrees_with_the_grid_and_satisfies_kkt_and_the_start_does_not():
    spec = load_spec(str(EXAMPLE1))
    vary = ("fingers[0].joints[*].stiffness=1:50", "fingers[1].contact.kappa_finger=50:400")
    problem = op.design_problem(spec, "rolling.margin", vary)
    outcome = op.solve(problem, multi_start=2)
    axes, points, figs = _grid(spec, "rolling", (vary[0] + ":15", vary[1] + ":15"))
    best = int(np.nanargmax(figs.margin))
    steps = np.array([a.values[1] - a.values[0] for a in axes])
    assert np.all(np.abs(outcome.x - points[best]) <= steps)
    assert outcome.best_eval.objective[0] >= np.nanmax(figs.margin) - 1e-9
    # KKT: the gradient is balanced by non-negative multipliers of the active bounds
    assert outcome.active and outcome.kkt_residual < 1e-6 and np.all(outcome.multipliers >= 0)
    # the same check fails at a point that is not optimal
    _, _, _, residual = op.kkt(problem, np.array([10.0, 200.0]), 1.0)
    assert residual > 0.5


def test_the_optimised_spec_reanalyzed_gives_exactly_the_reported_optimum(tmp_path):
    out = tmp_path / "stiffer.yaml"
    before = hashlib.sha256(EXAMPLE1.read_bytes()).hexdigest()
    code, text, err = _cli(["optimize", str(EXAMPLE1), "--objective", "rolling.margin", "--vary",
                            "fingers[*].joints[*].stiffness=1:50", "--vary", "fingers[0].contact.kappa_object=50:150",
                            "-o", str(out)])
    assert code == 0, err
    assert hashlib.sha256(EXAMPLE1.read_bytes()).hexdigest() == before
    from graspcli.io.hdf5 import read_result
    from graspcli import pipeline

    root = read_result(out.with_suffix(".h5"))
    opt = root["optimize"]
    again = pipeline.analyze(load_spec(str(out)), ("rolling",))["rolling"]
    assert again.attrs["margin"] == opt.attrs["objective_after"]
    assert opt.attrs["objective_after"] > opt.attrs["objective_before"]
    assert opt.attrs["objective_before"] == pipeline.analyze(load_spec(str(EXAMPLE1)), ("rolling",))["rolling"].attrs["margin"]
    # every changed field is listed, and nothing else in the text changed but those values
    paths = list(opt["changed_fields/path"].data)
    assert "planar.fingers[0].contact.kappa_object" in paths and len(paths) == 9
    old, new = EXAMPLE1.read_text().splitlines(), out.read_text().splitlines()
    assert len(old) == len(new)
    changed = [(a, b) for a, b in zip(old, new) if a != b]
    assert len(changed) == 9 and all("stiffness" in b or "kappa_object" in b for _, b in changed)
    assert [line for line in new if line.lstrip().startswith("#")] == [line for line in old if line.lstrip().startswith("#")]
    h = opt["history/start_0"]
    assert h["objective"].data[-1] == pytest.approx(opt.attrs["objective_after"], rel=1e-12)
    assert len(h["x"].data) == len(h["step"].data) >= 2
    assert "rolling.margin (higher is better)" in text


def test_each_iterate_costs_one_stacked_evaluation_of_n_plus_one_points(monkeypatch):
    calls = []
    hook = ANALYZERS["rolling"].sweep

    def counting(spec, options, overrides):
        calls.append(len(next(iter(overrides.values()))))
        return hook(spec, options, overrides)

    monkeypatch.setattr(ANALYZERS["rolling"], "sweep", counting)
    spec = load_spec(str(EXAMPLE1))
    problem = op.design_problem(spec, "rolling.margin", ("fingers[0].joints[*].stiffness=1:50",
                                                         "fingers[1].joints[*].stiffness=1:50"))
    outcome = op.solve(problem)
    iterate_calls = calls[1:1 + outcome.runs[0].evaluations]  # after the start's own evaluation
    assert outcome.runs[0].evaluations >= 1 and set(iterate_calls) == {3}


def test_bounds_where_every_point_is_rejected_exit_3_naming_the_check(tmp_path):
    out = tmp_path / "never.yaml"
    code, _, err = _cli(["optimize", str(EXAMPLE1), "--objective", "rolling.margin", "--vary",
                         "fingers[*].contact.kappa_object=-500:-300", "-o", str(out)])
    assert code == 3 and "no valid point found within the bounds" in err
    assert "kappa_object + kappa_finger must be > 0" in err and not out.exists()


def test_bounds_that_exclude_every_stable_point_exit_3_and_write_nothing(tmp_path):
    out = tmp_path / "never.yaml"
    code, _, err = _cli(["optimize", str(EXAMPLE1), "--objective", "rolling.margin", "--vary",
                         "fingers[*].joints[*].stiffness=0.01:0.1", "-o", str(out)])
    assert code == 3
    assert "no stable point found within the bounds of fingers[*].joints[*].stiffness" in err
    assert not out.exists() and not out.with_suffix(".h5").exists()


@pytest.mark.parametrize("args, fragment", [
    (["--objective", "rolling.nope", "--vary", "fingers[*].joints[*].stiffness=1:50"], "no number 'nope'"),
    (["--objective", "rolling", "--vary", "fingers[*].joints[*].stiffness=1:50"], "ANALYZER.FIGURE"),
    (["--objective", "rolling.margin", "--vary", "fingers[*].joints[*].stiffness=50:1"], "LO < HI"),
    (["--objective", "rolling.margin", "--vary", "fingers[*].joints[*].stifness=1:50"], "did you mean"),
    (["--objective", "rolling.margin"], "at least one --vary"),
    (["--objective", "modal.F", "--vary", "fingers[*].joints[*].stiffness=1:50"], "needs a 'modal' section"),
])
def test_bad_requests_are_input_errors_naming_the_problem(tmp_path, args, fragment):
    code, _, err = _cli(["optimize", str(EXAMPLE1), *args, "-o", str(tmp_path / "x.yaml")])
    assert code == 2 and fragment in err and "Traceback" not in err


def test_trust_constr_reaches_the_same_optimum_as_slsqp():
    spec = load_spec(str(EXAMPLE1))
    problem = op.design_problem(spec, "rolling.margin", ("fingers[*].joints[*].stiffness=1:50",))
    a, b = op.solve(problem, "SLSQP"), op.solve(problem, "trust-constr")
    assert a.x[0] == 50.0
    assert b.x == pytest.approx(a.x, rel=1e-3)  # trust-constr's barrier stops just inside the bound


def test_modal_F_from_the_stacked_hook_equals_the_analyzers_F_point_by_point(monkeypatch):
    spec = load_spec(str(MODAL))
    doc = parse_yaml(spec.text, spec.source)
    overrides = {"modal.contacts[0].finger.joint_defaults.damping": np.linspace(0.005, 0.5, 5),
                 "modal.contacts[1].finger.joints[1].stiffness": np.linspace(2.0, 30.0, 5)}
    stacked = op.figure_values(spec, doc, "modal", "F", overrides)
    each = [op.analyze_variant(spec, doc, "modal", {k: v[i] for k, v in overrides.items()}).attrs["F"]
            for i in range(5)]
    assert stacked["valid"].all()
    assert stacked["objective"] == pytest.approx(each, rel=1e-12)
    # and the design optimiser uses it: every iterate one hook call of n + 1 points
    calls = []
    hook = ANALYZERS["modal"].sweep

    def counting(spec, options, overrides):
        calls.append(len(next(iter(overrides.values()))))
        return hook(spec, options, overrides)

    monkeypatch.setattr(ANALYZERS["modal"], "sweep", counting)
    problem = op.design_problem(spec, "modal.F", ("contacts[*].finger.joint_defaults.damping=0.01:0.05",))
    outcome = op.solve(problem)
    assert problem.sense == "min" and outcome.x[0] == 0.05  # more damping, faster decay, lower F
    assert set(calls[1:1 + outcome.runs[0].evaluations]) == {2}


def test_the_two_outputs_are_written_together_or_not_at_all(tmp_path, monkeypatch):
    import errno

    import graspcli.io.hdf5 as hdf5

    def full_disk(root, path):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(hdf5, "write_result", full_disk)
    out = tmp_path / "o.yaml"
    code, _, err = _cli(["optimize", str(EXAMPLE1), "--objective", "rolling.margin", "--vary",
                         "fingers[*].joints[*].stiffness=1:50", "-o", str(out)])
    assert code == 1 and "no space left on device" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == []
    code, _, err = _cli(["optimize", str(EXAMPLE1), "--objective", "rolling.margin", "--vary",
                         "fingers[*].joints[*].stiffness=1:50", "-o", str(out), "--result", str(tmp_path / "no/r.h5")])
    assert code == 2 and "does not exist" in err


def test_graspcli_report_renders_a_stored_optimisation(tmp_path):
    out = tmp_path / "o.yaml"
    code, first, err = _cli(["optimize", str(EXAMPLE1), "--objective", "rolling.margin", "--vary",
                             "fingers[*].joints[*].stiffness=1:50", "-o", str(out), "--report"])
    assert code == 0, err
    code, text, err = _cli(["report", str(out.with_suffix(".h5"))])
    assert code == 0, err
    assert "rolling.margin (higher is better): 3.349256 → 18.83179" in text
    assert "— before —" in text and "— after —" in text and "— after —" in first


def test_leaving_out_the_modal_free_response_changes_no_figure_of_the_modal_group():
    from graspcli import pipeline

    spec = load_spec(str(MODAL))
    doc = parse_yaml(spec.text, spec.source)
    work = op.working_document(doc, "modal", ())
    assert "response" in doc.data["modal"] and "response" not in work.data["modal"]
    full = op.analyze_variant(spec, doc, "modal", {})
    lean = op.analyze_variant(spec, work, "modal", {})
    assert "response" in full.children and "response" not in lean.children
    assert lean.attrs == full.attrs
    assert op.working_document(doc, "modal", ("modal.response.duration",)) is doc
    assert pipeline  # the optimum itself is re-analyzed from the full text (test above)


def test_a_variable_left_at_its_spec_value_keeps_its_text():
    spec = load_spec(str(EXAMPLE1))
    problem = op.design_problem(spec, "rolling.margin", ("fingers[*].joints[*].stiffness=1:50",
                                                         "fingers[0].contact.kappa_object=50:150"))
    outcome = op.solve(problem)
    outcome.x = np.array([outcome.x[0], 100.0])  # the spec's kappa_object, written "100"
    text = op.optimised_text(outcome)
    assert "        kappa_object: 100\n" in text and "kappa_object: 100.0" not in text
    assert list(op.changed_fields(outcome)) == [t for t in problem.variables[0].targets]
