"""``graspcli sweep`` of the ``modal`` analyzer: analyze()'s figures at P points as stacked arrays.

Spatial sources (joints, contacts, series): the spec's own builder builds the swept model once
with (P,) leaves (:func:`graspcli.spec.stack.build_stack`; the modal section is ``STACKABLE``):
joint and contact stiffness and damping, link masses, joint-space inertia, the object's mass and
inertia. Its checks give each point's rejection ("invalid", the builder's words), and K, C, I
come from the stacked model through the analyze path's model code
(:func:`~.modal_models.spatial_model`, :func:`~.modal_models.stack_systems`). The geometry (W,
J, G) is one for every point; a swept field the builder or the model code cannot take stacked
raises NotStackable and sweep.py evaluates point by point.

Source planar: the planar section's curvatures, contact forces and joint gains through
:func:`graspcli.analyzers.planar_sweep.batched_inputs`, the modal and planar checks restated per
point, a breakdown per point "failed". Any other field returns None.
"""

from __future__ import annotations

import dataclasses
import functools
import re

import numpy as np

from graspcli import kinematics as kin
from graspcli.analyzers import planar as pl
from graspcli.analyzers import stacked_sweep
from graspcli.analyzers.planar_sweep import batched_inputs
from graspcli.figures import SweepFigures
from graspcli.analyzers import planar_result as pr
from graspcli.errors import NumericalError
from graspcli.spec import modal as modal_spec
from graspcli.spec import planar as planar_spec
from graspcli.spec.checks import Rejections, bound_message
from graspcli.spec.load import parse_yaml
from graspcli.spec.stack import NotStackable
from graspcli.analyzers.modal_kernels import (
    DEFAULT_EIGEN_RTOL, DEFAULT_ROOT_RTOL, MARGIN_NAME, planar_damping, planar_link_inertia,
    planar_object_inertia, sweep_figures,
)
from graspcli.analyzers.modal_models import spatial_model, stack_systems

SECTION = "modal"


def sweep(spec, options: dict, overrides: dict):
    """Vectorized figures over swept stiffness, damping, mass and inertia leaves (None:
    evaluate point by point). ``overrides`` maps concrete field paths to (P,) values."""
    if spec.sections[SECTION].source == "planar":
        return _planar_sweep(spec, options, overrides)
    return _spatial_sweep(spec, options, overrides)


def _spatial_figures(stack, options: dict) -> SweepFigures:
    """The figures of the spatial sources at the P points of ``stack`` (the spec built with its
    swept leaves stacked): I, C, K (P, 6, 6) of eqs. (27)–(37) by :func:`spatial_model`, the
    roots of eq. (49) by :func:`sweep_figures`; the builder's rejections "invalid"."""
    spec = stack.spec
    try:
        data = spatial_model(spec.sections[SECTION], spec)
    except (NumericalError, np.linalg.LinAlgError) as exc:  # a breakdown (a singular K_q at a rejected
        raise NotStackable(str(exc)) from None  # point) the stacked model code does not localise to points
    K, C, I = stack_systems([data], [stack.size])
    got = _figures(I, C, K, stack.rejections.text(), np.full(stack.size, ""), options)
    if got is None:
        raise NotStackable("the stacked eigen solve broke down")
    return got


_spatial_sweep = stacked_sweep(_spatial_figures)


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


def _planar_sweep(spec, options: dict, overrides: dict):
    """The planar source's figures (None: evaluate point by point)."""
    model = spec.sections[SECTION]
    n_points = len(next(iter(overrides.values())))
    overrides = {path: np.asarray(v, float) for path, v in overrides.items()}
    if any(path.startswith("object.") for path in overrides) and not set(spec.sections) <= {SECTION, "planar"}:
        return None  # the object fields are checked by the other sections' builders too
    with np.errstate(all="ignore"):  # what invalid points compute is discarded
        try:
            system = _planar_sweep_system(spec, model, overrides, n_points)
        except NumericalError:  # a breakdown the stacked kernels do not localise to points
            return None
        if system is None:
            return None
        I, C, K, checks = system
        return _figures(I, C, K, checks.messages, checks.failures, options)


@functools.lru_cache(maxsize=8)
def _written(text: str, source: str) -> dict:
    """The spec data as written (before building): which joints take joint_defaults decide
    what a swept leaf changes. Read-only."""

    return parse_yaml(text, source).data


_INDEX = re.compile(r"\[(\d+)\]")


