"""The ``modal`` section of the spec: what I q̈ + C q̇ + K q = 0 is assembled from.

Four sources of K and C (docs/modal.md):

- ``joints``: a spatial grasp by k hard-finger contacts, K = G K_θ Gᵀ, C = G C_θ Gᵀ with
  G = W J⁺ᵀ (eqs. 17, 28, 36);
- ``contacts``: K = W K_c Wᵀ, C = W C_c Wᵀ (eqs. 27, 35);
- ``series``: K = W (K_c⁻¹ + J K_q⁻¹ Jᵀ)⁻¹ Wᵀ (the SynGrasp model), damping the same way;
- ``planar``: K = the grasp stiffness H of the spec's ``planar`` section under the chosen
  contact model, C = the planar joint damping through the same reduction.

W comes from contact positions (or is given), J from each contact's finger — a
Denavit–Hartenberg table with joint values and a base frame, or a given 3 × N matrix — (or is
given for the whole hand). Matrices may be given "diagonal or full": a number (a multiple of
E), a list (the diagonal) or a list of rows. Inertia comes from the common ``object`` section;
finger link inertia (eq. 37) from link masses/inertias or joint-space inertia matrices.
Checks JSON Schema cannot express: shapes against the number of contacts and joints,
symmetry, damping positive semidefinite, inertia positive definite, fingers reaching their
contacts.

The builder is also the sweep's stacked builder (``STACKABLE``, :mod:`graspcli.spec.stack`): the
leaves that enter K, C and I — joint and contact stiffness and damping (per joint,
``joint_defaults``, finger, hand and contact matrices), link masses, joint-space inertia and the
object's mass and inertia — may be (P,) stacks of swept values, and every check on them is
stated once with ``b.check`` (one spec: raised; a stack: each point's first failure). The
geometry (positions, D–H tables, base frames, tips, Jacobians, W), link centroids and tensors,
an off-diagonal matrix entry, the tolerances, the weights and the free response are taken as one
value for every point: a swept one raises NotStackable (the sweep then goes point by point).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from graspcli.limits import MAX_JOINTS
from graspcli.spec.fields import ANGLE, LENGTH, obj, quantity
from graspcli.spatial import dh_frames
from graspcli.spec.leaves import diagonal, stack_last
from graspcli.spec.load import join_path

KEY = "modal"
STACKABLE = True  # the builder takes swept (P,) leaves, its checks stated with b.check
SOURCES = ("joints", "contacts", "series", "planar")
DEFAULT_REACH = 1e-6  # m
DEFAULT_SAMPLES = 501

QTY = {"type": ["number", "string"]}
POINT3 = {"type": "array", "items": LENGTH, "minItems": 3, "maxItems": 3, "description": "A point [x, y, z] in m."}
ROW = {"type": "array", "items": QTY, "minItems": 1}
MATRIX = {"type": "array", "items": ROW, "minItems": 1, "description": "A matrix as a list of rows."}


def square(description: str) -> dict:
    """A square matrix given diagonal or full: a number (× E), a list (the diagonal) or rows."""
    return {"description": description + " A number (that times the identity), a list (the diagonal) or "
            "a list of rows (full, symmetric).",
            "type": ["number", "string", "array"], "items": {"type": ["number", "string", "array"], "items": QTY},
            "minItems": 1}


ROT_STEP = {
    "description": "One elementary rotation about the current x, y or z axis (rad), applied left to right.",
    "type": "object", "minProperties": 1, "maxProperties": 1, "additionalProperties": False,
    "properties": {"rx": ANGLE, "ry": ANGLE, "rz": ANGLE},
}
ORIENTATION = {"type": "array", "items": ROT_STEP,
               "description": "A rotation as a list of steps, e.g. [{ry: 120 deg}, {rz: 90 deg}] = R_y(120°) R_z(90°)."}

JOINT = obj({
    "type": {"enum": ["revolute", "prismatic"], "description": "Joint kind; default revolute."},
    "a": quantity("D–H link length a_i, m; default 0.", "m, cm, mm"),
    "alpha": quantity("D–H link twist α_i, rad; default 0.", "rad, deg"),
    "d": quantity("D–H offset d_i, m (the joint value of a prismatic joint); default 0.", "m, cm, mm"),
    "theta": quantity("D–H angle θ_i, rad (the joint value of a revolute joint); default 0.", "rad, deg"),
    "stiffness": quantity("Joint stiffness, N·m/rad (revolute) or N/m (prismatic); >= 0.", minimum=0),
    "damping": quantity("Joint damping, N·m·s/rad or N·s/m; >= 0.", minimum=0),
    "mass": quantity("Mass of link i (carried by this joint), kg; >= 0.", minimum=0),
    "com": {**POINT3, "description": "Centroid of link i in D–H frame i, m; default the frame origin."},
    "inertia": {**square("Inertia tensor of link i about its centroid, in frame i, kg·m²."),
                "type": ["array"]},
}, (), "One joint of a finger as a row of its Denavit–Hartenberg table: frame i = frame i−1 · "
   "Rot_z(θ) Trans_z(d) Trans_x(a) Rot_x(α).")

FINGER = obj({
    "hand": {"type": "string", "minLength": 1, "description": "Instead of joints or jacobian: the finger of the "
             "spec's hand (hand.fingers[].name) whose URDF chain makes this contact; the contact position "
             "defaults to its fingertip (docs/urdf.md)."},
    "base_orientation": {**ORIENTATION, "description": "Orientation of the finger's base frame (D–H frame 0) in "
                         "the object frame, e.g. A_0(α) = R_y(α + 90°) R_z(90°) in Sec. 12."},
    "base_position": {**POINT3, "description": "Origin of the base frame in the object frame, m. Omit it to place "
                      "the base so that the fingertip meets its contact."},
    "joints": {"type": "array", "items": JOINT, "minItems": 1, "maxItems": MAX_JOINTS,
               "description": "The D–H table, base to tip."},
    "joint_defaults": obj({"stiffness": JOINT["properties"]["stiffness"],
                           "damping": JOINT["properties"]["damping"]}, (),
                          "Values used by every joint that does not set its own."),
    "tip": {**POINT3, "description": "The contact point in the last D–H frame, m; default its origin."},
    "jacobian": {**MATRIX, "description": "Instead of joints: the 3 × N contact-point Jacobian in the object "
                 "frame (m/rad for revolute joints, 1 for prismatic)."},
    "joint_stiffness": square("K_θ of this finger (N × N), N·m/rad or N/m; instead of per-joint values."),
    "joint_damping": square("C_θ of this finger (N × N), N·m·s/rad or N·s/m; instead of per-joint values."),
    "joint_inertia": square("Joint-space inertia M_θ of this finger's links (N × N), kg·m²/rad² or kg; "
                            "instead of link masses."),
}, (), "The finger that makes this contact (each contact has its own finger).")

CONTACT = obj({
    "name": {"type": "string", "minLength": 1},
    "position": {**POINT3, "description": "Contact point P_i from the object centroid, object frame, m."},
    "stiffness": {**square("Contact stiffness K_c,i (3 × 3, object frame), N/m."), "type": ["number", "string", "array"]},
    "damping": {**square("Contact damping C_c,i (3 × 3, object frame), N·s/m."), "type": ["number", "string", "array"]},
    "finger": FINGER,
}, (), "A hard-finger (point with friction) contact.")

RESPONSE = obj({
    "displacement": {"type": "array", "items": QTY, "minItems": 3, "maxItems": 6,
                     "description": "q(0): spatial [φx, φy, φz (rad), x, y, z (m)], planar [x, y (m), ζ (rad)]; "
                                    "default 0."},
    "velocity": {"type": "array", "items": QTY, "minItems": 3, "maxItems": 6,
                 "description": "q̇(0) in rad/s and m/s, same order; default 0."},
    "duration": quantity("Length of the time axis, s; > 0.", exclusiveMinimum=0),
    "samples": {"type": "integer", "minimum": 2, "maximum": 100000,
                "description": f"Number of time samples including t = 0; default {DEFAULT_SAMPLES}."},
}, ("duration",), "Free response q(t) from initial conditions (eqs. 50–55).")

SCHEMA = obj({
    "source": {"enum": list(SOURCES), "description": "Where K and C come from: joints (G K_θ Gᵀ, eqs. 28/36), "
               "contacts (W K_c Wᵀ, eqs. 27/35), series (W (K_c⁻¹ + J K_q⁻¹ Jᵀ)⁻¹ Wᵀ) or planar (the "
               "planar section's H)."},
    "contact_model": {"enum": ["sliding", "rolling"], "description": "source planar: which grasp stiffness H."},
    "allow_unbalanced": {"type": "boolean", "description": "source planar: go on when the grasp wrench is not zero."},
    "equilibrium_rtol": quantity("source planar: |G| tolerance relative to the largest contact force; default 1e-6.",
                                 exclusiveMinimum=0),
    "contacts": {"type": "array", "items": CONTACT, "minItems": 1},
    "grasp_matrix": {**MATRIX, "description": "W (6 × 3k) instead of contact positions: rows (M; F), columns "
                     "(f_1x, f_1y, f_1z, …)."},
    "jacobian": {**MATRIX, "description": "The hand Jacobian J (3k × n) instead of per-contact fingers."},
    "joint_stiffness": square("K_θ of the whole hand (n × n), instead of per-finger values."),
    "joint_damping": square("C_θ of the whole hand (n × n)."),
    "joint_inertia": square("M_θ of the whole hand (n × n), kg·m²/rad² or kg."),
    "contact_stiffness": square("K_c of all contacts (3k × 3k), N/m, instead of per-contact values."),
    "contact_damping": square("C_c of all contacts (3k × 3k), N·s/m."),
    "grasp_map": {"enum": ["theory", "printed"], "description": "G = W J⁺ᵀ as eq. (17) (theory, default) or "
                  "W J⁺ as the paper's Sec. 12 prints it (a reproduction aid only)."},
    "finger_inertia": {"type": "boolean", "description": "Add the finger links' inertia (eq. 37) when given; "
                       "default true."},
    "weights": {"type": "array", "items": QTY, "minItems": 3, "maxItems": 6,
                "description": "ρ_p of the objective F = −Σ ρ_p s_p (eq. 59), one per root pair (pairs in "
                               "ascending natural frequency); default all 1."},
    "response": RESPONSE,
    "reach_tolerance": quantity("How closely a D–H finger must meet its contact, m; default 1e-6.",
                                exclusiveMinimum=0),
}, ("source",), "Modal analysis of the disturbance equation I q̈ + C q̇ + K q = 0 (asymptotic stability).")

OPTIONS = obj({
    "eigen_rtol": quantity("Definiteness: an eigenvalue of the equilibrated K, C or I within rtol·max|λ| of zero "
                           "counts as zero; default 1e-9.", exclusiveMinimum=0),
    "root_rtol": quantity("A root with |Re λ| ≤ rtol·max|λ| lies on the imaginary axis; default 1e-7 (defective "
                          "roots split by ~1e-8).", exclusiveMinimum=0),
}, (), "Options of the modal analyzer.")

ANALYZER_OPTIONS = {"modal": OPTIONS}


# --------------------------------------------------------------------------------------------
# The model

@dataclass(frozen=True)
class SpatialFinger:
    """A finger making one contact: a D–H chain at its configuration, or a given Jacobian."""

    n_joints: int
    kinds: tuple[str, ...]
    jacobian: np.ndarray | None = None  # (3, N) given, object frame
    dh: np.ndarray | None = None  # (N, 4): a (m), α (rad), d (m), θ (rad)
    base: np.ndarray | None = None  # (4, 4) D–H frame 0 in the object frame
    tip: np.ndarray = field(default_factory=lambda: np.zeros(3))  # m, in the last frame
    stiffness: np.ndarray | None = None  # (N, N)
    damping: np.ndarray | None = None  # (N, N)
    inertia: np.ndarray | None = None  # (N, N) joint-space, given
    frames: np.ndarray | None = None  # (N+1, 4, 4) a URDF chain's frames in the object frame (graspcli.chains)
    hand: str | None = None  # the hand finger's name (hand.fingers[].name) when the chain is a URDF's
    link_masses: np.ndarray | None = None  # (N,) kg
    link_coms: np.ndarray | None = None  # (N, 3) m
    link_inertias: np.ndarray | None = None  # (N, 3, 3) kg·m²
    path: str = ""

    @property
    def prismatic(self) -> np.ndarray:
        return np.array([k == "prismatic" for k in self.kinds])


@dataclass(frozen=True)
class ModalContact:
    name: str
    position: np.ndarray | None  # (3,) m from the centroid, object frame
    stiffness: np.ndarray | None  # (3, 3) N/m
    damping: np.ndarray | None  # (3, 3) N·s/m
    finger: SpatialFinger | None
    path: str = ""


@dataclass(frozen=True)
class ModalResponse:
    displacement: np.ndarray  # (n,) rad / m
    velocity: np.ndarray  # (n,) rad/s / m/s
    duration: float  # s
    samples: int
    path: str = ""


@dataclass(frozen=True)
class ModalModel:
    """The validated ``modal`` section (SI units; hand-level matrices None when not given)."""

    source: str
    contacts: tuple[ModalContact, ...] = ()
    grasp_matrix: np.ndarray | None = None
    jacobian: np.ndarray | None = None
    joint_stiffness: np.ndarray | None = None
    joint_damping: np.ndarray | None = None
    joint_inertia: np.ndarray | None = None
    contact_stiffness: np.ndarray | None = None
    contact_damping: np.ndarray | None = None
    joint_kinds: tuple[str, ...] | None = None
    grasp_map: str = "theory"
    finger_inertia: bool = True
    weights: np.ndarray = field(default_factory=lambda: np.ones(6))
    response: ModalResponse | None = None
    contact_model: str | None = None
    allow_unbalanced: bool = False
    equilibrium_rtol: float = 1e-6
    path: str = KEY
    extra: dict[str, Any] = field(default_factory=dict)


# --------------------------------------------------------------------------------------------
# Building

def build_options(b, name: str, opts: dict, path: str) -> dict:
    """Options of the modal analyzer with expressions evaluated."""
    opts = dict(opts)
    for key in ("eigen_rtol", "root_rtol"):
        if key in opts:
            opts[key] = b.number(opts[key], join_path(path, key), gt=0.0)
    return opts


def build(b, data: dict, path: str, common: dict) -> ModalModel:
    """The validated modal model; ``common`` holds the spec's ``gravity`` and ``object``."""
    return _Modal(b, path).model(data, common)


