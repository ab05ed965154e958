"""``graspcli sweep`` of the ``modal`` analyzer: analyze()'s figures at P points as stacked arrays.

The hook varies the leaf values that enter K, C and I — joint and contact stiffness and
damping, link masses, joint-space inertia, the object's mass and inertia, and (source planar)
the planar section's curvatures, contact forces and joint gains — with the geometry (W, J, G,
the planar chains) fixed. The spec builder's checks on those leaves are repeated per point
("invalid"), a breakdown per point is "failed". Any other field returns None and sweep.py
evaluates point by point.
"""

from __future__ import annotations

import dataclasses
import functools
import re

import numpy as np

from graspcli import kinematics as kin
from graspcli.analyzers import planar as pl
from graspcli.figures import SweepFigures
from graspcli.analyzers import planar_result as pr
from graspcli.errors import NumericalError
from graspcli.spec import modal as modal_spec
from graspcli.spec.checks import Rejections, bound_message
from graspcli.spec.load import parse_yaml
from graspcli.analyzers.modal_kernels import (
    DEFAULT_EIGEN_RTOL, DEFAULT_ROOT_RTOL, MARGIN_NAME, planar_damping, planar_link_inertia,
    planar_object_inertia, sweep_figures,
)
from graspcli.analyzers.modal_models import PLANAR_UNBALANCED, planar_options, spatial_model

SECTION = "modal"


def sweep(spec, options: dict, overrides: dict):
    """Vectorized figures over swept stiffness, damping, mass and inertia leaves (None:
    evaluate point by point). ``overrides`` maps concrete field paths to (P,) values."""

    model = spec.sections[SECTION]
    n_points = len(next(iter(overrides.values())))
    overrides = {path: np.asarray(v, float) for path, v in overrides.items()}
    if any(path.startswith("object.") for path in overrides) and not set(spec.sections) <= {SECTION, "planar"}:
        return None  # the object fields are checked by the other sections' builders too
    build = _planar_sweep_system if model.source == "planar" else _spatial_sweep_system
    with np.errstate(all="ignore"):  # what invalid points compute is discarded
        try:
            system = build(spec, model, overrides, n_points)
        except NumericalError:  # a breakdown the stacked kernels do not localise to points
            return None
        if system is None:
            return None
        I, C, K, checks = system
        invalid = checks.messages != ""
        failed = ~invalid & (checks.failures != "")
        got = sweep_figures(I, C, K, ~invalid & ~failed, options.get("eigen_rtol", DEFAULT_EIGEN_RTOL),
                            options.get("root_rtol", DEFAULT_ROOT_RTOL))
    if got is None:
        return None
    verdict, stable, margin, roots, why = got
    verdict = np.where(invalid, "invalid", np.where(failed, "failed", verdict)).astype(str)
    why = np.where(invalid, checks.messages, np.where(failed, checks.failures, why)).astype(str)
    return SweepFigures(verdict=verdict, stable=stable & ~invalid & ~failed, margin=margin, eigenvalues=roots,
                        margin_name=MARGIN_NAME, margin_units="1/s", eigen_units="1/s",
                        messages=why)


@functools.lru_cache(maxsize=8)
def _written(text: str, source: str) -> dict:
    """The spec data as written (before building): which form a matrix was given in and which
    joints take joint_defaults decide what a swept leaf changes. Read-only."""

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
        self.whole: set = set()
        self.entries: set = set()
        self.definite: dict = {}  # key → (kind "pd" | "psd", field path): eigenvalue checks at the end

    @property
    def messages(self) -> np.ndarray:
        """(P,) str: the first check each point fails, "<field path>: <message>" ("" if none)."""
        return self.rej.text()

    def reject(self, bad, why: str) -> None:
        self.rej.check(~np.broadcast_to(bad, (self.n,)), "", why)

    def array(self, key, base) -> np.ndarray:
        if key not in self.arrays:
            base = np.asarray(base, float)
            self.arrays[key] = np.broadcast_to(base, (self.n,) + base.shape).copy()
        return self.arrays[key]

    def bound(self, values, strict: bool, path: str) -> None:
        self.rej.check((values > 0) if strict else (values >= 0), path,
                       bound_message(values, **({"gt": 0.0} if strict else {"ge": 0.0})))

    def diagonal(self, key, base, j: int, values) -> bool:
        """A per-joint value: diagonal entry j of the finger's (diagonal) matrix."""
        if base is None or j >= np.shape(base)[-1] or key in self.whole:
            return False
        self.array(key, base)[:, j, j] = values
        self.entries.add(key)
        return True

    def square(self, key, base, written, suffix: str, values, path: str, *, pd: bool = False,
               psd: bool = False) -> bool:
        """One swept entry of a "diagonal or full" matrix field (spec/modal.py square_matrix):
        the whole field (a number: that times E), an entry of the diagonal list, or a diagonal
        entry of the full matrix (then the builder's eigenvalue test). False for what the hook
        does not vectorize: off-diagonal entries (the symmetry check), a change of form."""
        if base is None or written is None:
            return False
        n = np.shape(base)[-1]
        idx = [int(i) for i in _INDEX.findall(suffix)]
        if not idx:
            if key in self.whole or key in self.entries:
                return False
            self.array(key, base)[...] = values[:, None, None] * np.eye(n)
            self.whole.add(key)
            self.bound(values, pd, path)
            return True
        if key in self.whole or not isinstance(written, list) or any(i >= n for i in idx):
            return False
        rows = [isinstance(v, list) for v in written]
        if len(idx) == 1 and not any(rows):
            self.bound(values, pd, path)
        elif len(idx) == 2 and all(rows) and idx[0] == idx[1]:
            if pd or (psd and key not in self.definite):
                self.definite[key] = ("pd" if pd else "psd", path[:len(path) - len(suffix)])
        else:
            return False
        self.array(key, base)[:, idx[0], idx[0]] = values
        self.entries.add(key)
        return True

    def check_definite(self) -> None:
        """The builder's eigenvalue tests of the swept full matrices (spec/modal.py)."""
        for key, (kind, path) in self.definite.items():
            modal_spec.definiteness_checks(self.rej, path, self.arrays[key], key[-1].split("_")[-1],
                                           pd=kind == "pd", psd=kind == "psd")