class _Leaves:
    """Batched copies (P, ...) of model leaf arrays with the swept values written in; per
    point the first spec-builder check it fails (``messages``, "" if none) and any numerical
    breakdown found while assembling (``failures``)."""

    def __init__(self, n_points: int):
        self.n = n_points
        self.arrays: dict = {}
        self.rej = Rejections(n_points)  # the spec's checks, in the builder's words
        self.failures = np.full(n_points, "", dtype=object)

    @property
    def messages(self) -> np.ndarray:
        """(P,) str: the first check each point fails, "<field path>: <message>" ("" if none)."""
        return self.rej.text()

    def array(self, key, base) -> np.ndarray:
        if key not in self.arrays:
            base = np.asarray(base, float)
            self.arrays[key] = np.broadcast_to(base, (self.n,) + base.shape).copy()
        return self.arrays[key]

    def bound(self, values, strict: bool, path: str) -> None:
        self.rej.check((values > 0) if strict else (values >= 0), path,
                       bound_message(values, **({"gt": 0.0} if strict else {"ge": 0.0})))


_OBJECT_FIELD = re.compile(r"^object\.(?:(?P<mass>mass)|inertia(?P<idx>(?:\[\d+\])*))$")


def _object_leaves(spec, leaves: _Leaves, path: str, values, planar: bool) -> bool:
    """object.mass (> 0) and object.inertia, the number about z (> 0), of the planar source
    (the spatial sources' object is built by the section builder, stacked)."""
    m = _OBJECT_FIELD.match(path)
    if m is None or not planar:
        return False
    body = spec.object
    if m["mass"]:
        leaves.array("mass", body.mass)[:] = values
        modal_spec.object_mass_check(leaves.rej, values)
        return True
    idx = [int(i) for i in _INDEX.findall(m["idx"])]
    if idx or body.inertia is None or np.ndim(body.inertia) != 0:
        return False
    leaves.array("inertia", body.inertia)[:] = values
    modal_spec.planar_inertia_check(leaves.rej, values)
    return True


def _swept_body(spec, leaves: _Leaves):
    """The object body with the swept mass and inertia."""

    body = spec.object
    return dataclasses.replace(body, mass=leaves.arrays.get("mass", body.mass),
                               inertia=leaves.arrays.get("inertia", body.inertia))


def _defaults_first(overrides: dict) -> list[str]:
    # a joint given its own value by another swept field keeps it over joint_defaults
    return sorted(overrides, key=lambda p: ".joint_defaults." not in p)


_PLANAR_FIELD = re.compile(r"^planar\.fingers\[(?P<i>\d+)\]\.(?:contact\.(?P<contact>kappa_object|kappa_finger|"
                           r"normal_force|tangential_force)|joints\[(?P<j>\d+)\]\.(?P<joint>stiffness|damping|mass)"
                           r"|joint_defaults\.(?P<default>stiffness|damping|mass))$")