def rotation(b, steps: list, path: str) -> np.ndarray:
    """A 3 × 3 rotation from rx/ry/rz steps applied left to right (intrinsic)."""
    R = np.eye(3)
    for i, step in enumerate(steps):
        (key, value), = step.items()
        t = b.number(value, join_path(join_path(path, i), key), "angle")
        c, s = np.cos(t), np.sin(t)
        R = R @ {"rx": np.array([[1, 0, 0], [0, c, -s], [0, s, c]]),
                 "ry": np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]),
                 "rz": np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])}[key]
    return R


PLANAR_ONLY = ("contact_model", "allow_unbalanced", "equilibrium_rtol")
SPATIAL_ONLY = ("contacts", "grasp_matrix", "jacobian", "joint_stiffness", "joint_damping", "joint_inertia",
                "contact_stiffness", "contact_damping", "grasp_map", "reach_tolerance")


class _Modal:
    def __init__(self, b, path: str):
        self.b = b
        self.path = path
        self.error = b.error
        self.number = b.number
        self.check = b.check
        self.hand = None  # the spec's hand (graspcli.spec.hand), for fingers that name it

    def p(self, *keys) -> str:
        out = self.path
        for k in keys:
            out = join_path(out, k)
        return out

    # -- whole section ------------------------------------------------------------------
    def model(self, d: dict, common: dict) -> ModalModel:
        source = d["source"]
        planar = source == "planar"
        for key in (SPATIAL_ONLY if planar else PLANAR_ONLY):
            if key in d:
                raise self.error(f"{key!r} is not used by source {source!r}" + (
                    " (the planar source takes the grasp from the planar section)" if planar else
                    " (it belongs to source 'planar')"), self.p(key))
        n = 3 if planar else 6
        weights = np.ones(n)
        if "weights" in d:
            self.b.one_value(self.p("weights"))
            weights = self.values(d["weights"], self.p("weights"), n, "one weight per root pair", ge=0.0)
        self.b.one_value(self.p("response"))
        response = self.response(d["response"], n, planar) if "response" in d else None
        common_kw = dict(source=source, weights=weights, response=response,
                         finger_inertia=bool(d.get("finger_inertia", True)))
        if planar:
            return self.planar(d, common, common_kw)
        return self.spatial(d, common, common_kw)

    def planar(self, d: dict, common: dict, kw: dict) -> ModalModel:
        if "planar" not in self.b.doc.data:
            raise self.error("source 'planar' needs the spec's planar section (the grasp whose stiffness H "
                             "becomes K)", self.p("source"))
        if "contact_model" not in d:
            raise self.error("source 'planar' needs contact_model: sliding or rolling (which H to use)", self.path)
        body = common["object"]
        written = self.b.doc.data.get("object", {})
        object_mass_check(self.b, body.mass, "object.mass" if "mass" in written else "object")
        inertia = body.inertia
        if inertia is None or isinstance(written.get("inertia"), list):  # the form, not a stack's shape
            raise self.error("source 'planar' needs object.inertia as a number, the moment of inertia about "
                             "the object's z axis (kg·m²)" + ("" if inertia is None else f", got shape "
                                                               f"{np.shape(inertia)}"),
                             "object.inertia" if inertia is not None else "object")
        planar_inertia_check(self.b, inertia)
        self.b.one_value(self.p("equilibrium_rtol"))
        rtol = self.number(d.get("equilibrium_rtol", 1e-6), self.p("equilibrium_rtol"), gt=0.0)
        return ModalModel(contact_model=d["contact_model"], allow_unbalanced=bool(d.get("allow_unbalanced", False)),
                          equilibrium_rtol=rtol, **kw)

    def spatial(self, d: dict, common: dict, kw: dict) -> ModalModel:
        source = kw["source"]
        self.object_inertia(common["object"])
        for key in ("reach_tolerance", "grasp_matrix", "jacobian"):
            self.b.one_value(self.p(key))
        reach = self.number(d.get("reach_tolerance", DEFAULT_REACH), self.p("reach_tolerance"), gt=0.0)
        contacts_d = d.get("contacts", [])
        W = None
        if "grasp_matrix" in d:
            W = self.matrix(d["grasp_matrix"], self.p("grasp_matrix"))
            if W.shape[0] != 6 or W.shape[1] % 3:
                raise self.error(f"expected a 6 × 3k grasp matrix (3 columns per contact), got {W.shape[0]} × "
                                 f"{W.shape[1]}", self.p("grasp_matrix"))
            k = W.shape[1] // 3
            if contacts_d and len(contacts_d) != k:
                raise self.error(f"the grasp matrix has {k} contacts (3k = {W.shape[1]} columns) but "
                                 f"{len(contacts_d)} contacts are listed", self.p("contacts"))
        elif not contacts_d and common.get("hand") is not None and "jacobian" not in d:
            # one contact per hand finger, at its fingertip
            contacts_d = [{"name": f.name, "finger": {"hand": f.name}} for f in common["hand"].fingers]
            k = len(contacts_d)
        elif not contacts_d:
            raise self.error("give the contacts (positions, and fingers or contact stiffness) or a grasp_matrix",
                             self.path)
        else:
            k = len(contacts_d)
        self.hand = common.get("hand")
        implicit = "contacts" not in d and W is None and self.hand is not None
        contacts = tuple(self.contact(c, self.p("contacts", i) if not implicit else join_path("hand.fingers", i),
                                      source, W is None, reach, i) for i, c in enumerate(contacts_d))
        names = [c.name for c in contacts]
        for i, nm in enumerate(names):
            if nm in names[:i]:
                raise self.error(f"duplicate contact name {nm!r}", self.p("contacts", i, "name"))
        fingers = [c.finger for c in contacts] if contacts else []
        has_f = [f is not None for f in fingers]
        if any(has_f) and not all(has_f):
            i = has_f.index(False)
            raise self.error("every contact needs its finger when one has (each contact has its own finger)",
                             self.p("contacts", i))
        per_finger = bool(fingers) and all(has_f)

        J = None
        kinds = None
        if "jacobian" in d:
            if per_finger:
                raise self.error("give the hand Jacobian or per-contact fingers, not both", self.p("jacobian"))
            J = self.matrix(d["jacobian"], self.p("jacobian"))
            if J.shape[0] != 3 * k:
                raise self.error(f"the hand Jacobian must have 3k = {3 * k} rows (3 per contact, {k} contacts), "
                                 f"got {J.shape[0]} × {J.shape[1]}", self.p("jacobian"))
        n_joints = J.shape[1] if J is not None else (sum(f.n_joints for f in fingers) if per_finger else None)
        if per_finger:
            kinds = tuple(kd for f in fingers for kd in f.kinds)

        # joint-space matrices: hand level or per finger, not both
        hand = {}
        for key, what, psd in (("joint_stiffness", "stiffness", False), ("joint_damping", "damping", True),
                               ("joint_inertia", "inertia", True)):
            per = per_finger and any(getattr(f, what) is not None for f in fingers)
            if key in d:
                if n_joints is None:
                    raise self.error(f"{key} needs the hand Jacobian or per-contact fingers (to know the joints)",
                                     self.p(key))
                if per:
                    raise self.error(f"give {key} for the whole hand or per finger, not both", self.p(key))
                hand[key] = self.square_matrix(d[key], self.p(key), n_joints, f"one per joint ({n_joints} joints)",
                                               psd=psd, pd=(key == "joint_stiffness" and source == "series"),
                                               quantity_name=what)
        for key, what, psd in (("contact_stiffness", "stiffness", False), ("contact_damping", "damping", True)):
            per = any(getattr(c, what) is not None for c in contacts)
            if key in d:
                if per:
                    raise self.error(f"give {key} for all contacts or per contact, not both", self.p(key))
                hand[key] = self.square_matrix(d[key], self.p(key), 3 * k, f"3 per contact ({3 * k} for {k} contacts)",
                                               psd=psd, pd=(key == "contact_stiffness" and source == "series"),
                                               quantity_name=what)

        def have(key, per_attr, over="fingers"):
            if key in hand:
                return True
            items = fingers if over == "fingers" else contacts
            return bool(items) and all(x is not None and getattr(x, per_attr) is not None for x in items)

        has_J = J is not None or per_finger
        # what each source needs and what it would ignore
        if source in ("joints", "series") and not has_J:
            raise self.error(f"source {source!r} needs the hand Jacobian: give each contact a finger (D–H joints or "
                             "a jacobian) or modal.jacobian", self.p("contacts") if contacts_d else self.path)
        if source in ("joints", "series") and not have("joint_stiffness", "stiffness"):
            bare = next((f for f in fingers if f is not None and f.stiffness is None), None)
            if bare is not None and bare.frames is not None:
                raise self.error(f"source {source!r} needs the joint stiffness K_θ of every joint "
                                 "(hand.joints.<joint>.stiffness or hand.joint_defaults.stiffness)", bare.path)
            raise self.error(f"source {source!r} needs the joint stiffness K_θ of every joint (per joint, "
                             "joint_defaults.stiffness, finger joint_stiffness or modal.joint_stiffness)",
                             self._missing_path(fingers, "stiffness", "joint_stiffness"))
        if source in ("contacts", "series") and not have("contact_stiffness", "stiffness", "contacts"):
            raise self.error(f"source {source!r} needs the contact stiffness K_c of every contact (contact "
                             "stiffness or modal.contact_stiffness)",
                             self._missing_contact(contacts, "stiffness", "contact_stiffness"))
        if source == "joints":
            for key, attr in (("contact_stiffness", "stiffness"), ("contact_damping", "damping")):
                self._unused_contact(d, contacts, key, attr, source)
        if source == "contacts":
            for key, attr in (("joint_stiffness", "stiffness"), ("joint_damping", "damping")):
                self._unused_joint(d, fingers if per_finger else [], key, attr, source)
        if source == "series":
            jd = have("joint_damping", "damping")
            cd = have("contact_damping", "damping", "contacts")
            if jd != cd:
                raise self.error("the series model puts contact and joint damping in series: give both (a zero "
                                 "damper in series makes the combination zero) or neither",
                                 self.p("joint_damping" if cd else "contact_damping"))
            if per_finger and "joint_stiffness" not in hand:
                for i, f in enumerate(fingers):
                    lam = smallest_eigenvalue(f.stiffness)
                    self.check(lam > 0, self.p("contacts", i, "finger"),
                               lambda k, lam=lam: "the series model needs joint stiffness > 0 (it inverts K_q), "
                                                  f"got a minimum eigenvalue {lam[k]:g}")
            if contacts and "contact_stiffness" not in hand:
                for i, c in enumerate(contacts):
                    self.check(smallest_eigenvalue(c.stiffness) > 0, self.p("contacts", i, "stiffness"),
                               "the series model needs positive definite contact stiffness (it inverts K_c)")
        grasp_map = d.get("grasp_map", "theory")
        extra = {}
        if self.hand is not None and any(c.finger is not None and c.finger.frames is not None for c in contacts):
            used = {n for c in contacts if c.finger is not None and c.finger.frames is not None
                    for n in self.hand.finger(c.finger.hand).joint_names}
            urdf = [n for hf in self.hand.fingers for n, dmp in zip(hf.joint_names, hf.damping)
                    if n in used and dmp is not None and dmp[1] == ""]
            inertial = kw["finger_inertia"] and any(c.finger is not None and c.finger.frames is not None
                                                    and c.finger.link_masses is not None for c in contacts)
            extra["hand"] = (f"fingers from {self.hand.urdf or self.hand.file}" + (
                f"; joint damping from its <dynamics damping> for {', '.join(urdf)}" if urdf else "") + (
                "; finger link inertia (eq. 37) from its <inertial> elements" if inertial else ""))
        return ModalModel(extra=extra, contacts=contacts, grasp_matrix=W, jacobian=J,
                          joint_stiffness=hand.get("joint_stiffness"), joint_damping=hand.get("joint_damping"),
                          joint_inertia=hand.get("joint_inertia"), contact_stiffness=hand.get("contact_stiffness"),
                          contact_damping=hand.get("contact_damping"), joint_kinds=kinds, grasp_map=grasp_map, **kw)

    def _missing_path(self, fingers, attr, key) -> str:
        for i, f in enumerate(fingers):
            if f is None or getattr(f, attr) is None:
                return self.p("contacts", i, "finger")
        return self.path

    def _missing_contact(self, contacts, attr, key) -> str:
        for i, c in enumerate(contacts):
            if getattr(c, attr) is None:
                return self.p("contacts", i)
        return self.path

    def _unused_contact(self, d, contacts, key, attr, source):
        if key in d:
            raise self.error(f"{key} is not used by source {source!r} (eq. 28 uses the joints; use source "
                             "'contacts' or 'series')", self.p(key))
        for i, c in enumerate(contacts):
            if getattr(c, attr) is not None:
                raise self.error(f"contact {attr} is not used by source {source!r} (eq. 28 uses the joints; use "
                                 "source 'contacts' or 'series')", self.p("contacts", i, attr))

    def _unused_joint(self, d, fingers, key, attr, source):
        if key in d:
            raise self.error(f"{key} is not used by source {source!r} (eq. 27 uses the contacts; use source "
                             "'joints' or 'series')", self.p(key))
        raw = self.b.doc.data[KEY].get("contacts", [])
        for i, f in enumerate(fingers):
            if f is not None and f.frames is None and getattr(f, attr) is not None:  # a hand's gains serve all
                fd = raw[i].get("finger", {})
                where = self.p("contacts", i, "finger")
                if f"joint_{attr}" in fd:
                    where = join_path(where, f"joint_{attr}")
                elif attr in fd.get("joint_defaults", {}):
                    where = join_path(join_path(where, "joint_defaults"), attr)
                else:
                    j = next((j for j, jd in enumerate(fd.get("joints", [])) if attr in jd), None)
                    if j is not None:
                        where = join_path(join_path(join_path(where, "joints"), j), attr)
                raise self.error(f"joint {attr} is not used by source {source!r} (eq. 27 uses the contacts; use "
                                 "source 'joints' or 'series')", where)

    # -- object ---------------------------------------------------------------------------
    def object_inertia(self, body) -> None:
        obj_d = self.b.doc.data.get("object", {})
        object_mass_check(self.b, body.mass, "object.mass" if "mass" in obj_d else "object")
        J = body.inertia
        if J is None or np.shape(J)[-2:] != (3, 3):  # (3, 3), or (P, 3, 3) with a swept entry
            raise self.error("a spatial modal analysis needs object.inertia as the 3 × 3 inertia tensor about the "
                             "centroid in the object frame (kg·m²)", "object.inertia" if J is not None else "object")
        inertia_tensor_checks(self.b, J)

    # -- contacts and fingers ---------------------------------------------------------------
    def contact(self, c: dict, path: str, source: str, need_position: bool, reach: float, i: int) -> ModalContact:
        name = str(c.get("name", i + 1))
        position = None
        hf = None
        if "hand" in c.get("finger", {}):
            hf = self.hand_finger(c["finger"], join_path(path, "finger"))
            if "position" in c:
                self.b.one_value(join_path(path, "position"))
                given = self.b.vector(c["position"], join_path(path, "position"), "length")
                gap = float(np.linalg.norm(given - hf.frames[-1, :3, 3]))
                if gap > reach:
                    raise self.error(f"the hand's finger {c['finger']['hand']!r} does not reach this contact: its "
                                     f"fingertip (with contact_offset) is {gap:.4g} m from the position (tolerance "
                                     f"{reach:g} m; see modal.reach_tolerance, or omit position to take the fingertip's)",
                                     join_path(path, "position"))
            elif need_position:
                c = {**c, "position": [float(v) for v in hf.frames[-1, :3, 3]]}
        if "position" in c:
            if not need_position:
                raise self.error("give contact positions or modal.grasp_matrix, not both", join_path(path, "position"))
            self.b.one_value(join_path(path, "position"))
            position = self.b.vector(c["position"], join_path(path, "position"), "length")
        elif need_position:
            raise self.error("missing required field 'position': the contact point P_i from the object centroid "
                             "(or give modal.grasp_matrix)", path)
        stiffness = damping = None
        if "stiffness" in c:
            stiffness = self.square_matrix(c["stiffness"], join_path(path, "stiffness"), 3, "3 (x, y, z)",
                                           pd=source == "series", quantity_name="stiffness")
        if "damping" in c:
            damping = self.square_matrix(c["damping"], join_path(path, "damping"), 3, "3 (x, y, z)", psd=True,
                                         quantity_name="damping")
        if hf is not None:
            finger = hf
        else:
            finger = self.finger(c["finger"], join_path(path, "finger"), position, reach) if "finger" in c else None
        return ModalContact(name=name, position=position, stiffness=stiffness, damping=damping, finger=finger,
                            path=path)

    def finger(self, f: dict, path: str, position, reach: float) -> SpatialFinger:
        has_j, has_dh = "jacobian" in f, "joints" in f
        if has_j == has_dh:
            raise self.error("give the finger's D–H 'joints', its 'jacobian' or a 'hand' finger" + (
                ", not both" if has_j else ""),
                             path)
        if has_j:
            for key in ("base_orientation", "base_position", "tip", "joint_defaults"):
                if key in f:
                    raise self.error(f"{key!r} belongs to a D–H finger; a finger given by its jacobian has none",
                                     join_path(path, key))
            self.b.one_value(join_path(path, "jacobian"))
            J = self.matrix(f["jacobian"], join_path(path, "jacobian"))
            if J.shape[0] != 3:
                raise self.error(f"a contact Jacobian has 3 rows (the contact point velocity), got {J.shape[0]} × "
                                 f"{J.shape[1]}", join_path(path, "jacobian"))
            N = J.shape[1]
            kinds = ("revolute",) * N
            per = {}
            for key in ("stiffness", "damping", "inertia"):
                fk = f"joint_{key}"
                per[key] = (self.square_matrix(f[fk], join_path(path, fk), N, f"one per joint ({N} joints)",
                                               psd=key != "stiffness", quantity_name=key) if fk in f else None)
            return SpatialFinger(n_joints=N, kinds=kinds, jacobian=J, stiffness=per["stiffness"],
                                 damping=per["damping"], inertia=per["inertia"], path=path)
        return self.dh_finger(f, path, position, reach)

    def hand_finger(self, f: dict, path: str) -> SpatialFinger:
        """A finger from the spec's hand: its URDF chain's frames in the object frame, the contact
        point at the fingertip (the frames' last origin), stiffness and damping per joint name."""
        hand = self.hand
        hpath = join_path(path, "hand")
        if hand is None:
            raise self.error("names a hand finger, but the spec has no hand section (hand.urdf, hand.fingers)", hpath)
        hf = hand.finger(f["hand"])
        if hf is None:
            raise self.error(f"no finger {f['hand']!r} in hand.fingers (fingers: {', '.join(hand.names)})", hpath)
        for key in f:
            if key != "hand":
                raise self.error(f"{key!r} belongs to a D–H or Jacobian finger; a hand finger takes its joints, "
                                 "stiffness and damping from the hand section", join_path(path, key))
        per = {}
        for key, vals in (("stiffness", hf.stiffness), ("damping", hf.damping)):
            given = [v for v in vals if v is not None]
            if given and len(given) != len(vals):
                j = [v is None for v in vals].index(True)
                raise self.error(f"no {key} for joint {hf.joint_names[j]!r} of the hand's finger {hf.name!r} (set "
                                 f"hand.joints.{hf.joint_names[j]}.{key} or hand.joint_defaults.{key})", hf.path)
            per[key] = np.diag([v[0] for v in vals]) if given else None
        frames = np.linalg.inv(hand.object_pose) @ hf.frames
        return SpatialFinger(n_joints=len(hf.joint_names), kinds=hf.kinds, frames=frames, tip=np.zeros(3), hand=hf.name,
                             base=frames[0], stiffness=per["stiffness"], damping=per["damping"], path=hf.path,
                             link_masses=hf.link_masses, link_coms=hf.link_coms, link_inertias=hf.link_inertias)

    def dh_finger(self, f: dict, path: str, position, reach: float) -> SpatialFinger:
        joints = f["joints"]
        N = len(joints)
        defaults = f.get("joint_defaults", {})
        dh = np.zeros((N, 4))
        kinds = []
        masses, coms, inertias = [], np.zeros((N, 3)), np.zeros((N, 3, 3))
        stiff, damp = [], []
        for j, jd in enumerate(joints):
            jp = join_path(join_path(path, "joints"), j)
            kinds.append(jd.get("type", "revolute"))
            for col, (key, kind) in enumerate((("a", "length"), ("alpha", "angle"), ("d", "length"),
                                               ("theta", "angle"))):
                self.b.one_value(join_path(jp, key))
                dh[j, col] = self.number(jd.get(key, 0.0), join_path(jp, key), kind)
            for key, out in (("stiffness", stiff), ("damping", damp)):
                if key in jd:
                    out.append((self.number(jd.get(key), join_path(jp, key), ge=0.0), join_path(jp, key)))
                elif key in defaults:
                    dp = join_path(join_path(path, "joint_defaults"), key)
                    out.append((self.number(defaults[key], dp, ge=0.0), dp))
                else:
                    out.append(None)
            masses.append(self.number(jd.get("mass", 0.0), join_path(jp, "mass"), ge=0.0))
            for key in ("com", "inertia"):  # spatial.joint_space_inertia takes one set for every point
                self.b.one_value(join_path(jp, key))
            if "com" in jd:
                coms[j] = self.b.vector(jd["com"], join_path(jp, "com"), "length")
            if "inertia" in jd:
                inertias[j] = self.square_matrix(jd["inertia"], join_path(jp, "inertia"), 3, "3", psd=True,
                                                 quantity_name="inertia")
        masses = stack_last(masses)  # (N,), or (P, N) with a swept mass
        per = {}
        for key, vals in (("stiffness", stiff), ("damping", damp)):
            fk = f"joint_{key}"
            given = [v for v in vals if v is not None]
            if fk in f:
                if given:
                    raise self.error(f"give {fk} or per-joint {key}, not both", join_path(path, fk))
                per[key] = self.square_matrix(f[fk], join_path(path, fk), N, f"one per joint ({N} joints)",
                                              psd=key == "damping", quantity_name=key)
            elif given:
                if len(given) != N:
                    j = [v is None for v in vals].index(True)
                    raise self.error(f"missing {key} (or set joint_defaults.{key} for the finger)",
                                     join_path(join_path(path, "joints"), j))
                per[key] = diagonal_of([v[0] for v in vals])
            else:
                per[key] = None
        inertia = None
        if "joint_inertia" in f:
            self.check(~(np.any(masses != 0, axis=-1) | np.any(inertias)), join_path(path, "joint_inertia"),
                       "give joint_inertia or link masses/inertias, not both")
            inertia = self.square_matrix(f["joint_inertia"], join_path(path, "joint_inertia"), N,
                                         f"one per joint ({N} joints)", psd=True, quantity_name="inertia")
        for key in ("tip", "base_orientation", "base_position"):
            self.b.one_value(join_path(path, key))
        tip = self.b.vector(f["tip"], join_path(path, "tip"), "length") if "tip" in f else np.zeros(3)
        R = rotation(self.b, f.get("base_orientation", []), join_path(path, "base_orientation"))
        base = np.eye(4)
        base[:3, :3] = R
        local = dh_frames(np.eye(4), dh[:, 0], dh[:, 1], dh[:, 2], dh[:, 3])[-1]
        tip_in_base = local[:3, :3] @ tip + local[:3, 3]
        if "base_position" in f:
            base[:3, 3] = self.b.vector(f["base_position"], join_path(path, "base_position"), "length")
            if position is not None:
                reached = R @ tip_in_base + base[:3, 3]
                gap = float(np.linalg.norm(reached - position))
                if gap > reach:
                    raise self.error(f"the finger does not reach its contact: the fingertip is {gap:.4g} m from "
                                     f"the contact position (tolerance {reach:g} m; see modal.reach_tolerance, or "
                                     "omit base_position to place the base)", join_path(path, "base_position"))
        elif position is None:
            raise self.error("a D–H finger needs base_position when the contact position is not given "
                             "(modal.grasp_matrix)", path)
        else:
            base[:3, 3] = position - R @ tip_in_base
        return SpatialFinger(n_joints=N, kinds=tuple(kinds), dh=dh, base=base, tip=tip, stiffness=per["stiffness"],
                             damping=per["damping"], inertia=inertia, link_masses=masses, link_coms=coms,
                             link_inertias=inertias, path=path)

    def response(self, r: dict, n: int, planar: bool) -> ModalResponse:
        path = self.p("response")
        kinds = ["length", "length", "angle"] if planar else ["angle"] * 3 + ["length"] * 3
        out = {}
        for key in ("displacement", "velocity"):
            if key in r:
                vals = r[key]
                if len(vals) != n:
                    raise self.error(f"expected {n} values ({'x, y, ζ' if planar else 'φx, φy, φz, x, y, z'}), got "
                                     f"{len(vals)}", join_path(path, key))
                out[key] = np.array([self.number(v, join_path(join_path(path, key), i),
                                                 kinds[i] if key == "displacement" else None)
                                     for i, v in enumerate(vals)])
            else:
                out[key] = np.zeros(n)
        duration = self.number(r["duration"], join_path(path, "duration"), gt=0.0)
        return ModalResponse(displacement=out["displacement"], velocity=out["velocity"], duration=duration,
                             samples=int(r.get("samples", DEFAULT_SAMPLES)), path=path)

    # -- numbers ----------------------------------------------------------------------------
    def values(self, vals: list, path: str, n: int, what: str, ge: float | None = None) -> np.ndarray:
        if len(vals) != n:
            raise self.error(f"expected {n} values ({what}), got {len(vals)}", path)
        return np.array([self.number(v, join_path(path, i), ge=ge) for i, v in enumerate(vals)])

    def matrix(self, rows: list, path: str) -> np.ndarray:
        """A rectangular matrix (list of rows of quantities)."""
        self.matrix_form(rows, path)
        return np.array([[self.number(v, join_path(join_path(path, i), j)) for j, v in enumerate(r)]
                         for i, r in enumerate(rows)])

    def matrix_form(self, rows: list, path: str) -> None:
        """A matrix written as a list of rows of one length."""
        if not all(isinstance(r, list) for r in rows):
            raise self.error("expected a matrix as a list of rows", path)
        widths = {len(r) for r in rows}
        if len(widths) != 1:
            raise self.error(f"the rows have different lengths ({', '.join(map(str, sorted(widths)))})", path)

    def square_matrix(self, value, path: str, n: int, what: str, *, psd: bool = False, pd: bool = False,
                      quantity_name: str = "value") -> np.ndarray:
        """n × n from a number (× E), a list (the diagonal) or rows (full, symmetric); (P, n, n)
        when an entry is swept (an off-diagonal one is built point by point).

        Diagonal entries must be >= 0 (> 0 with ``pd``); a full matrix must be symmetric, and
        positive semidefinite with ``psd`` (damping, inertia) or definite with ``pd``.
        """
        bound = dict(gt=0.0) if pd else dict(ge=0.0)
        if not isinstance(value, list):
            return np.asarray(self.number(value, path, **bound))[..., None, None] * np.eye(n)
        if all(not isinstance(v, list) for v in value):
            if len(value) != n:
                raise self.error(f"expected {what}: {n} diagonal entries or an {n} × {n} matrix, got {len(value)} "
                                 "entries", path)
            return diagonal_of([self.number(v, join_path(path, i), **bound) for i, v in enumerate(value)])
        if not all(isinstance(v, list) for v in value):
            raise self.error("expected a list of numbers (the diagonal) or a list of rows, not a mix", path)
        for i, row in enumerate(value):  # the sweep kept off-diagonal entries point by point
            for j in range(len(row)):
                if j != i:
                    self.b.one_value(join_path(join_path(path, i), j))
        self.matrix_form(value, path)
        M = self.b.matrix(value, path)
        if M.shape[-2:] != (n, n):
            raise self.error(f"expected {what}: an {n} × {n} matrix, got {M.shape[-2]} × {M.shape[-1]}", path)
        Mt = np.swapaxes(M, -1, -2)
        scale = np.max(np.abs(M), axis=(-2, -1))
        self.check(np.all(np.abs(M - Mt) <= (1e-9 * scale)[..., None, None], axis=(-2, -1)), path,
                   f"the {quantity_name} matrix must be symmetric")
        M = 0.5 * (M + Mt)
        if psd or pd:
            definiteness_checks(self.b, path, M, quantity_name, pd=pd, psd=psd)
        return M


