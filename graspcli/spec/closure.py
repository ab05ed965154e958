"""The ``contacts`` section: a contact set for the ``closure`` analyzer (docs/closure.md).

Schema fragment, the closure analyzer's options and the builder of :class:`ContactSet`, with
the checks JSON Schema cannot express: one dimension for every position, normal and force,
non-zero normals (normalised here), soft contacts only in space, at least one contact.

The closure analyzer also takes its contacts from the ``planar`` and ``contact_dynamics``
sections (:mod:`graspcli.analyzers.closure`); for those the friction model comes from the
analyzer's options (``mu``, ``model``, ``gamma``, ``per_contact``), as those sections carry none.

Conventions (SI): positions in the object frame, m; normals point into the object (the
direction a pushing finger pushes); forces are those of the fingers on the object, in the
object frame, N; torques about the centre of mass — ``object.com`` when given, else the
object frame's origin.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from graspcli.spec.fields import LENGTH, NAME, obj, quantity
from graspcli.spec.leaves import stack_last, stack_rows
from graspcli.spec.load import join_path

KEY = "contacts"
#: The builder states its checks with ``b.check`` and computes on leaves that may be (P,) arrays
#: (:mod:`graspcli.spec.stack`), its options too: a sweep of μ, positions or the torque length
#: builds the section once for all its points.
STACKABLE = True
STACKABLE_OPTIONS = True
ANALYZER = "closure"
MODELS = ("frictionless", "point", "soft")
#: Cone edges of a spatial contact's linearised friction cone when not set.
DEFAULT_EDGES = 8

_VECTOR = {"type": "array", "items": {"type": ["number", "string"]}, "minItems": 2, "maxItems": 3}
_MU = quantity("Coulomb friction coefficient μ (|f_t| ≤ μ f_n), 1; >= 0.", minimum=0)
_GAMMA = quantity("Torsional friction coefficient γ of a soft contact (|m_n| ≤ γ f_n), m; >= 0.", "m, mm",
                  minimum=0)
_MODEL = {"enum": list(MODELS), "description": "Contact model: frictionless (normal force only), point (hard "
          "finger, Coulomb friction μ) or soft (point plus a torsional moment about the normal, γ; spatial only)."}

CONTACT = obj({
    "name": NAME,
    "hand": {"type": "string", "minLength": 1, "description": "Instead of position and normal: the finger of the "
             "spec's hand (hand.fingers[].name) whose fingertip (with contact_offset) and contact normal, in the "
             "object frame of hand.object_pose, make this contact; planar sets take x and y (docs/urdf.md)."},
    "position": {**_VECTOR, "items": LENGTH, "description": "Contact point in the object frame, m: [x, y] "
                 "(planar) or [x, y, z] (spatial)."},
    "normal": {**_VECTOR, "description": "Inward normal of the object at the contact (the direction a "
               "pushing finger pushes), any length but not zero; normalised."},
    "model": {**_MODEL, "description": _MODEL["description"] + " Default: contacts.model."},
    "mu": {**_MU, "description": _MU["description"] + " Default: contacts.mu."},
    "gamma": {**_GAMMA, "description": _GAMMA["description"] + " Default: contacts.gamma."},
    "force": {**_VECTOR, "description": "The finger's force on the object at this contact, object frame, N "
              "(optional): checked against its friction cone (|f_t| / (μ f_n))."},
}, (), "One contact: point and inward normal (or a hand finger), model.")

SCHEMA = obj({
    "dimension": {"enum": ["planar", "spatial"], "description": "planar (wrenches f_x, f_y, τ) or spatial "
                  "(6-D wrenches); default planar."},
    "model": {**_MODEL, "description": _MODEL["description"] + " Default point."},
    "mu": {**_MU, "description": _MU["description"] + " Default 0 (frictionless)."},
    "gamma": {**_GAMMA, "description": _GAMMA["description"] + " Default 0."},
    "points": {"type": "array", "items": CONTACT, "minItems": 1, "description": "The contacts."},
}, ("points",), "A set of contacts on the object: the closure analyzer (force closure, Ferrari–Canny ε).")

OPTIONS = obj({
    "edges": {"type": "integer", "minimum": 3, "description": "Edges m of each spatial friction cone's "
              "linearisation (the inscribed pyramid holds the cone of μ cos(π/m)); default 8. Planar cones "
              "are exact with 2."},
    "torque_length": quantity("Characteristic length L, m; > 0: moments enter the wrench space as τ/L. "
                              "Default: the largest distance from the centre of mass to a contact.", "m, mm",
                              exclusiveMinimum=0),
    "closure_rtol": quantity("|ε| below this (per unit normal force) counts as zero: verdict marginal; "
                             "default 1e-9.", exclusiveMinimum=0),
    "linf_max_points": {"type": "integer", "minimum": 1, "description": "ε_L∞ is computed when the "
                        "Minkowski sum has at most this many points, (edges + 1)^contacts; default 4096 "
                        "planar, 300 spatial (6-D hulls are slow)."},
    "mu": {**_MU, "description": _MU["description"] + " For contacts from the planar or contact_dynamics "
           "section; default 0 (frictionless). The contacts section sets its own."},
    "model": {**_MODEL, "description": _MODEL["description"] + " For contacts from other sections; default point."},
    "gamma": {**_GAMMA, "description": _GAMMA["description"] + " For contacts from other sections; default 0."},
    "per_contact": {"type": "object", "description": "Per contact name (a finger's or a contact's name): "
                    "mu, model, gamma overriding the defaults above.",
                    "additionalProperties": obj({"mu": _MU, "model": _MODEL, "gamma": _GAMMA})},
    "source": {"enum": ["contacts", "planar", "contact_dynamics"], "description": "The section whose contacts "
               "are analysed when the spec has several; default the first of contacts, planar, contact_dynamics."},
}, (), "Options of the closure analyzer.")

ANALYZER_OPTIONS = {ANALYZER: OPTIONS}
DEFAULT_OPTIONS = {"edges": DEFAULT_EDGES, "torque_length": None, "closure_rtol": 1e-9, "linf_max_points": None,
                   "mu": 0.0, "model": "point", "gamma": 0.0, "per_contact": {}, "source": None}
#: Sections the closure analyzer can read contacts from, in order of preference.
SOURCES = ("contacts", "planar", "contact_dynamics")
#: Any of these sections makes the closure analyzer available (graspcli.spec.build).
ANALYZER_SECTIONS = SOURCES


@dataclass(frozen=True)
class ClosureContact:
    """One contact of a :class:`ContactSet`, SI units."""

    name: str
    position: np.ndarray  # (d,) m, object frame ((P, d) where a stacked build sweeps it)
    normal: np.ndarray  # (d,) unit inward normal
    model: str  # frictionless | point | soft
    mu: float  # 1 (0 for frictionless); (P,) where swept
    gamma: float = 0.0  # m (soft only)
    force: np.ndarray | None = None  # (d,) N, the finger's force on the object, object frame
    path: str = ""


@dataclass(frozen=True)
class ContactSet:
    """The contacts the closure analyzer works on (from any section), SI units."""

    contacts: tuple[ClosureContact, ...]
    dimension: int  # 2 planar, 3 spatial
    center: np.ndarray  # (d,) m, the centre of mass: reference point of the moments
    source: str = KEY  # the spec section they came from
    path: str = KEY
    #: field path of each contact's μ as a spec field ("" where it comes from options)
    mu_paths: tuple[str, ...] = ()

    @property
    def positions(self) -> np.ndarray:
        """(n, d) m, or (P, n, d) in a stacked build that sweeps a position."""
        return stack_rows([c.position for c in self.contacts])

    @property
    def normals(self) -> np.ndarray:
        return stack_rows([c.normal for c in self.contacts])

    @property
    def mu(self) -> np.ndarray:
        """(n,), or (P, n) in a stacked build that sweeps a μ."""
        return stack_last([c.mu for c in self.contacts])

    @property
    def gamma(self) -> np.ndarray:
        return stack_last([c.gamma if c.model == "soft" else 0.0 for c in self.contacts])

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(c.name for c in self.contacts)


def friction_of(model: str, mu: float, gamma: float) -> tuple[float, float]:
    """(μ, γ) as a contact model uses them: frictionless has none, point no torsion."""
    if model == "frictionless":
        return 0.0, 0.0
    return mu, (gamma if model == "soft" else 0.0)


def build_options(b, name: str, opts: dict, path: str) -> dict:
    """The closure options with expressions evaluated and defaults filled in."""
    out = {**DEFAULT_OPTIONS, "per_contact": {}}
    out.update({k: v for k, v in opts.items() if k != "per_contact"})
    if "torque_length" in opts:
        out["torque_length"] = b.number(opts["torque_length"], join_path(path, "torque_length"), "length", gt=0.0)
    if "closure_rtol" in opts:
        out["closure_rtol"] = b.number(opts["closure_rtol"], join_path(path, "closure_rtol"), gt=0.0)
    if "mu" in opts:
        out["mu"] = b.number(opts["mu"], join_path(path, "mu"), ge=0.0)
    if "gamma" in opts:
        out["gamma"] = b.number(opts["gamma"], join_path(path, "gamma"), "length", ge=0.0)
    ppath = join_path(path, "per_contact")
    for cname, entry in (opts.get("per_contact") or {}).items():
        epath = join_path(ppath, cname)
        entry = dict(entry or {})
        for key, kind in (("mu", None), ("gamma", "length")):
            if key in entry:
                entry[key] = b.number(entry[key], join_path(epath, key), kind, ge=0.0)
        out["per_contact"][cname] = entry
    raw = b.doc.data if isinstance(b.doc.data, dict) else {}
    if KEY in raw and out["source"] in (None, KEY):
        for key in ("mu", "model", "gamma", "per_contact"):
            if key in opts:
                raise b.error(f"the contacts section sets its own friction: use contacts.{key if key != 'per_contact' else 'points[i]'} "
                              "(the option applies to contacts from the planar or contact_dynamics section)",
                              join_path(path, key))
    return out


def build(b, data: dict, path: str, common: dict) -> ContactSet:
    """The validated contact set; ``common`` holds the spec's ``gravity`` and ``object``."""
    spatial = data.get("dimension", "planar") == "spatial"
    d = 3 if spatial else 2
    model0 = data.get("model", "point")
    mu0 = b.number(data.get("mu", 0.0), join_path(path, "mu"), ge=0.0)
    gamma0 = b.number(data.get("gamma", 0.0), join_path(path, "gamma"), "length", ge=0.0)
    com = common["object"].com
    if com is not None and np.shape(com)[-1] != d:
        raise b.error(f"expected {d} components for a {data.get('dimension', 'planar')} contact set, got "
                      f"{np.shape(com)[-1]}", "object.com")
    center = np.zeros(d) if com is None else np.asarray(com, float)
    ppath = join_path(path, "points")
    contacts, names, mu_paths = [], set(), []
    for i, c in enumerate(data["points"]):
        cpath = join_path(ppath, i)
        name = str(c.get("name", c.get("hand", i + 1)))
        if name in names:
            raise b.error(f"duplicate contact name {name!r}", join_path(cpath, "name"))
        names.add(name)
        if "hand" in c:
            c = {**c, **_hand_contact(b, common.get("hand"), c, cpath, d)}
        for key in ("position", "normal"):
            if key not in c:
                raise b.error(f"missing required field {key!r} (or name a hand finger: hand)", cpath)
        vec = {}
        for key in ("position", "normal", "force"):
            if key not in c:
                continue
            if len(c[key]) != d:
                raise b.error(f"expected {d} components ({'[x, y, z]' if spatial else '[x, y]'}) for a "
                              f"{'spatial' if spatial else 'planar'} contact set (contacts.dimension), got "
                              f"{len(c[key])}", join_path(cpath, key))
            vec[key] = b.vector(c[key], join_path(cpath, key), "length" if key == "position" else None)
        norm = np.linalg.norm(vec["normal"], axis=-1, keepdims=True)
        b.check(norm > 0, join_path(cpath, "normal"), "the normal must not be zero (expected the inward normal of "
                "the object)")
        model = c.get("model", model0)
        if model == "soft" and not spatial:
            raise b.error("a soft contact's torsional moment acts about the normal, which lies in the plane: "
                          "expected model point or frictionless for a planar contact set (or dimension: spatial)",
                          join_path(cpath, "model") if "model" in c else join_path(path, "model"))
        mu = b.number(c["mu"], join_path(cpath, "mu"), ge=0.0) if "mu" in c else mu0
        gamma = b.number(c["gamma"], join_path(cpath, "gamma"), "length", ge=0.0) if "gamma" in c else gamma0
        mu, gamma = friction_of(model, mu, gamma)
        mu_paths.append(join_path(cpath, "mu") if "mu" in c else join_path(path, "mu"))
        contacts.append(ClosureContact(name=name, position=vec["position"], normal=vec["normal"] / norm,
                                       model=model, mu=mu, gamma=gamma, force=vec.get("force"), path=cpath))
    return ContactSet(contacts=tuple(contacts), dimension=d, center=center, source=KEY, path=path,
                      mu_paths=tuple(mu_paths))