def _planar_sweep_system(spec, model, overrides: dict, n_points: int):
    """I, C, K (P, 3, 3) of the planar source with the swept leaves, as :func:`planar_model`
    assembles them, and the checks (_Leaves: the planar and modal builders', the equilibrium,
    a singular internal stiffness U_tt); None when a field is not one the hook vectorizes."""


    grasp = spec.planar
    written = _written(spec.text, spec.source).get("planar", {}).get("fingers", [])
    leaves = _Leaves(n_points)
    stacked = {}  # the fields planar_sweep.batched_inputs stacks: curvatures, forces, stiffness
    gains = {}  # (finger, "damping" | "mass") → (P, N)
    for path in _defaults_first(overrides):
        values = overrides[path]
        if path.startswith("object."):
            if not _object_leaves(spec, leaves, path, values, planar=True):
                return None
            continue
        m = _PLANAR_FIELD.match(path)
        if m is None or int(m["i"]) >= len(grasp.fingers):
            return None
        i = int(m["i"])
        finger = grasp.fingers[i]
        if m["contact"]:
            stacked[path] = values
            continue
        attr = m["joint"] or m["default"]
        leaves.bound(values, attr == "stiffness", path)  # the schema's: stiffness > 0, damping, mass >= 0
        joints = [int(m["j"])] if m["joint"] else [j for j, jd in enumerate(written[i].get("joints", []))
                                                   if attr not in jd]
        if any(j >= len(finger.joints) for j in joints):
            return None
        for j in joints:
            if attr == "stiffness":
                stacked[f"planar.fingers[{i}].joints[{j}].stiffness"] = values
            else:
                base = np.array([getattr(jt, attr) for jt in finger.joints])
                gains.setdefault((i, attr), np.broadcast_to(base, (n_points, base.size)).copy())[:, j] = values
    inputs = batched_inputs(spec, stacked)
    if inputs is None:
        return None
    gravity = np.asarray(spec.gravity, float)[:2]
    frames = [kin.chain_frames(f.base, [jt.fixed for jt in f.joints]) for f in grasp.fingers]
    coms = [np.stack([jt.com for jt in f.joints]) for f in grasp.fingers]
    for i, fi in enumerate(inputs):
        if (i, "mass") in gains and np.any(gravity):
            # the link weights' τ_g and S_g (Appendix B.1) are linear in the masses
            masses = gains[(i, "mass")]
            tau, S_g = 0.0, 0.0
            for j, unit in enumerate(np.eye(fi.n_joints)):
                t_j, s_j = pl.gravity_joint_terms(frames[i], unit, coms[i], gravity, fi.prismatic)
                tau = tau + masses[:, j, None] * t_j
                S_g = S_g + masses[:, j, None, None] * s_j
            inputs[i] = dataclasses.replace(fi, tau_g=tau, S_g=S_g)
    for f, fi in zip(grasp.fingers, inputs):  # the planar section's checks (spec/planar.py)
        for j in range(fi.n_joints):
            s_j = np.broadcast_to(fi.stiffness[..., j], (n_points,))
            leaves.rej.check(s_j > 0, f"{f.path}.joints[{j}].stiffness", bound_message(s_j, gt=0))
        planar_spec.contact_checks(leaves.rej, f.contact.path, np.broadcast_to(fi.kappa_o, (n_points,)),
                                   np.broadcast_to(fi.kappa_f, (n_points,)))
        f_n = np.broadcast_to(-fi.w[..., 0], (n_points,))
        leaves.rej.check(f_n > 0, f"{f.contact.path}.normal_force", bound_message(f_n, gt=0))
    body = _swept_body(spec, leaves)
    pr.contact_model_checks(leaves.rej, spec, inputs, model.contact_model)
    # planar.full_hessian takes its batch shape from J, w and κ, not from the joint gains or S_g:
    # κ_o with the sweep's shape lets swept joint gains alone stack too
    inputs = [dataclasses.replace(fi, kappa_o=np.broadcast_to(fi.kappa_o, (n_points,))) for fi in inputs]
    reds = [pl.reduce_finger(fi, model.contact_model, strict=False) for fi in inputs]
    weight = np.asarray(body.mass, float)
    K = pl.grasp_stiffness(weight[..., None, None] * pl.object_stiffness(1.0, grasp.object_pose, spec.gravity,
                                                                         grasp.object_com), reds)
    singular = ~np.all(np.isfinite(K), axis=(-2, -1))
    for f, red in reversed(list(zip(grasp.fingers, reds))):  # the first singular finger, as analyze says
        bad = ~np.all(np.isfinite(red.H), axis=(-2, -1))
        leaves.failures[bad] = (f"finger {f.name!r}: the internal {model.contact_model} stiffness U_tt "
                                "(eq. 33b / 45b) is singular")
    # planar_model checks the equilibrium after the reduction: a breakdown there comes first
    G_o = weight[..., None] * pl.object_wrench(1.0, grasp.object_pose, spec.gravity, grasp.object_com)
    Gw = np.broadcast_to(pl.grasp_wrench(inputs, G_o), (n_points, 3))
    pr.equilibrium_check(leaves.rej, spec, inputs, Gw, {"equilibrium_rtol": model.equilibrium_rtol,
                                                         "allow_unbalanced": model.allow_unbalanced},
                         model.contact_model, unbalanced_option=f"{SECTION}.allow_unbalanced",
                         skip=singular | ~leaves.rej.valid)
    C = np.zeros((3, 3))
    I_f = np.zeros((3, 3))
    for i, (finger, fi, red) in enumerate(zip(grasp.fingers, inputs, reds)):
        D = red.dx_de[..., 5:, :]
        C = C + planar_damping(D, gains.get((i, "damping"), np.array([jt.damping for jt in finger.joints])))
        masses = gains.get((i, "mass"), np.array([jt.mass for jt in finger.joints]))
        if model.finger_inertia and np.any(masses):
            I_f = I_f + planar_link_inertia(frames[i], masses, coms[i], fi.prismatic, D)
    I = planar_object_inertia(body.mass, body.inertia) + I_f
    return I, C, K, leaves