def smallest_eigenvalue(M) -> np.ndarray:
    """λ_min of a symmetric matrix (n, n) or of a stack (P, n, n), as (1,) or (P,)."""
    return np.linalg.eigvalsh(M)[..., 0].reshape(-1)


# --- the section's checks on stacks (``rej``: the builder, or a Rejections; the planar-source sweep uses them) ---

def definiteness_checks(rej, path: str, M: np.ndarray, quantity_name: str, *, pd: bool, psd: bool):
    """A full symmetric matrix (n, n) or stack (P, n, n): positive definite with ``pd``, positive
    semidefinite (smallest eigenvalue ≥ −1e-12·max|M|) with ``psd`` or ``pd``. ``rej``: a
    builder (raises the first failure, or records it per point) or a Rejections."""
    lam = smallest_eigenvalue(M)
    scale = np.max(np.abs(M), axis=(-2, -1)).reshape(-1)
    if pd:
        rej.check(lam > 0, path, lambda i: f"the {quantity_name} matrix must be positive definite, its smallest "
                                           f"eigenvalue is {lam[i]:.4g}")
    neg = "negative damping: " if quantity_name == "damping" else ""
    rej.check(lam >= -1e-12 * np.maximum(scale, 0.0), path,
              lambda i: f"{neg}the {quantity_name} matrix must be positive semidefinite, it has the eigenvalue "
                        f"{lam[i]:.4g}")
    return rej


