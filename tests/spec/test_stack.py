"""The spec builder run once on swept leaves (graspcli.spec.stack): the stacked model at each
point is the model of that point's spec, each point's rejection is what the builder raises for
that point's spec, and fields the stacked build cannot take say so (NotStackable)."""

from __future__ import annotations

import copy
import dataclasses
import math

import numpy as np
import pytest

from graspcli import sweep
from graspcli.errors import SpecError
from graspcli.spec import load_spec
from graspcli.spec.build import Builder, spec_from_document
from graspcli.spec.load import Document, parse_yaml
from graspcli.spec.stack import NotStackable, build_stack

from tests.conftest import SPECS

CONE = "gravity_spring_cone.yaml"  # contacts (r, alpha), forces in the spring frame, solve_delta_z
ALWAYS = "gravity_spring_always_stable.yaml"  # contacts and COG as points, displacements, gravity given


def _spec(name: str, text: str | None = None):
    return load_spec(str(SPECS / name), text if text is not None else (SPECS / name).read_text())


def _point_spec(spec, overrides: dict, i: int):
    """The spec of point ``i``: the document with the point's values set, built by the plain builder."""
    data = copy.deepcopy(dict(spec.data))
    for path, values in overrides.items():
        sweep.set_value(data, path, float(values[i]))
    return spec_from_document(Document(data=data, positions=dict(spec.positions)), spec.source, spec.text)


def _leaves(model):
    """Every leaf of a (possibly stacked) dataclass model at point ``i``, by attribute path."""
    out = {}

    def walk(node, path):
        if dataclasses.is_dataclass(node):
            for f in dataclasses.fields(node):
                walk(getattr(node, f.name), f"{path}.{f.name}")
        elif isinstance(node, tuple):
            for j, item in enumerate(node):
                walk(item, f"{path}[{j}]")
        else:
            out[path] = node
    walk(model, "")
    return out


def _at(leaf, i: int, single):
    """A stacked leaf at point i: with the leading axis where it has one more than the one-spec leaf."""
    leaf = np.asarray(leaf)
    return leaf[i] if leaf.ndim == np.ndim(single) + 1 else leaf


GS_FIELDS = {
    CONE: {"gravity_spring.fingers[0].stiffness[0]": (400, 1200), "gravity_spring.fingers[1].stiffness[2]": (300, 3000),
           "gravity_spring.fingers[2].force[0]": (-8, -2), "gravity_spring.fingers[1].contact.r": (0.01, 0.2),
           "gravity_spring.fingers[0].contact.alpha": (-0.3, 0.3), "gravity_spring.cog.beta": (0.0, math.pi),
           "gravity_spring.cog.alpha": (-1, 1), "gravity_spring.cog.r": (0.01, 0.3), "object.mass": (0.5, 8)},
    ALWAYS: {"gravity_spring.fingers[0].contact.point[1]": (-0.02, 0.02), "gravity_spring.fingers[3].displacement[0]":
             (0.001, 0.01), "gravity_spring.cog.point[2]": (-0.1, 0.1), "gravity_spring.cog.point[0]": (-0.01, 0.01),
             "gravity[2]": (-12, -5), "gravity_spring.fingers[2].stiffness[1]": (100, 900)},
}


@pytest.mark.parametrize("name", GS_FIELDS)
def test_the_stacked_gravity_spring_model_at_each_point_is_that_point_s_model_to_the_bit(name):
    spec = _spec(name)
    rng = np.random.default_rng(11)
    n = 7
    overrides = {p: rng.uniform(lo, hi, n) for p, (lo, hi) in GS_FIELDS[name].items()}
    stack = build_stack(spec, overrides)
    assert stack.size == n and stack.valid.all()
    stacked = _leaves(stack.spec.sections["gravity_spring"])
    for i in range(n):
        single = _leaves(_point_spec(spec, overrides, i).sections["gravity_spring"])
        assert single.keys() == stacked.keys()
        for path, value in single.items():
            if isinstance(value, (str, bool)) or value is None:
                assert stacked[path] == value, path
            else:
                np.testing.assert_array_equal(_at(stacked[path], i, value), value, err_msg=f"{path} at point {i}")


