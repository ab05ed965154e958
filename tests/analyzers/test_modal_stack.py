"""The modal analyzer on stacks of specs (graspcli/analyzers/__init__.py "Stacks of specs"):
``analyze_stack`` gives, spec for spec, exactly the tree (or the error) ``analyze`` gives the
spec alone — same arrays bit for bit, same dtypes, same attributes in the same order — while
solving the stack as one (definiteness, roots, pairs, classification, free response).

The stacks: the three spatial example specs of Sec. 12 (D–H fingers, the planned contacts, the
URDF hand) and the planar Example 1, each with its springs and dampers scaled, among them an
overdamped one (all roots real: numpy's eig gives real arrays for it alone, complex ones in a
stack with others), and one spec in the middle that fails inside the analyzer (a nearly
singular inertia tensor: NumericalError; an unbalanced planar grasp: SpecError at
planar.fingers).
"""

from __future__ import annotations

import copy

import numpy as np
import pytest
import yaml

from conftest import SPECS
from graspcli import pipeline
from graspcli.analyzers import modal
from graspcli.errors import NumericalError, SpecError
from graspcli.results import Array, Group
from graspcli.spec import load_spec

SPATIAL = ("modal_three_finger_cylinder", "modal_three_finger_cylinder_planned", "modal_urdf_three_finger_cylinder")
FACTORS = (1.0, 0.8, 1.17, 0.93, 1.3, 0.71)


def _scaled(doc: dict, factor: float) -> dict:
    """The spec with every joint's and finger's stiffness and damping times ``factor``."""
    d = copy.deepcopy(doc)

    def walk(node):
        if isinstance(node, dict):
            for k, v in node.items():
                if k in ("stiffness", "damping") and isinstance(v, (int, float)):
                    node[k] = v * factor
                else:
                    walk(v)
        elif isinstance(node, list):
            for v in node:
                walk(v)

    walk(d)
    return d


def _spec(doc: dict, name: str):
    return load_spec(str(SPECS / f"{name}.yaml"), text=yaml.safe_dump(doc, sort_keys=False))


def _doc(stem: str) -> dict:
    return yaml.safe_load((SPECS / f"{stem}.yaml").read_text())


def spatial_stack() -> list:
    """Varied spatial specs of one structure; index 4 fails (I nearly singular), 7 is overdamped."""
    specs = []
    for k, factor in enumerate(FACTORS):
        stem = SPATIAL[k % 3]
        specs.append(_spec(_scaled(_doc(stem), factor), f"{stem}-{k}"))
    bad = _doc(SPATIAL[0])
    eps = 1e-11  # passes the spec's check (eigenvalues > 0), not the analyzer's (rtol 1e-9 of the largest)
    bad["object"]["inertia"] = [[1e-4, 1e-4 * (1 - eps), 0], [1e-4 * (1 - eps), 1e-4, 0], [0, 0, 1e-4]]
    specs.insert(4, _spec(bad, "nearly-singular-inertia"))
    over = _doc(SPATIAL[0])
    for c in over["modal"]["contacts"]:
        c["finger"]["joint_defaults"]["damping"] = 50.0
    specs.insert(7, _spec(over, "overdamped"))
    return specs


def planar_stack() -> list:
    """Example 1's modal spec with scaled joint gains; index 2 is not in wrench equilibrium."""
    doc = _doc("modal_planar_example1")
    specs = [_spec(_scaled(doc, f), f"planar-{k}") for k, f in enumerate(FACTORS[:4])]
    bad = copy.deepcopy(doc)
    bad["planar"]["fingers"][0]["contact"]["normal_force"] = 12.0
    specs.insert(2, _spec(bad, "unbalanced"))
    return specs


def assert_same_tree(a: Group, b: Group, path: str = "") -> None:
    """Equal trees: the same groups, attributes (values, types, order) and arrays (dtype, shape,
    bits, units, labels, descriptions), children in the same order."""
    assert type(a) is type(b), path
    if isinstance(a, Array):
        assert a.data.dtype == b.data.dtype and a.data.shape == b.data.shape, path
        assert np.array_equal(a.data, b.data, equal_nan=a.data.dtype.kind in "fc"), path
        assert isinstance(a.units, str) == isinstance(b.units, str), path
        assert np.array_equal(a.units, b.units), path
        assert (a.description, a.labels, a.dims) == (b.description, b.labels, b.dims), path
        return
    assert a.description == b.description, path
    assert list(a.attrs) == list(b.attrs), path
    for k, v in a.attrs.items():
        w = b.attrs[k]
        assert type(v) is type(w), f"{path}@{k}"
        assert v == w or (isinstance(v, float) and np.isnan(v) and np.isnan(w)), f"{path}@{k}: {v!r} != {w!r}"
    assert list(a.children) == list(b.children), path
    for k in a.children:
        assert_same_tree(a.children[k], b.children[k], f"{path}/{k}")


def alone(spec):
    try:
        return modal.analyze(spec, {})
    except Exception as exc:  # noqa: BLE001 (the outcome compared)
        return exc