def object_mass_check(rej, mass, path: str = "object.mass"):
    """The object's mass (kg) must be > 0, else the inertia matrix I is singular."""
    rej.check(np.asarray(mass, float) > 0, path,
              "a modal analysis needs the object's mass > 0 (else the inertia matrix I is singular)")
    return rej


def planar_inertia_check(rej, inertia):
    """The planar object's moment of inertia about z (kg·m²) must be > 0."""
    v = np.atleast_1d(np.asarray(inertia, float))
    rej.check(v > 0, "object.inertia", lambda i: f"the object's moment of inertia must be > 0 (else I is singular), "
                                                 f"got {v[i if v.size > 1 else 0]:g} kg·m²")
    return rej


def inertia_tensor_checks(rej, J: np.ndarray):
    """The object's inertia tensor (3, 3) or stack (P, 3, 3) kg·m²: symmetric, positive definite."""
    J = np.asarray(J, float).reshape((-1, 3, 3))
    scale = np.max(np.abs(J), axis=(-2, -1))
    symmetric = np.all(np.abs(J - np.swapaxes(J, -1, -2)) <= 1e-12 * scale[..., None, None], axis=(-2, -1))
    rej.check(symmetric, "object.inertia", "the inertia tensor must be symmetric")
    lam = np.linalg.eigvalsh(0.5 * (J + np.swapaxes(J, -1, -2)))
    rej.check(lam[..., 0] > 1e-12 * np.maximum(lam[..., -1], 0.0), "object.inertia",
              lambda i: f"the inertia tensor is singular or not positive definite (eigenvalues "
                        f"{', '.join(f'{v:.4g}' for v in lam[i])} kg·m²): the inertia matrix I would be singular")
    return rej


def diagonal_of(values: list) -> np.ndarray:
    """diag(values) of numbers read one by one: (n, n), or (P, n, n) when one is a (P,) stack."""
    return diagonal(stack_last(values))
