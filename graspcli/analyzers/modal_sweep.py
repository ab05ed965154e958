"""``graspcli sweep`` of the ``modal`` analyzer: analyze()'s figures at P points as stacked arrays.

Spatial sources (joints, contacts, series): the spec's own builder builds the swept model once
with (P,) leaves (:func:`graspcli.spec.stack.build_stack`; the modal section is ``STACKABLE``):
joint and contact stiffness and damping, link masses, joint-space inertia, the object's mass and
inertia. Its checks give each point's rejection ("invalid", the builder's words), and K, C, I
come from the stacked model through the analyze path's model code
(:func:`~.modal_models.spatial_model`, :func:`~.modal_models.stack_systems`). The geometry (W,
J, G) is one for every point; a swept field the builder or the model code cannot take stacked
raises NotStackable and sweep.py evaluates point by point.

Source planar: the same build stacks the planar section's leaves (curvatures, contact forces,
joint gains and masses) and the object's mass and inertia, with both sections' checks; K, C, I
through the planar core (:func:`graspcli.analyzers.planar_result.judge_stack`), a breakdown per
point "failed".
"""

from __future__ import annotations


import numpy as np

from graspcli import kinematics as kin
from graspcli.analyzers import planar as pl
from graspcli.analyzers import stacked_sweep
from graspcli.figures import SweepFigures
from graspcli.analyzers import planar_result as pr
from graspcli.spec.stack import NotStackable
from graspcli.analyzers.modal_kernels import (
    DEFAULT_EIGEN_RTOL, DEFAULT_ROOT_RTOL, MARGIN_NAME, planar_damping, planar_link_inertia,
    planar_object_inertia, sweep_figures,
)
from graspcli.analyzers.modal_models import PLANAR_UNBALANCED, planar_options, spatial_model, stack_systems

SECTION = "modal"


def _spatial_figures(stack, options: dict) -> SweepFigures:
    """The figures of the spatial sources at the P points of ``stack`` (the spec built with its
    swept leaves stacked): I, C, K (P, 6, 6) of eqs. (27)–(37) by :func:`spatial_model`, the
    roots of eq. (49) by :func:`sweep_figures`; the builder's rejections "invalid"."""
    spec = stack.spec
    data = spatial_model(spec.sections[SECTION], spec)  # a singular K_q at a rejected point: point by point
    K, C, I = stack_systems([data], [stack.size])
    got = _figures(I, C, K, stack.rejections.text(), np.full(stack.size, ""), options)
    if got is None:
        raise NotStackable("the stacked eigen solve broke down")
    return got


def _figures(I, C, K, messages: np.ndarray, failures: np.ndarray, options: dict) -> SweepFigures | None:
    """SweepFigures of I q̈ + C q̇ + K q = 0 at P points: "invalid" where ``messages`` (the
    builder's rejection, "<field path>: <message>") is not "", "failed" where ``failures`` is;
    None when the stacked eigen solve breaks down."""
    invalid = messages != ""
    failed = ~invalid & (failures != "")
    got = sweep_figures(I, C, K, ~invalid & ~failed, options.get("eigen_rtol", DEFAULT_EIGEN_RTOL),
                        options.get("root_rtol", DEFAULT_ROOT_RTOL))
    if got is None:
        return None
    verdict, stable, margin, roots, why = got
    verdict = np.where(invalid, "invalid", np.where(failed, "failed", verdict)).astype(str)
    why = np.where(invalid, messages, np.where(failed, failures, why)).astype(str)
    return SweepFigures(verdict=verdict, stable=stable & ~invalid & ~failed, margin=margin, eigenvalues=roots,
                        margin_name=MARGIN_NAME, margin_units="1/s", eigen_units="1/s",
                        messages=why)


def _planar_figures(stack, options: dict) -> SweepFigures:
    """The figures of the planar source at the P points of ``stack`` (the spec built once with its
    swept leaves stacked: the planar section's — curvatures, forces, joint gains, masses — and the
    object's mass and inertia, with both sections' checks in the order a spec is built): I, C, K
    (P, 3, 3) as :func:`~.modal_models.planar_model` assembles them, through the planar core
    :func:`planar_result.judge_stack` (contact model, reduction, equilibrium; a singular internal
    stiffness U_tt "failed"). A swept link centre goes point by point (the link inertia takes one
    point's centres)."""
    spec, n_points = stack.spec, stack.size
    model, grasp, body = spec.sections[SECTION], spec.planar, spec.object
    if any(np.ndim(jt.com) > 1 for f in grasp.fingers for jt in f.joints):
        raise NotStackable("a swept link centre: the planar link inertia takes one point's centres")
    rej = stack.rejections
    failures = np.full(n_points, "", dtype=object)
    setup = pr.judge_stacked_spec(stack, planar_options(model), model.contact_model, PLANAR_UNBALANCED)
    for f, red in reversed(list(zip(grasp.fingers, setup.reds))):  # the first singular finger, as analyze says
        bad = ~np.all(np.isfinite(red.H), axis=(-2, -1))
        failures[bad] = (f"finger {f.name!r}: the internal {model.contact_model} stiffness U_tt "
                         "(eq. 33b / 45b) is singular")
    C = np.zeros((3, 3))
    I_f = np.zeros((3, 3))
    for finger, fi, red in zip(grasp.fingers, setup.inputs, setup.reds):
        D = red.dx_de[..., 5:, :]
        C = C + planar_damping(D, pl.stack_leaf([[jt.damping for jt in finger.joints]], (fi.n_joints,)))
        masses = pl.stack_leaf([[jt.mass for jt in finger.joints]], (fi.n_joints,))
        if model.finger_inertia and np.any(masses):
            frames = kin.chain_frames(finger.base, [jt.fixed for jt in finger.joints])
            coms = np.stack([jt.com for jt in finger.joints])
            I_f = I_f + planar_link_inertia(frames, masses, coms, fi.prismatic, D)
    I = planar_object_inertia(body.mass, body.inertia) + I_f
    got = _figures(I, C, setup.H, rej.text(), failures, options)
    if got is None:
        raise NotStackable("the stacked eigen solve broke down")
    return got


def _stack_figures(stack, options: dict) -> SweepFigures:
    """Vectorized figures over swept stiffness, damping, mass and inertia leaves, at the P points
    of ``stack`` (the spec built once with its swept leaves as (P,) arrays)."""
    if stack.spec.sections[SECTION].source == "planar":
        return _planar_figures(stack, options)
    return _spatial_figures(stack, options)


#: ``graspcli sweep``'s vectorized hook (None where the swept fields do not stack).
sweep = stacked_sweep(_stack_figures)
