"""The planar section built once on a sweep's (P,) leaves (graspcli.spec.stack) is the sliding and
rolling sweep: each check of the section reads as the one-spec builder words it, the stacked model
at every point is the model of that point's spec, the sweep over any leaf of the model is
vectorized and equals the point-by-point path, and a swept frame goes point by point."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from graspcli import sweep
from graspcli.analyzers import rolling, sliding
from graspcli.errors import SpecError
from graspcli.spec import load_spec
from graspcli.spec.build import Builder
from graspcli.spec.load import Document, parse_yaml
from graspcli.spec.stack import build_stack

from tests.analyzers import planar_cases as cases
from tests.conftest import SPECS

EXAMPLE1 = (SPECS / "example1.yaml").read_text()
MODULES = {"sliding": sliding, "rolling": rolling}


def _example1_off_by(gap: float) -> str:
    """Example 1 with the right finger's base moved by ``gap`` m (its chain misses the contact by
    that much) and a reach tolerance to sweep."""
    d = cases.example1()
    d["planar"]["fingers"][0]["base"] = [{"tx": 0.025 + gap}]
    d["planar"]["reach_tolerance"] = {"position": 1e-3}
    return cases.case_text(d)


def _built(text: str, values: dict):
    """The one-spec builder's model of ``text`` with ``values`` (field path → number) set, or its
    SpecError as "<path>: <message>" — the builder itself, without the schema in front of it."""
    doc = parse_yaml(text, "case.yaml")
    for path, v in values.items():
        sweep.set_value(doc.data, path, v)
    try:
        return Builder(Document(data=doc.data, positions=doc.positions), "case.yaml").spec(text)
    except SpecError as exc:
        return f"{exc.path}: {exc.message}"


# field swept, its values (the second breaks a check of the planar builder), spec text
CHECKS = {
    "curvature sum": ("planar.fingers[0].contact.kappa_object", [100.0, -400.0], EXAMPLE1),
    "normal force > 0": ("planar.fingers[1].contact.normal_force", [10.0, -2.0], EXAMPLE1),
    "joint stiffness > 0 (from joint_defaults)": ("planar.fingers[0].joint_defaults.stiffness", [10.0, -1.0], EXAMPLE1),
    "joint stiffness > 0 (a joint the spec leaves to joint_defaults)": (
        "planar.fingers[0].joints[2].stiffness", [10.0, 0.0], EXAMPLE1),
    "joint damping >= 0 (not in the spec)": ("planar.fingers[1].joints[1].damping", [0.1, -1.0], EXAMPLE1),
    "joint mass >= 0 (not in the spec)": ("planar.fingers[0].joints[3].mass", [0.01, -0.5], EXAMPLE1),
    "the chain reaches its contact": ("planar.reach_tolerance.position", [1e-4, 1e-6], _example1_off_by(1e-5)),
}


@pytest.mark.parametrize("case", CHECKS)
def test_each_planar_check_reads_the_same_in_the_stacked_build_and_in_the_one_spec_builder(case):
    path, values, text = CHECKS[case]
    spec = load_spec("case.yaml", text=text)
    stack = build_stack(spec, {path: np.array(values)})
    expected = _built(text, {path: values[1]})
    assert isinstance(expected, str), "the one-spec builder accepted the value"
    assert stack.rejections.text().tolist() == ["", expected]
    assert not isinstance(_built(text, {path: values[0]}), str)


def _leaf(value, p: int, ndim: int):
    """Point ``p`` of a model leaf of one point's ``ndim`` (stacked: a leading axis)."""
    value = np.asarray(value, float)
    return value[p] if value.ndim > ndim else value