_SPATIAL_FIELD = re.compile(
    r"^modal\.(?:contacts\[(?P<c>\d+)\]\.(?:"
    r"finger\.joints\[(?P<j>\d+)\]\.(?P<joint>stiffness|damping|mass)"
    r"|finger\.joint_defaults\.(?P<default>stiffness|damping)"
    r"|finger\.joint_(?P<fsq>stiffness|damping|inertia)(?P<fidx>(?:\[\d+\])*)"
    r"|(?P<csq>stiffness|damping)(?P<cidx>(?:\[\d+\])*))"
    r"|(?P<hsq>joint_stiffness|joint_damping|joint_inertia|contact_stiffness|contact_damping)"
    r"(?P<hidx>(?:\[\d+\])*))$")
_OBJECT_FIELD = re.compile(r"^object\.(?:(?P<mass>mass)|inertia(?P<idx>(?:\[\d+\])*))$")


def _object_leaves(spec, leaves: _Leaves, path: str, values, planar: bool) -> bool:
    """object.mass (> 0) and object.inertia: the number about z (planar, > 0) or a diagonal
    entry of the 3 × 3 tensor (spatial; symmetric and positive definite, see
    :func:`_swept_body`)."""
    m = _OBJECT_FIELD.match(path)
    if m is None:
        return False
    body = spec.object
    if m["mass"]:
        leaves.array("mass", body.mass)[:] = values
        modal_spec.object_mass_check(leaves.rej, values)
        return True
    idx = [int(i) for i in _INDEX.findall(m["idx"])]
    if planar:
        if idx or body.inertia is None or np.ndim(body.inertia) != 0:
            return False
        leaves.array("inertia", body.inertia)[:] = values
        modal_spec.planar_inertia_check(leaves.rej, values)
        return True
    if len(idx) != 2 or idx[0] != idx[1] or idx[0] > 2 or np.shape(body.inertia) != (3, 3):
        return False
    leaves.array("inertia", body.inertia)[:, idx[0], idx[0]] = values
    return True


def _swept_body(spec, leaves: _Leaves):
    """The object body with the swept mass and inertia (and the spatial builder's checks of
    the inertia tensor: symmetric, positive definite)."""

    body = spec.object
    if "inertia" in leaves.arrays and np.ndim(body.inertia) == 2:
        modal_spec.inertia_tensor_checks(leaves.rej, leaves.arrays["inertia"])
    return dataclasses.replace(body, mass=leaves.arrays.get("mass", body.mass),
                               inertia=leaves.arrays.get("inertia", body.inertia))


def _defaults_first(overrides: dict) -> list[str]:
    # a joint given its own value by another swept field keeps it over joint_defaults
    return sorted(overrides, key=lambda p: ".joint_defaults." not in p)


