"""The modal section builder as the spatial sweep's stacked builder: each check it states reads the
same in the stacked build and in analyze, the stacked model at each point is the model of that
point's spec, and what the stacked model cannot take is swept point by point."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from graspcli import sweep
from graspcli.analyzers import modal
from graspcli.errors import SpecError
from graspcli.spec import load_spec
from graspcli.spec.build import spec_from_document
from graspcli.spec.load import parse_yaml
from graspcli.spec.stack import NotStackable, build_stack

from tests.conftest import SPECS, analyze_message
from tests.sweep import test_sweep_modal as sweep_modal  # its spec variants

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "analyzers"))
from modal_cases import cylinder_data  # noqa: E402  (helper module beside the analyzer tests)


def _dump(d: dict) -> str:
    d["modal"].pop("response", None)  # no sweep figure; keeps the point-by-point reference fast
    return yaml.safe_dump(d, sort_keys=False, allow_unicode=True)


def _cylinder() -> str:
    return _dump(yaml.safe_load((SPECS / "modal_three_finger_cylinder.yaml").read_text()))


def _series() -> str:
    # test_sweep_modal's series grasp with one contact's stiffness a full matrix
    d = yaml.safe_load(sweep_modal._series())
    d["modal"]["contacts"][1]["stiffness"] = [[800, 50, 0], [50, 900, 0], [0, 0, 1000]]
    return _dump(d)


def _contacts() -> str:
    d = yaml.safe_load(sweep_modal._contacts())
    for c in d["modal"]["contacts"]:
        c["stiffness"] = [[500, 20, 0], [20, 400, 0], [0, 0, 300]]
        c["damping"] = 0.5
    return _dump(d)


def _joint_inertia() -> str:
    d = cylinder_data()
    f = d["modal"]["contacts"][1]["finger"]
    f["joint_inertia"] = [[2e-4, 1e-5, 0], [1e-5, 1e-4, 0], [0, 0, 5e-5]]
    f["joint_damping"] = [[0.02, 0.001, 0], [0.001, 0.03, 0], [0, 0, 0.01]]
    for j in f["joints"]:
        j.pop("damping")
    return _dump(d)


def _hand_level() -> str:
    d = yaml.safe_load(sweep_modal._hand_level())
    d["modal"]["joint_inertia"] = [[1e-4 if i == j else 0 for j in range(9)] for i in range(9)]
    return _dump(d)


M = "modal."
CASES = {
    # spec, {field: (valid value, value that breaks the check)}
    "per-joint stiffness >= 0": (_cylinder(), {M + "contacts[0].finger.joints[1].stiffness": (5.0, -1.0)}),
    "joint_defaults damping >= 0": (_cylinder(), {M + "contacts[2].finger.joint_defaults.damping": (0.01, -0.5)}),
    "link mass >= 0": (_series(), {M + "contacts[1].finger.joints[0].mass": (0.1, -0.1)}),
    "series: joint stiffness > 0": (_series(), {M + "contacts[2].finger.joints[2].stiffness": (3.0, 0.0)}),
    "series: contact stiffness > 0": (_series(), {M + "contacts[0].stiffness[2]": (700.0, 0.0)}),
    "series: contact stiffness matrix definite": (_series(), {M + "contacts[1].stiffness[1][1]": (700.0, 1.0)}),
    "contact damping as a number >= 0": (_contacts(), {M + "contacts[2].damping": (0.2, -0.2)}),
    "finger damping matrix semidefinite": (_joint_inertia(), {M + "contacts[1].finger.joint_damping[2][2]": (0.05, -0.01)}),
    "finger joint inertia semidefinite": (_joint_inertia(), {M + "contacts[1].finger.joint_inertia[0][0]": (1e-4, -1e-4)}),
    "joint inertia beside link masses": (_joint_inertia(), {M + "contacts[1].finger.joints[2].mass": (0.0, 0.01)}),
    "hand-level stiffness entry >= 0": (_hand_level(), {M + "joint_stiffness[3]": (4.0, -4.0)}),
    "hand-level inertia semidefinite": (_hand_level(), {M + "joint_inertia[8][8]": (2e-4, -1e-4)}),
    "object mass > 0": (_cylinder(), {"object.mass": (0.3, 0.0)}),
    "object inertia definite": (_cylinder(), {"object.inertia[1][1]": (1e-4, -1e-4)}),
    "object inertia symmetric": (_cylinder(), {"object.inertia[0][1]": (0.0, 1e-5)}),
    "object inertia definite (both off-diagonal entries)": (
        _cylinder(), {"object.inertia[0][2]": (1e-5, 3e-4), "object.inertia[2][0]": (1e-5, 3e-4)}),
}


def _figures(text: str, fields: dict, vectorized: bool, monkeypatch):
    """The two points of ``fields`` (field → (valid, broken) value), by the hook or point by point."""
    spec = load_spec("case.yaml", text)
    axes = sweep.make_axes(spec, (), tuple(f"{f}={float(v[0])!r}" for f, v in fields.items()))
    pts = np.array([[v[0] for v in fields.values()], [v[1] for v in fields.values()]])
    with monkeypatch.context() as m:
        if not vectorized:
            m.delattr(modal, "sweep")
        figs, was = sweep.evaluate(spec, sweep.parse_yaml(spec.text, spec.source), "modal", axes, pts)
    assert was == vectorized
    return figs


def _analyze_message(text: str, fields: dict) -> str:
    """What analyze says of the spec with the broken values: "<field path>: <message>"."""
    return analyze_message(text, {f: bad for f, (_, bad) in fields.items()}, "modal")


@pytest.mark.parametrize("case", CASES)
def test_every_modal_check_reads_the_same_in_the_stacked_build_and_in_analyze(case, monkeypatch):
    text, fields = CASES[case]
    fast = _figures(text, fields, True, monkeypatch)
    slow = _figures(text, fields, False, monkeypatch)
    expected = _analyze_message(text, fields)
    assert list(fast.verdict) == list(slow.verdict)
    assert fast.verdict[0] != "invalid" and fast.verdict[1] == "invalid"
    assert fast.messages[1] == slow.messages[1] == expected
    assert fast.messages[0] == slow.messages[0] == ""
    np.testing.assert_allclose(fast.margin, slow.margin, rtol=1e-10, equal_nan=True)


def _point_spec(text: str, overrides: dict, i: int):
    doc = parse_yaml(text, "case.yaml")
    for path, values in overrides.items():
        sweep.set_value(doc.data, path, values[i])
    return spec_from_document(doc, "case.yaml", text)


def _leaves(x, prefix=""):
    """The array leaves of a model (dataclasses, tuples) by attribute path."""
    import dataclasses

    if dataclasses.is_dataclass(x):
        for f in dataclasses.fields(x):
            yield from _leaves(getattr(x, f.name), f"{prefix}.{f.name}")
    elif isinstance(x, tuple) and x and not isinstance(x[0], str):
        for k, v in enumerate(x):
            yield from _leaves(v, f"{prefix}[{k}]")
    elif isinstance(x, (np.ndarray, float, int)) and not isinstance(x, bool):
        yield prefix, np.asarray(x, float)


STACK_CASES = {
    "joint_defaults and a joint's own stiffness beside them": (_cylinder(), {
        M + "contacts[0].finger.joint_defaults.stiffness": [0.0, 3.0, 20.0],
        M + "contacts[0].finger.joints[2].stiffness": [1.0, 7.0, 2.5]}),
    "series: link masses, contact stiffness, a full damping diagonal entry": (_series(), {
        M + "contacts[1].finger.joints[0].mass": [0.0, 0.05, 0.2],
        M + "contacts[2].stiffness[0]": [100.0, 800.0, 5000.0],
        M + "contacts[0].damping[1][1]": [0.5, 2.0, 9.0]}),
    "a matrix written as its rows swept as one number": (_contacts(), {
        M + "contacts[1].stiffness": [10.0, 300.0, 900.0]}),
    "hand-level matrices, object mass and inertia": (_hand_level(), {
        M + "joint_stiffness[4]": [1.0, 14.0, 40.0], M + "joint_inertia[2][2]": [0.0, 1e-4, 1e-3],
        "object.mass": [0.1, 0.2, 0.4], "object.inertia[2][2]": [1e-4, 2e-4, 3e-4]}),
}


@pytest.mark.parametrize("case", STACK_CASES)
def test_the_stacked_model_at_each_point_is_the_model_of_that_point_s_spec(case):
    text, overrides = STACK_CASES[case]
    spec = load_spec("case.yaml", text)
    stack = build_stack(spec, {p: np.array(v) for p, v in overrides.items()})
    assert stack.size == 3 and stack.valid.all()
    got = dict(_leaves(stack.spec.sections["modal"], "modal"))
    got.update(_leaves(stack.spec.object, "object"))
    data = modal.spatial_model(stack.spec.sections["modal"], stack.spec)
    K, C, I = modal.stack_systems([data], [3])
    for i in range(3):
        one = _point_spec(text, overrides, i)
        want = dict(_leaves(one.sections["modal"], "modal"))
        want.update(_leaves(one.object, "object"))
        assert set(got) == set(want)
        for name, leaf in want.items():
            # the builder's own numbers at that point, bit for bit (a leaf no swept field enters
            # keeps its one-spec shape)
            stacked = got[name][i] if got[name].shape == (3,) + leaf.shape else got[name]
            np.testing.assert_array_equal(stacked, leaf, err_msg=name)
        ref = modal.spatial_model(one.sections["modal"], one)
        # K, C, I from stacked matmuls: equal to round-off of the stacked BLAS calls
        for M_, name in ((K, "K"), (C, "C"), (I, "I")):
            np.testing.assert_allclose(M_[i], ref[name], rtol=1e-12, atol=1e-12 * np.abs(ref[name]).max(),
                                       err_msg=name)


@pytest.mark.parametrize("text, path", [
    (_cylinder(), "modal.contacts[1].position[2]"),  # W and the finger's base change
    (_cylinder(), "modal.contacts[0].finger.base_orientation[0].ry"),
    (_cylinder(), "modal.contacts[2].finger.joints[0].a"),
    (_series(), "modal.contacts[0].finger.joints[1].com[0]"),  # link centroid: M_θ's geometry
    (_series(), "modal.contacts[0].finger.joints[1].inertia[0][0]"),  # link tensor
    (_contacts(), "modal.contacts[0].stiffness[0][1]"),  # off-diagonal entry
    (_cylinder(), "modal.reach_tolerance"),
])
def test_a_field_the_stacked_model_cannot_take_is_swept_point_by_point_with_the_same_figures(text, path,
                                                                                              monkeypatch):
    spec = load_spec("case.yaml", text)
    doc = parse_yaml(spec.text, spec.source)
    value = _get(doc.data, path)
    values = [value, value * 1.001 + 1e-9]
    with pytest.raises(NotStackable):
        build_stack(spec, {path: np.array(values)})
    axes = sweep.make_axes(spec, (), (f"{path}=" + ",".join(repr(v) for v in values),))
    pts = axes[0].values[:, None]
    fast, was = sweep.evaluate(spec, doc, "modal", axes, pts)
    assert not was
    monkeypatch.delattr(modal, "sweep")
    slow, _ = sweep.evaluate(spec, doc, "modal", axes, pts)
    np.testing.assert_array_equal(fast.verdict, slow.verdict)
    np.testing.assert_array_equal(fast.margin, slow.margin)


def _get(data, path) -> float:
    """The number at ``path`` as the spec writes it (0 where it leaves the field out)."""
    from graspcli.spec.expr import parse_quantity
    from graspcli.spec.paths import parse_path

    node = data
    for part in parse_path(path):
        try:
            node = node[part]
        except (KeyError, IndexError):
            return 0.0
    return float(parse_quantity(node, sweep.unit_kind(path)))


def _with_closure() -> str:
    # the cylinder with a closure section of its own contacts (a section built one spec at a time)
    d = yaml.safe_load(_cylinder())
    r = 0.03
    points = []
    for c, a in zip(d["modal"]["contacts"], (-90.0, 30.0, 150.0)):
        t = np.radians(a)
        p = [float(-r * np.cos(t)), 0.0, float(r * np.sin(t))]
        points.append({"name": c["name"], "position": p, "normal": [-v / r for v in p]})
    d["contacts"] = {"dimension": "spatial", "model": "point", "mu": 0.5, "points": points}
    d["analyses"] = {"modal": {}}
    return yaml.safe_dump(d, sort_keys=False)


def test_a_swept_object_goes_point_by_point_when_another_section_is_built_one_spec_at_a_time(monkeypatch):
    from graspcli.spec import closure

    text = _with_closure()
    spec = load_spec("case.yaml", text)
    assert set(spec.sections) == {"modal", "contacts"}
    doc = parse_yaml(spec.text, spec.source)
    for stackable in (False, True):  # every section is stackable today: a section that is not, made up
        monkeypatch.setattr(closure, "STACKABLE", stackable)
        for field in ("object.mass=0.1,0.2,0.3", "gravity[2]=-9.81,0,9.81"):
            axes = sweep.make_axes(spec, (), (field,))
            fast, was = sweep.evaluate(spec, doc, "modal", axes, axes[0].values[:, None])
            assert was == stackable
    # without the other section the same fields are stacked
    alone = load_spec("case.yaml", _cylinder())
    for field in ("object.mass=0.1,0.2,0.3", "gravity[2]=-9.81,0,9.81"):
        axes = sweep.make_axes(alone, (), (field,))
        doc = parse_yaml(alone.text, alone.source)
        fast, was = sweep.evaluate(alone, doc, "modal", axes, axes[0].values[:, None])
        assert was
        with monkeypatch.context() as m:
            m.delattr(modal, "sweep")
            slow, _ = sweep.evaluate(alone, doc, "modal", axes, axes[0].values[:, None])
        np.testing.assert_array_equal(fast.verdict, slow.verdict)
        np.testing.assert_allclose(fast.margin, slow.margin, rtol=1e-10)


def test_a_urdf_hand_spec_stacks_the_object_and_sweeps_the_hand_s_gains_point_by_point(monkeypatch):
    spec = load_spec(str(SPECS / "modal_urdf_three_finger_cylinder.yaml"))
    doc = parse_yaml(spec.text, spec.source)
    for field, stacked in (("object.mass=0,0.2,0.5", True), ("hand.joint_defaults.stiffness=5,10", False)):
        axes = sweep.make_axes(spec, (), (field,))
        pts = axes[0].values[:, None]
        fast, was = sweep.evaluate(spec, doc, "modal", axes, pts)
        assert was == stacked
        with monkeypatch.context() as m:
            m.delattr(modal, "sweep")
            slow, _ = sweep.evaluate(spec, doc, "modal", axes, pts)
        np.testing.assert_array_equal(fast.verdict, slow.verdict)
        np.testing.assert_array_equal(fast.messages, slow.messages)
        np.testing.assert_allclose(fast.margin, slow.margin, rtol=1e-10, equal_nan=True)


def test_a_singular_matrix_at_a_rejected_point_sends_the_sweep_point_by_point(monkeypatch):
    # series: a full finger K_q is solved for the whole stack; singular at one (rejected) point,
    # the solve breaks down for all, and the points go one by one with their own outcomes
    d = yaml.safe_load(_series())
    f = d["modal"]["contacts"][0]["finger"]
    for j in f["joints"]:
        j.pop("stiffness")
    f["joint_stiffness"] = [[10, 1, 0], [1, 10, 0], [0, 0, 10]]
    text = yaml.safe_dump(d)
    fields = {M + "contacts[0].finger.joint_stiffness[2][2]": (10.0, 0.0)}
    slow = _figures(text, fields, False, monkeypatch)
    assert slow.verdict[0] != "invalid" and slow.verdict[1] == "invalid"
    assert slow.messages[1] == _analyze_message(text, fields)
    spec = load_spec("case.yaml", text)
    assert modal.sweep(spec, {}, {p: np.array(v) for p, v in fields.items()}) is None


def test_the_planar_source_s_object_checks_are_stated_on_stacks_too():
    # the modal section of a planar-source spec built by another analyzer's stacked build (the
    # object swept): the mass and the moment of inertia checked per point, in analyze's words
    from graspcli.spec import modal as modal_spec
    from graspcli.spec.load import Document
    from graspcli.spec.model import ObjectBody
    from graspcli.spec.stack import StackBuilder

    text = (SPECS / "modal_planar_example1.yaml").read_text()
    spec = load_spec("case.yaml", text)
    overrides = {"object.mass": np.array([0.05, 0.0, 0.1]), "object.inertia": np.array([2e-5, 1e-5, 0.0])}
    b = StackBuilder(Document(data=spec.data, positions=dict(spec.positions)), spec.source, overrides)
    b.section = modal_spec
    body = ObjectBody(mass=overrides["object.mass"], inertia=overrides["object.inertia"], com=None)
    model = modal_spec.build(b, spec.data["modal"], "modal", {"gravity": spec.gravity, "object": body, "hand": None})
    assert model.source == "planar"
    got = b.rejections.text().tolist()
    want = [""]
    for i in (1, 2):
        doc = parse_yaml(text, "case.yaml")
        for path, values in overrides.items():
            sweep.set_value(doc.data, path, values[i])
        with pytest.raises(SpecError) as exc:
            spec_from_document(doc, "case.yaml", text)
        want.append(f"{exc.value.path}: {exc.value.message}")
    assert got == want and "mass > 0" in got[1] and "got 0 kg·m²" in got[2]


def test_a_swept_analyzer_option_the_spec_writes_goes_point_by_point(monkeypatch):
    # the stacked build reads it as (P,) values, the hook is handed the spec's one value
    text = _cylinder().replace("modal: {}", "modal: {root_rtol: 1.0e-7}")
    spec = load_spec("case.yaml", text)
    assert spec.analyses["modal"] == {"root_rtol": 1e-7}
    doc = parse_yaml(spec.text, spec.source)
    axes = sweep.make_axes(spec, ("analyses.modal.root_rtol=1e-9:0.5:3",))
    fast, was = sweep.evaluate(spec, doc, "modal", axes, axes[0].values[:, None])
    assert not was
    monkeypatch.delattr(modal, "sweep")
    slow, _ = sweep.evaluate(spec, doc, "modal", axes, axes[0].values[:, None])
    np.testing.assert_array_equal(fast.verdict, slow.verdict)
    assert fast.verdict[0] == "asymptotically stable" and fast.verdict[2].startswith("marginally stable")