def _assert_same_model(stacked, single, p: int) -> None:
    assert _leaf(stacked.gravity, p, 1).tolist() == np.asarray(single.gravity).tolist()
    assert _leaf(stacked.object.mass, p, 0) == single.object.mass
    a, b = stacked.planar, single.planar
    assert _leaf(a.object_com, p, 1).tolist() == np.asarray(b.object_com).tolist()
    np.testing.assert_array_equal(a.object_pose, b.object_pose)
    for fa, fb in zip(a.fingers, b.fingers, strict=True):
        np.testing.assert_array_equal(fa.base, fb.base)
        np.testing.assert_array_equal(fa.tip, fb.tip)
        for ja, jb in zip(fa.joints, fb.joints, strict=True):
            np.testing.assert_array_equal(ja.fixed, jb.fixed)
            for name in ("stiffness", "damping", "mass"):
                assert _leaf(getattr(ja, name), p, 0) == getattr(jb, name), (fa.name, ja.path, name)
            assert _leaf(ja.com, p, 1).tolist() == jb.com.tolist()
        ca, cb = fa.contact, fb.contact
        np.testing.assert_array_equal(ca.object_frame, cb.object_frame)
        for name in ("kappa_object", "kappa_finger", "normal_force", "tangential_force"):
            assert _leaf(getattr(ca, name), p, 0) == getattr(cb, name), (fa.name, name)
        assert _leaf(ca.wrench, p, 1).tolist() == cb.wrench.tolist()


SWEPT = {  # every kind of leaf the planar model stacks, three points each
    "planar.fingers[0].contact.kappa_object": [-30.0, -20.0, 10.0],
    "planar.fingers[1].contact.kappa_finger": [150.0, 170.0, 190.0],
    "planar.fingers[2].contact.normal_force": [3.0, 4.0, 5.0],
    "planar.fingers[1].contact.tangential_force": [0.0, 0.1, -0.2],
    "planar.fingers[0].joints[1].stiffness": [4.0, 5.0, 6.0],
    "planar.fingers[2].joints[0].damping": [0.0, 0.01, 0.02],
    "planar.fingers[1].joints[2].mass": [0.0, 0.02, 0.04],
    "planar.fingers[1].joints[0].com[1]": [0.001, 0.0, -0.001],
    "object.mass": [0.05, 0.08, 0.1],
    "object.com[0]": [0.004, 0.005, 0.006],
    "gravity[1]": [-9.81, -5.0, 0.0],
    "planar.reach_tolerance.angle": [1e-6, 1e-5, 1e-4],
}


def test_the_stacked_model_at_each_point_is_bit_for_bit_the_model_of_that_points_spec():
    d = cases.offset_com_sideways()
    d["planar"]["reach_tolerance"] = {"angle": 1e-6}
    text = cases.case_text(d)
    spec = load_spec("case.yaml", text=text)
    stack = build_stack(spec, {path: np.array(v) for path, v in SWEPT.items()})
    assert stack.size == 3 and stack.valid.all()
    for p in range(3):
        single = _built(text, {path: v[p] for path, v in SWEPT.items()})
        _assert_same_model(stack.spec, single, p)


def _figures(spec, assignment: str, analyzer: str, vectorized: bool, monkeypatch):
    axes = sweep.make_axes(spec, (), (assignment,))
    with monkeypatch.context() as m:
        if not vectorized:
            m.delattr(MODULES[analyzer], "sweep")
        figs, was = sweep.evaluate(spec, parse_yaml(spec.text, spec.source), analyzer, axes, axes[0].values[:, None])
    return figs, was


# case, field=values, analyzer: leaves the old hook evaluated point by point (masses, link
# centres, the object, gravity) beside those it stacked
SWEEPS = [
    ("offset_com_sideways", "planar.fingers[0].joints[*].mass=0,0.02,0.05", "sliding"),
    ("offset_com_sideways", "planar.fingers[1].joints[1].com[0]=0.008,0.012,0.02", "rolling"),
    ("offset_com_sideways", "object.mass=0,0.08,0.3", "rolling"),
    ("offset_com_sideways", "object.com[1]=-0.01,0.002,0.02", "sliding"),
    ("offset_com_sideways", "gravity[1]=-20,-9.81,0", "rolling"),
    ("gravity_concave_redundant", "object.mass=0.07,0.08,0.09", "sliding"),  # balanced at 0.08 kg only
    ("rolling_tangential", "planar.fingers[*].contact.tangential_force=-0.5,0,0.5", "rolling"),  # unbalanced
    ("rolling_tangential unbalanced", "planar.fingers[*].contact.tangential_force=-0.5,0,0.5", "rolling"),
    ("two_joint_gravity", "planar.fingers[*].joints[*].stiffness=-1,5,50", "sliding"),
]


