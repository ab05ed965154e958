"""The contact-dynamics section builder as the stacked builder of a sweep: the stacked model at
each point is the model built from that point's spec, each point's rejection is the SpecError
analyze raises for it, the batch and the sweep stack through one stacker, and what the stacked
build does not take (the contact geometry, a shape's surface, the analyzer's options) falls back
to the point-by-point path."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from graspcli import sweep
from graspcli.analyzers import contact_dynamics as cd
from graspcli.errors import SpecError
from graspcli.spec import load_spec
from graspcli.spec.build import spec_from_document
from graspcli.spec.load import parse_yaml
from graspcli.spec.leaves import full
from graspcli.spec.stack import NotStackable, build_stack

from test_sweep_checks import CD_CASES
from test_sweep_contact_dynamics import CASES, EXAMPLE5, EXAMPLE6, assert_same_figures, grid, shape_once

NAME = "contact-dynamics"
SECTION = "contact_dynamics"


def overrides_of(text: str, assignments) -> tuple:
    """(spec, overrides {concrete path: (P,) values}) of the full grid over ``assignments``."""
    spec, _, axes, points = grid(text, assignments)
    return spec, {t: points[:, k] for k, a in enumerate(axes) for t in a.targets}


def point_spec(spec, overrides: dict, i: int):
    """The spec of point ``i`` as the point-by-point path builds it (the values set in the document)."""
    doc = parse_yaml(spec.text, spec.source)
    for path, values in overrides.items():
        sweep.set_value(doc.data, path, float(values[i]))
    return spec_from_document(doc, spec.source, spec.text)


def rejection_texts(stack, overrides: dict) -> np.ndarray:
    """Each point's rejection as a sweep records it: the schema's bounds first (validation comes
    before the builder in the point-by-point path), then the builder's checks."""
    schema = sweep.schema_bounds(overrides)
    return np.where(schema.valid, stack.rejections.text(), schema.text())


def model_leaves(grasp, P: int | None = None, i: int = 0) -> dict:
    """The numeric leaves of a section model (of point ``i`` of a stack of ``P``)."""
    pick = (lambda v, shape: np.asarray(v, float)) if P is None else (lambda v, shape: full(v, P, shape)[i])
    out = {"inertia": pick(grasp.inertia, (3, 3)), "center_of_mass": pick(grasp.center_of_mass, (3,))}
    for j, c in enumerate(grasp.contacts):
        for attr, shape in (("K_object", (2, 2)), ("K_finger", (2, 2)), ("force", (3,)),
                            ("rolling_resistance", ()), ("frame", (3, 3)), ("position", (3,))):
            out[f"contacts[{j}].{attr}"] = pick(getattr(c, attr), shape)
    return out


@pytest.mark.parametrize("case", CASES)
def test_the_stacked_model_at_each_point_is_the_model_of_that_point_s_spec(case):
    text, assignments, _ = CASES[case]
    spec, overrides = overrides_of(text, assignments)
    with np.errstate(all="ignore"):  # rejected points compute what is discarded
        stack = build_stack(spec, overrides)
    P = stack.size
    texts = rejection_texts(stack, overrides)
    for i in range(P):
        try:
            one = point_spec(spec, overrides, i)
        except SpecError as exc:  # the builder rejects the point: the stack says the same, word for word
            assert texts[i] == f"{exc.path}: {exc.message}"
            continue
        assert texts[i] == ""
        got, expected = model_leaves(stack.spec.sections[SECTION], P, i), model_leaves(one.sections[SECTION])
        for key in expected:
            # bit for bit: the builder computes the stack with the one spec's formulas
            np.testing.assert_array_equal(got[key], expected[key], err_msg=f"{case}: {key}")