GS_BROKEN = {
    # spec, field, a valid value, a value that breaks one of the section's checks
    "contact at C": (ALWAYS, {"gravity_spring.fingers[0].contact.point[0]": (0.05, 0.0)}),
    "COG at C": (ALWAYS, {"gravity_spring.cog.point[2]": (0.05, 0.0)}),
    "beta outside [0, pi]": (CONE, {"gravity_spring.cog.beta": (2.0, 4.0)}),
    "mass not positive": (CONE, {"object.mass": (4.0, -1.0)}),
    "stiffness not positive": (CONE, {"gravity_spring.fingers[1].stiffness[1]": (300.0, -3.0)}),
    "r not positive": (CONE, {"gravity_spring.fingers[1].contact.r": (0.05, 0.0)}),
    "gravity not vertical": (ALWAYS, {"gravity[1]": (0.0, 0.5)}),
    "gravity upward": (ALWAYS, {"gravity[2]": (-9.81, 9.81)}),
    "collinear contacts": (CONE, {"gravity_spring.fingers[1].contact.alpha": (2.0, math.pi),
                                  "gravity_spring.fingers[2].contact.alpha": (4.0, math.pi)}),
    "not a finite number": (CONE, {"gravity_spring.cog.alpha": (0.5, math.inf)}),
}


@pytest.mark.parametrize("case", GS_BROKEN)
def test_each_point_s_rejection_is_what_the_builder_raises_for_that_point_s_spec(case):
    name, fields = GS_BROKEN[case]
    spec = _spec(name)
    overrides = {p: np.array(v, float) for p, v in fields.items()}
    stack = build_stack(spec, overrides)
    assert stack.valid.tolist() == [True, False]
    with pytest.raises(SpecError) as got:
        _point_spec(spec, overrides, 1)
    assert stack.rejections.text()[1] == f"{got.value.path}: {got.value.message}"
    assert stack.rejections.text()[0] == ""


@pytest.mark.parametrize("name, path, why", [
    (CONE, "gravity_spring.fingers[0].contact.point[0]", "no such field"),  # the contact is given as (r, alpha)
    (ALWAYS, "gravity_spring.cog.r", "or as point, not both"),  # a COG given as a point, and r created
    (CONE, "gravity_spring.fingers[0].force[2]", "no such field"),  # a 2-item force
    ("closure_urdf_three_finger_cylinder.yaml", "hand.joint_values.a_j2", "one spec at a time"),  # the URDF hand
])
def test_fields_the_stacked_build_cannot_take_raise_not_stackable(name, path, why):
    with pytest.raises(NotStackable, match=why):
        build_stack(_spec(name), {path: np.array([1.0, 2.0])})


def test_a_swept_option_is_not_stacked():
    text = (SPECS / CONE).read_text().replace("sweep_points: 181", "sweep_points: 181\n    eigen_rtol: 1e-9")
    with pytest.raises(NotStackable, match="one spec at a time"):
        build_stack(_spec(CONE, text), {"analyses.gravity-spring.eigen_rtol": np.array([1e-9, 1e-6])})


def test_a_one_spec_check_raises_at_its_path_with_the_first_failing_value():
    b = Builder(parse_yaml("name: x\n", "x.yaml"), "x.yaml")
    values = np.array([1.0, -2.0, -3.0])
    b.check(values[:1] > 0, "a.b", "never raised")
    with pytest.raises(SpecError) as got:
        b.check(values > 0, "a.b[1]", lambda i: f"must be > 0, got {values[i]:g}")
    assert (got.value.path, got.value.message) == ("a.b[1]", "must be > 0, got -2")