def _hand_contact(b, hand, c: dict, path: str, d: int) -> dict:
    """position and normal of a contact from a hand finger, in the object frame (hand.object_pose);
    a planar set takes x and y and needs the normal in the plane."""
    hpath = join_path(path, "hand")
    if hand is None:
        raise b.error("names a hand finger, but the spec has no hand section (hand.urdf, hand.fingers)", hpath)
    hf = hand.finger(c["hand"])
    if hf is None:
        raise b.error(f"no finger {c['hand']!r} in hand.fingers (fingers: {', '.join(hand.names)})", hpath)
    for key in ("position", "normal"):
        if key in c:
            raise b.error(f"{key!r} comes from the hand finger {hf.name!r}: give one or the other",
                          join_path(path, key))
    if hf.normal is None:
        raise b.error(f"finger {hf.name!r} has no contact normal: give hand.fingers[].normal or a non-zero "
                      "contact_offset (its direction is the normal)", hf.path)
    X_inv = np.linalg.inv(hand.object_pose)
    p = X_inv[:3, :3] @ hf.frames[-1, :3, 3] + X_inv[:3, 3]
    n = X_inv[:3, :3] @ hf.normal
    if d == 2 and abs(n[2]) > 1e-9:
        raise b.error(f"the contact normal of hand finger {hf.name!r} leaves the x–y plane (object frame: "
                      f"{n[0]:.4g} {n[1]:.4g} {n[2]:.4g}); use dimension: spatial", hpath)
    return {"position": [float(v) for v in p[:d]], "normal": [float(v) for v in n[:d]]}