@pytest.mark.parametrize("case", CD_CASES)
def test_every_check_of_the_section_reads_the_same_in_the_stacked_build_and_in_the_spec_build(case):
    text, fields = CD_CASES[case]
    spec = load_spec("case.yaml", text)
    overrides = {f"{SECTION}.{f}": np.array(v, float) for f, v in fields.items()}
    with np.errstate(all="ignore"):
        stack = build_stack(spec, overrides)
    doc = parse_yaml(text, "case.yaml")
    for path, values in overrides.items():
        sweep.set_value(doc.data, path, float(values[1]))
    try:
        spec_from_document(doc, "case.yaml", text)
        expected = ""  # the section accepts it: analyze's own check (the equilibrium) rejects it
    except SpecError as exc:
        expected = f"{exc.path}: {exc.message}"
    assert rejection_texts(stack, overrides).tolist() == ["", expected]


def test_the_batch_and_the_sweep_stack_through_one_stacker():
    """stacked_grasp of the one stacked model equals stacked_grasp of the P models built one by one."""
    text, assignments, _ = CASES["principal fingertip"]
    spec, overrides = overrides_of(text, assignments)
    with np.errstate(all="ignore"):
        stack = build_stack(spec, overrides)
    ok = np.flatnonzero(stack.valid)
    swept = cd.stacked_grasp([stack.spec.sections[SECTION]], [stack.size], stack.rejections.text().astype(object))
    batch = cd.stacked_grasp([point_spec(spec, overrides, i).sections[SECTION] for i in ok])
    for attr in ("K_object", "K_finger", "force", "rolling_resistance", "center_of_mass", "inertia"):
        np.testing.assert_allclose(getattr(swept, attr)[ok], getattr(batch, attr), rtol=1e-12, err_msg=attr)
    # one geometry for the whole sweep, one per spec in a batch
    assert swept.frames.shape == (1, 2, 3, 3) and batch.frames.shape == (len(ok), 2, 3, 3)
    np.testing.assert_array_equal(np.broadcast_to(swept.frames, batch.frames.shape), batch.frames)
    # a rejected point carries a valid point's values: every kernel stays defined
    bad = np.flatnonzero(~stack.valid)
    assert bad.size and np.all(np.isfinite(swept.K_finger[bad])) and list(swept.messages[bad]) != [""] * bad.size


def with_object(text: str, **obj) -> str:
    """Example 6 taking its mass (box inertia without its own mass) or its inertia from ``object``."""
    data = yaml.safe_load(text)
    data["object"] = obj
    section = data[SECTION]
    if "inertia" in obj:
        del section["inertia"]
    else:
        del section["inertia"]["mass"]
    return yaml.safe_dump(data, sort_keys=False)


def with_object_frame_forces(text: str) -> str:
    """Example 6 with each push given in object-frame components (force_object)."""
    data = yaml.safe_load(text)
    for contact, sign in zip(data[SECTION]["contacts"], (1.0, -1.0)):
        del contact["normal_force"]
        contact["force_object"] = [-4.0 * sign, 0.0, 0.0]
    return yaml.safe_dump(data, sort_keys=False)


NEWLY_STACKED = {
    # fields the common part builds, entering the section's model
    "object.mass in a solid's inertia": (with_object(EXAMPLE6, mass=0.1), "object.mass=-0.1,0,0.05,0.1,0.4",
                                         {"stable", "invalid"}),
    "object.inertia": (with_object(EXAMPLE6, inertia=[4.2e-5, 4.2e-5, 4.2e-5]), "object.inertia[1]=-1e-5,0,4.2e-5,1e-4",
                       {"stable", "invalid"}),
    "object.com as the centre of mass": (with_object(EXAMPLE6, mass=0.1, com=[0, 0, 0]), "object.com[0]=-0.01,0,0.01",
                                         {"stable"}),
    # the mass of the section's shape enters the inertia only
    "shape mass": (shape_once(EXAMPLE5), "shape.mass=0.05,0.2,1", {"stable"}),
    # fields the spec leaves out: set at every point, as the point-by-point path sets them
    # turned into the contact frame on the stack (F = Rᵀ F_o); +1 pulls, -5 unbalances
    "a force in object-frame components": (with_object_frame_forces(EXAMPLE6), "contacts[0].force_object[0]=-4,-5,1",
                                           {"stable", "invalid"}),
    "a contact's own rolling resistance": (EXAMPLE6, "contacts[0].rolling_resistance=-0.001,0,0.003",
                                           {"stable", "invalid"}),
}