def _spatial_sweep_system(spec, model, overrides: dict, n_points: int):
    """I, C, K (P, 6, 6) of the spatial sources with the swept leaves, and the checks (_Leaves);
    None when a field is not one the hook vectorizes."""

    wm = _written(spec.text, spec.source).get(SECTION, {})
    leaves = _Leaves(n_points)
    series = model.source == "series"
    contacts = model.contacts
    for path in _defaults_first(overrides):
        values = overrides[path]
        if path.startswith("object."):
            if not _object_leaves(spec, leaves, path, values, planar=False):
                return None
            continue
        m = _SPATIAL_FIELD.match(path)
        if m is None:
            return None
        if m["hsq"]:
            key = m["hsq"]
            if not leaves.square(("hand", key), getattr(model, key), wm.get(key), m["hidx"], values, path,
                                 pd=series and key in ("joint_stiffness", "contact_stiffness"),
                                 psd=key in ("joint_damping", "joint_inertia", "contact_damping")):
                return None
            continue
        c = int(m["c"])
        if c >= len(contacts):
            return None
        contact, wc = contacts[c], wm.get("contacts", [])[c]
        if m["csq"]:
            key = m["csq"]
            if not leaves.square(("contact", c, key), getattr(contact, key), wc.get(key), m["cidx"], values, path,
                                 pd=series and key == "stiffness", psd=key == "damping"):
                return None
            continue
        finger, wf = contact.finger, wc.get("finger", {})
        if finger is None:
            return None
        if m["fsq"]:
            attr = m["fsq"]
            if not leaves.square(("finger", c, attr), getattr(finger, attr), wf.get(f"joint_{attr}"), m["fidx"],
                                 values, path, psd=attr != "stiffness"):
                return None
            continue
        if finger.dh is None:
            return None
        attr = m["joint"] or m["default"]
        leaves.bound(values, False, path)
        if attr == "mass":
            j = int(m["j"])
            if finger.inertia is not None or j >= finger.n_joints:
                return None  # joint_inertia given: link masses would be a second source of M_θ
            leaves.array(("finger", c, "link_masses"), finger.link_masses)[:, j] = values
            continue
        if f"joint_{attr}" in wf:
            return None  # per-joint values beside the finger's matrix: an input error
        joints = [int(m["j"])] if m["joint"] else [j for j, jd in enumerate(wf.get("joints", [])) if attr not in jd]
        for j in joints:
            if not leaves.diagonal(("finger", c, attr), getattr(finger, attr), j, values):
                return None
    if series:  # the series model inverts K_c and K_q: both positive definite
        for key in leaves.arrays:
            if key[0] in ("finger", "contact") and key[2] == "stiffness":
                where = f"{SECTION}.contacts[{key[1]}]" + (".finger" if key[0] == "finger" else ".stiffness")
                leaves.definite[key] = ("pd", where)
    leaves.check_definite()
    body = _swept_body(spec, leaves)

    swept: dict = {}
    for key, A in leaves.arrays.items():
        if key[0] in ("finger", "contact"):
            swept.setdefault(key[:2], {})[key[2]] = A
    new_contacts = []
    for c, contact in enumerate(contacts):
        changes = dict(swept.get(("contact", c), {}))
        if ("finger", c) in swept:
            changes["finger"] = dataclasses.replace(contact.finger, **swept[("finger", c)])
        new_contacts.append(dataclasses.replace(contact, **changes) if changes else contact)
    hand = {key[1]: A for key, A in leaves.arrays.items() if key[0] == "hand"}
    data = spatial_model(dataclasses.replace(model, contacts=tuple(new_contacts), **hand),
                         dataclasses.replace(spec, object=body))
    return data["I"], data["C"], data["K"], leaves


def _planar_sweep_system(spec, model, overrides: dict, n_points: int):
    """I, C, K (P, 3, 3) of the planar source with the swept leaves, as :func:`planar_model`
    assembles them: the planar section rebuilt with its swept leaves as (P,) arrays
    (:func:`graspcli.spec.stack.build_stack`, the planar builder's own checks), the object's swept
    mass and inertia (the modal builder's checks, after the planar section's as a spec is built),
    then the planar core :func:`planar_result.judge_stack` (contact model, reduction, equilibrium;
    a singular internal stiffness U_tt in ``failures``). None for what the hook does not vectorize:
    a swept frame, a link centre (the link inertia takes one point's), any other field."""
    from graspcli.spec.stack import NotStackable, build_stack

    planar = {path: v for path, v in overrides.items() if path.startswith("planar.")}
    if any(".com[" in path for path in planar):
        return None
    leaves = _Leaves(n_points)
    stacked = spec
    if planar:
        try:
            built = build_stack(spec, planar)
        except NotStackable:
            return None
        stacked, leaves.rej = built.spec, built.rejections
    for path in overrides:
        if path not in planar and not _object_leaves(spec, leaves, path, overrides[path], planar=True):
            return None
    body = _swept_body(spec, leaves)
    grasp = stacked.planar
    inputs, (_, pose, gravity, com) = pr.stack_inputs([stacked])
    # the reductions take their stack shape from J and κ: κ_o with the sweep's shape gives every
    # finger's reduction the P points, whichever leaves are swept
    inputs = [dataclasses.replace(fi, kappa_o=np.broadcast_to(fi.kappa_o, (n_points,))) for fi in inputs]
    setup = pr.judge_stack(stacked, inputs, (np.asarray(body.mass, float), pose, gravity, com), planar_options(model),
                           model.contact_model, leaves.rej, unbalanced_option=PLANAR_UNBALANCED, strict=False)
    for f, red in reversed(list(zip(grasp.fingers, setup.reds))):  # the first singular finger, as analyze says
        bad = ~np.all(np.isfinite(red.H), axis=(-2, -1))
        leaves.failures[bad] = (f"finger {f.name!r}: the internal {model.contact_model} stiffness U_tt "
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
    return I, C, setup.H, leaves