def _case(name: str):
    """A case of tests/analyzers/planar_cases.py; "<case> unbalanced": analyzed with allow_unbalanced."""
    if not name.endswith(" unbalanced"):
        return cases.load_case(name)
    d = cases.case_data(name.split()[0])
    d["analyses"] = {a: {"allow_unbalanced": True} for a in d["analyses"]}
    return cases.load_data(d)


@pytest.mark.parametrize("case,assignment,analyzer", SWEEPS)
def test_a_sweep_over_any_leaf_of_the_planar_model_is_vectorized_and_equals_point_by_point(
        case, assignment, analyzer, monkeypatch):
    spec = _case(case)
    fast, was_fast = _figures(spec, assignment, analyzer, True, monkeypatch)
    slow, was_slow = _figures(spec, assignment, analyzer, False, monkeypatch)
    assert (was_fast, was_slow) == (True, False)
    assert fast.verdict.tolist() == slow.verdict.tolist()
    assert fast.messages.tolist() == slow.messages.tolist()
    # the same kernels on a stack of P and on stacks of one: LAPACK may round the last bits
    # differently with the stack's layout
    if slow.eigenvalues is None:  # every point invalid
        assert np.isnan(fast.eigenvalues).all()
    else:
        np.testing.assert_allclose(fast.eigenvalues, slow.eigenvalues, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(fast.margin, slow.margin, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("assignment", ["planar.fingers[0].joints[0].transform[0].rz=0.5,0.52",
                                        "planar.fingers[1].contact.fingertip_frame[0].tx=-0.02,-0.021"])
def test_a_swept_frame_is_built_point_by_point_with_the_same_figures(assignment, monkeypatch):
    spec = load_spec("example1.yaml", text=EXAMPLE1)
    path, values = assignment.split("=")
    assert rolling.sweep(spec, {}, {path: np.array([float(v) for v in values.split(",")])}) is None
    hooked, was = _figures(spec, assignment, "rolling", True, monkeypatch)
    alone, _ = _figures(spec, assignment, "rolling", False, monkeypatch)
    assert not was
    assert hooked.verdict.tolist() == alone.verdict.tolist()
    np.testing.assert_array_equal(hooked.eigenvalues, alone.eigenvalues)


def test_the_batch_stacker_and_the_sweep_stack_the_same_inputs():
    """planar_result.stack_inputs of P one-point specs (a batch) equals that of one stacked spec."""
    from graspcli.analyzers import planar_result as pr

    d = cases.gravity_concave_redundant()
    text = cases.case_text(d)
    spec = load_spec("case.yaml", text=text)
    swept = {"planar.fingers[0].joints[2].mass": [0.01, 0.02], "planar.fingers[2].contact.kappa_object": [100.0, 90.0]}
    stacked, _ = pr.stack_inputs([build_stack(spec, {k: np.array(v) for k, v in swept.items()}).spec])
    batch, _ = pr.stack_inputs([_built(text, {k: v[p] for k, v in swept.items()}) for p in range(2)])
    for a, b in zip(stacked, batch, strict=True):
        for name in ("J", "B", "p_o", "kappa_o", "kappa_f", "w", "stiffness", "tau_g", "S_g", "tip_in_object"):
            np.testing.assert_allclose(np.broadcast_to(getattr(a, name), getattr(b, name).shape), getattr(b, name),
                                       rtol=1e-15, atol=0, err_msg=name)


def test_the_stacked_build_of_a_sweep_leaves_the_specs_data_alone():
    spec = load_spec("example1.yaml", text=EXAMPLE1)
    data = copy.deepcopy(spec.data)
    rolling.sweep(spec, {}, {"planar.fingers[0].joints[2].stiffness": np.array([1.0, 2.0])})
    assert spec.data == data