def assert_same_outcomes(stacked: list, specs: list) -> None:
    assert len(stacked) == len(specs)
    for spec, got in zip(specs, stacked):
        want = alone(spec)
        assert type(got) is type(want), (spec.name, got, want)
        if isinstance(want, Exception):
            assert str(got) == str(want) and got.path == want.path, spec.name
        else:
            assert_same_tree(got, want, spec.name)


@pytest.mark.parametrize("make", [spatial_stack, planar_stack], ids=["spatial", "planar"])
def test_each_spec_of_a_stack_gets_exactly_the_tree_or_error_analyze_gives_it_alone(make):
    specs = make()
    assert len({modal.stack_key(s) for s in specs}) == 1  # one stack
    assert_same_outcomes(modal.analyze_stack(specs, {}), specs)


def test_a_spec_failing_in_the_middle_gets_its_own_error_and_the_others_their_results():
    spatial, planar = modal.analyze_stack(spatial_stack(), {}), modal.analyze_stack(planar_stack(), {})
    assert [type(x).__name__ for x in spatial] == ["Group"] * 4 + ["NumericalError"] + ["Group"] * 3
    assert spatial[4].path == "object" and "positive semidefinite" in str(spatial[4])
    assert [type(x).__name__ for x in planar] == ["Group"] * 2 + ["SpecError"] + ["Group"] * 2
    assert planar[2].path == "planar.fingers" and "wrench equilibrium" in str(planar[2])
    # the overdamped spec keeps the real roots it has alone, next to complex ones
    assert spatial[7]["roots/eigenvalues"].data.dtype == np.float64
    assert spatial[0]["roots/eigenvalues"].data.dtype == np.complex128


def test_the_stack_is_solved_by_one_call_of_the_stacked_core(monkeypatch):
    calls = []
    core = modal.ordered_roots

    def counted(I, C, K, normalised=None):
        calls.append(I.shape[0])
        return core(I, C, K, normalised)

    monkeypatch.setattr(modal, "ordered_roots", counted)
    specs = [s for k, s in enumerate(spatial_stack()) if k not in (4, 7)]  # no failing, no all-real one
    modal.analyze_stack(specs, {})
    assert calls == [len(specs)]


def test_a_stack_that_breaks_as_a_whole_is_solved_again_spec_by_spec(monkeypatch):
    core = modal.ordered_roots

    def breaks_on_stacks(I, C, K, normalised=None):
        if I.shape[0] > 1:
            raise np.linalg.LinAlgError("Eigenvalues did not converge")
        return core(I, C, K, normalised)

    monkeypatch.setattr(modal, "ordered_roots", breaks_on_stacks)
    specs = spatial_stack()
    assert_same_outcomes(modal.analyze_stack(specs, {}), specs)


def test_analyze_many_gives_each_spec_what_pipeline_analyze_gives_it_with_the_error_located():
    specs = planar_stack()
    many = pipeline.analyze_many(specs, ("modal",))
    for spec, got in zip(specs, many):
        try:
            want = pipeline.analyze(spec, ("modal",))
        except SpecError as exc:
            assert isinstance(got, SpecError) and str(got) == str(exc)
            assert got.line is not None and (got.line, got.column) == (exc.line, exc.column)
        else:
            assert_same_tree(got["modal"], want["modal"], spec.name)


def test_stack_key_tells_apart_what_changes_the_arrays_shapes():
    cylinder = _doc(SPATIAL[0])
    keys = {modal.stack_key(_spec(_scaled(_doc(stem), 1.1), stem)) for stem in SPATIAL}
    assert len(keys) == 1
    fewer = copy.deepcopy(cylinder)
    fewer["modal"]["response"]["samples"] = 101
    two_joints = copy.deepcopy(cylinder)
    del two_joints["modal"]["contacts"][0]["finger"]["joints"][2]
    others = {modal.stack_key(_spec(d, "other")) for d in (fewer, two_joints, _doc("modal_planar_example1"))}
    assert len(others) == 3 and not keys & others


def test_systems_of_different_shapes_in_one_call_are_solved_apart():
    """analyze_stack does not rely on its caller's grouping: a planar and a spatial spec together."""
    specs = [planar_stack()[0], spatial_stack()[0], planar_stack()[1]]
    got = modal.analyze_stack(specs, {})
    assert_same_outcomes(got, specs)
    assert isinstance(modal.analyze_stack([specs[1]], {})[0], Group)
    with pytest.raises(NumericalError):
        modal.analyze(spatial_stack()[4], {})


def test_stacked_finger_jacobians_are_each_fingers_own_bit_for_bit():
    from graspcli.analyzers.modal_models import finger_jacobian, stacked_finger_jacobians

    for stems in (SPATIAL[:2], SPATIAL[2:]):  # D–H tables; a URDF hand's frames
        models = [_spec(_scaled(_doc(stems[k % len(stems)]), f), "j").sections["modal"] for k, f in enumerate(FACTORS)]
        got = stacked_finger_jacobians(models)
        assert got is not None
        for model, blocks in zip(models, got):
            for contact, J in zip(model.contacts, blocks):
                assert np.array_equal(J, finger_jacobian(contact.finger))
    mixed = [_spec(_doc(s), "j").sections["modal"] for s in (SPATIAL[0], SPATIAL[2])]
    assert stacked_finger_jacobians(mixed) is None  # a D–H finger beside given frames: one by one