@pytest.mark.parametrize("case", NEWLY_STACKED)
def test_object_fields_and_fields_the_spec_leaves_out_are_stacked_with_the_point_by_point_figures(case, monkeypatch):
    text, assignment, verdicts = NEWLY_STACKED[case]
    spec = load_spec("case.yaml", text)
    axes = sweep.make_axes(spec, (), (assignment,))
    doc = parse_yaml(text, "case.yaml")
    points = axes[0].values[:, None]
    fast, vectorized = sweep.evaluate(spec, doc, NAME, axes, points)
    with monkeypatch.context() as m:
        m.delattr(cd, "sweep")
        slow, per_point = sweep.evaluate(spec, doc, NAME, axes, points)
    assert vectorized and not per_point
    assert_same_figures(fast, slow)
    np.testing.assert_array_equal(fast.messages, slow.messages)
    assert set(fast.verdict) == verdicts


FALLS_BACK = {
    # the contact geometry: frames, R0 and the structural zeros, built one spec at a time
    "position": (EXAMPLE6, "contacts[0].position[1]=-0.001,0,0.001"),
    "normal": (EXAMPLE6, "contacts[1].normal[2]=-0.001,0,0.001"),
    "tangent": (EXAMPLE6, "contacts[0].tangent[2]=-0.001,0,0.001"),
    # the surface of a shape given once gives the contacts' curvatures
    "shape surface": (shape_once(EXAMPLE5), "shape.ellipsoid[2]=0.045,0.05,0.06"),
    # an analyzer option is one number for the whole stacked evaluation
    "analyzer option": (EXAMPLE6, "analyses.contact-dynamics.stability_rtol=1e-9,1e-3"),
}


@pytest.mark.parametrize("case", FALLS_BACK)
def test_a_swept_field_the_stacked_core_does_not_take_falls_back_with_the_per_spec_figures(case):
    text, assignment = FALLS_BACK[case]
    spec = load_spec("case.yaml", text)
    axes = sweep.make_axes(spec, (), (assignment,))
    targets = {t: axes[0].values for t in axes[0].targets}
    if not assignment.startswith("analyses."):  # the builder says so; an option, the figures function
        with pytest.raises(NotStackable):
            build_stack(spec, targets)
    assert cd.sweep(spec, {}, targets) is None
    figs, vectorized = sweep.evaluate(spec, parse_yaml(text, "case.yaml"), NAME, axes, axes[0].values[:, None])
    assert not vectorized
    for i, value in enumerate(axes[0].values):
        try:
            one = point_spec(spec, {t: axes[0].values for t in axes[0].targets}, i)
            group = cd.analyze(one, dict(one.analyses.get(NAME, {})))
        except SpecError as exc:
            assert figs.verdict[i] == "invalid" and figs.messages[i] == f"{exc.path}: {exc.message}"
            continue
        assert figs.verdict[i] == group.attrs["verdict"]
        assert figs.margin[i] == pytest.approx(group.attrs["margin"], rel=1e-12)


def test_a_stack_with_every_point_rejected_is_all_invalid_with_the_builder_s_messages():
    spec = load_spec("e6.yaml", text=EXAMPLE6)
    R = np.array([-0.01, 0.0])
    figs = cd.sweep(spec, {}, {f"{SECTION}.contacts[{i}].finger_curvature.sphere": R for i in (0, 1)})
    assert list(figs.verdict) == ["invalid", "invalid"] and not figs.stable.any()
    assert np.all(np.isnan(figs.margin)) and figs.eigenvalues.shape == (2, 8) and np.all(np.isnan(figs.eigenvalues))
    assert "positive definite" in figs.messages[0]
    assert figs.messages[1] == (f"{SECTION}.contacts[0].finger_curvature.sphere: the radius must be nonzero "
                                "(use 'flat' for a plane)")
