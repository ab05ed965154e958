"""The spec format as JSON Schema (draft-07), and validation with readable messages.

The schema is built here, in one place; ``schemas/grasp-spec.schema.json`` is its committed
rendering (``graspcli schema > schemas/grasp-spec.schema.json``; a test keeps the two equal),
so editors using yaml-language-server validate and complete specs. Everything is strict:
an unknown key is an error with a "did you mean" hint.
"""

from __future__ import annotations

import difflib
import json
from functools import lru_cache

import jsonschema

from graspcli import SPEC_FORMAT_VERSION
from graspcli.errors import SpecError
from graspcli.spec.load import Document, join_path

SCHEMA_ID = "https://graspcli.invalid/schemas/grasp-spec.schema.json"

_EXPR = {"type": "string", "minLength": 1,
         "description": "an expression of numbers, + - * / ( ), pi, sqrt(), optionally with a unit"}


def _quantity(description: str, unit_hint: str | None = None, **bounds) -> dict:
    """A number, or a string expression (checked, bounds included, when the model is built)."""
    desc = description + (f" Strings may carry a unit: {unit_hint}." if unit_hint else
                          " May be an expression string such as \"2*pi\".")
    return {"description": desc, "type": ["number", "string"], **bounds}


def _obj(properties: dict, required: tuple[str, ...] = (), description: str = "") -> dict:
    out = {"type": "object", "additionalProperties": False, "properties": properties}
    if required:
        out["required"] = list(required)
    if description:
        out["description"] = description
    return out


LENGTH = _quantity("Length in m.", "m, cm, mm")
ANGLE = _quantity("Angle in rad.", "rad, deg (e.g. \"30 deg\", \"pi/6\")")

STEP = {
    "description": "One elementary step of a transform, applied left to right as in the paper: "
                   "tx/ty translate along the current x/y axis (m), rz rotates (rad), t: [x, y].",
    "type": "object", "minProperties": 1, "maxProperties": 1, "additionalProperties": False,
    "properties": {"tx": LENGTH, "ty": LENGTH, "rz": ANGLE,
                   "t": {"type": "array", "items": LENGTH, "minItems": 2, "maxItems": 2}},
}
TRANSFORM = {"description": "A planar transform as a list of steps, e.g. [{tx: 0.02}, {rz: 30 deg}].",
             "type": "array", "items": STEP}

POINT2 = {"type": "array", "items": LENGTH, "minItems": 2, "maxItems": 2, "description": "A point [x, y] in m."}

JOINT = _obj({
    "name": {"type": "string"},
    "type": {"enum": ["revolute", "prismatic"], "description": "Joint kind."},
    "transform": {**TRANSFORM, "description": "Fixed transform from the previous joint frame (or the "
                  "finger base) to this joint's frame, holding the joint's initial value. The joint "
                  "rotates about this frame's origin (revolute) or slides along its x-axis (prismatic)."},
    "stiffness": _quantity("Joint spring gain s_a: N·m/rad (revolute) or N/m (prismatic); > 0.", exclusiveMinimum=0),
    "damping": _quantity("Joint damping gain: N·m·s/rad or N·s/m; >= 0.", minimum=0),
    "mass": _quantity("Mass of the link carried by this joint, kg; >= 0.", minimum=0),
    "com": {**POINT2, "description": "Centre of mass of the link in this joint's frame, m."},
}, ("type",), "A joint of the finger chain; stiffness may come from joint_defaults.")

CONTACT = _obj({
    "object_frame": {**TRANSFORM, "description": "Contact frame Σ_Lo on the object surface, in the object "
                     "frame: x is the outward normal of the object, y the tangent."},
    "fingertip_frame": {**TRANSFORM, "description": "Fingertip contact frame Σ_Lf in the object frame "
                        "(as in the paper's tables: A_Lf^o); Σ_Lf is Σ_Lo turned by π. Give this or object_frame."},
    "kappa_object": _quantity("Curvature of the object surface at the contact, 1/m (> 0 convex, 0 flat, < 0 concave)."),
    "kappa_finger": _quantity("Curvature of the fingertip surface at the contact, 1/m."),
    "normal_force": _quantity("Magnitude of the normal force with which the finger pushes, N; > 0.", exclusiveMinimum=0),
    "tangential_force": _quantity("Tangential force f_y in Σ_Lf, N (pure rolling contact only)."),
}, ("kappa_object", "kappa_finger", "normal_force"), "The contact of the fingertip with the object.")

FINGER = _obj({
    "name": {"type": "string", "minLength": 1},
    "base": {**TRANSFORM, "description": "Finger base frame A_i0^b in the base frame. Omit it to place the "
             "base so that the chain meets its contact."},
    "joint_defaults": _obj({
        "stiffness": JOINT["properties"]["stiffness"], "damping": JOINT["properties"]["damping"],
        "mass": JOINT["properties"]["mass"]}, (), "Values used by every joint that does not set its own."),
    "joints": {"type": "array", "items": JOINT, "minItems": 1},
    "tip": {**TRANSFORM, "description": "Fingertip contact frame Σ_Lf in the last joint's frame (A_Lf^{iN})."},
    "contact": CONTACT,
}, ("joints", "tip", "contact"), "A finger: a serial chain of joints ending at a fingertip contact.")

PLANAR = _obj({
    "object_pose": {**TRANSFORM, "description": "Object frame (at its centre of mass) in the base frame, A_o^b."},
    "fingers": {"type": "array", "items": FINGER, "minItems": 1},
    "reach_tolerance": _obj({
        "position": _quantity("m; default 1e-6.", exclusiveMinimum=0),
        "angle": _quantity("rad; default 1e-6.", exclusiveMinimum=0)},
        (), "How closely each finger chain must meet its contact frame."),
}, ("fingers",), "A planar grasp by fingers with (redundant) joints: the sliding and rolling analyzers.")

PLANAR_OPTIONS = _obj({
    "weights": {"description": "The weight matrix M of eq. (69) as its diagonal [m_x, m_y, m_ζ] (ε = M ε'), "
                "e.g. [0.001, 0.001, pi/180] for mm, mm, deg. Adds H_M = Mᵀ H M and its eigenvalues.",
                "type": "array", "items": {"type": ["number", "string"]}, "minItems": 3, "maxItems": 3},
    "eigen_rtol": _quantity("An eigenvalue within rtol·max|λ| of zero counts as zero; default 1e-9.", exclusiveMinimum=0),
    "allow_unbalanced": {"type": "boolean", "description": "Analyze even when the grasp wrench G is not zero "
                         "(the verdict then describes a state that is not an equilibrium). Default false."},
    "equilibrium_rtol": _quantity("|G| must be below this times the largest finger force (N); default 1e-6.", exclusiveMinimum=0),
}, (), "Options of the sliding / rolling analyzer.")

ANALYZER_NAMES = ("sliding", "rolling")


@lru_cache(maxsize=1)
def spec_schema() -> dict:
    """The JSON Schema of spec format version 1."""
    return {
        "$schema": "http://json-schema.org/draft-07/schema#",
        "$id": SCHEMA_ID,
        "title": "graspcli grasp specification",
        "description": "One grasp per file. SI units throughout (m, rad, N, N·m, kg).",
        **_obj({
            "format_version": {"const": SPEC_FORMAT_VERSION, "description": "Spec format version."},
            "name": {"type": "string", "minLength": 1},
            "description": {"type": "string"},
            "gravity": {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 3,
                        "description": "Gravitational acceleration in the base frame, m/s², e.g. [0, -9.81]. Default 0."},
            "object": _obj({
                "mass": _quantity("kg; >= 0.", minimum=0),
                "inertia": {"description": "kg·m²: a number (planar, about z) or a 3×3 matrix.",
                            "anyOf": [{"type": "number", "minimum": 0},
                                      {"type": "array", "items": {"type": "array", "items": {"type": "number"},
                                                                  "minItems": 3, "maxItems": 3},
                                       "minItems": 3, "maxItems": 3}]},
                "com": {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 3,
                        "description": "Centre of mass, m, where a model takes it separately from the object frame."},
            }, (), "The grasped object."),
            "planar": PLANAR,
            "analyses": {
                "type": "object", "additionalProperties": False,
                "description": "Analyzers to run with their options; omitted: every analyzer whose model is given.",
                "properties": {name: PLANAR_OPTIONS for name in ANALYZER_NAMES},
            },
        }, ("format_version", "name")),
    }


def schema_json() -> str:
    """The schema as the text of ``schemas/grasp-spec.schema.json``."""
    return json.dumps(spec_schema(), indent=2, ensure_ascii=False) + "\n"


@lru_cache(maxsize=1)
def _validator() -> jsonschema.Draft7Validator:
    return jsonschema.Draft7Validator(spec_schema())


def _subschema_at(path: list) -> dict | None:
    node = spec_schema()
    for part in path:
        if isinstance(part, int):
            node = node.get("items", {})
        else:
            node = node.get("properties", {}).get(part, {})
    return node


def _describe_type(schema: dict) -> str:
    t = schema.get("type")
    if t == ["number", "string"]:
        return "a number or an expression string"
    if isinstance(t, list):
        return " or ".join(t)
    if "anyOf" in schema:
        kinds = [s.get("type", "value") for s in schema["anyOf"]]
        return " or ".join("an expression string" if k == "string" else f"a {k}" for k in kinds)
    return {"object": "a mapping", "array": "a list", "number": "a number", "string": "a string",
            "boolean": "true or false", "integer": "an integer"}.get(t, str(t))


def _message(err: jsonschema.ValidationError) -> tuple[str, list]:
    path = list(err.absolute_path)
    v = err.validator
    if v == "additionalProperties":
        allowed = list(err.schema.get("properties", {}))
        extra = [k for k in err.instance if k not in allowed]
        key = extra[0]
        close = difflib.get_close_matches(key, allowed, n=1, cutoff=0.6)
        hint = f" (did you mean {close[0]!r}?)" if close else f" (allowed: {', '.join(allowed)})"
        return f"unknown key {key!r}{hint}", path + [key]
    if v == "required":
        missing = [k for k in err.validator_value if k not in err.instance][0]
        desc = err.schema.get("properties", {}).get(missing, {}).get("description", "")
        return f"missing required field {missing!r}" + (f": {desc}" if desc else ""), path
    if v == "type":
        return f"expected {_describe_type(err.schema)}, got {err.instance!r}", path
    if v == "anyOf":
        return f"expected {_describe_type(err.schema)}, got {err.instance!r}", path
    if v == "enum":
        return f"expected one of {', '.join(map(repr, err.validator_value))}, got {err.instance!r}", path
    if v == "const":
        return f"expected {err.validator_value!r}, got {err.instance!r}", path
    if v == "exclusiveMinimum":
        return f"must be > {err.validator_value}, got {err.instance!r}", path
    if v == "minimum":
        return f"must be >= {err.validator_value}, got {err.instance!r}", path
    if v in ("minItems", "maxItems"):
        n = len(err.instance)
        lo = err.schema.get("minItems")
        hi = err.schema.get("maxItems")
        want = f"exactly {lo}" if lo == hi else (f"at least {lo}" if v == "minItems" else f"at most {hi}")
        return f"expected {want} item(s), got {n}", path
    if v in ("minProperties", "maxProperties") and "tx" in err.schema.get("properties", {}):
        return f"each transform step has exactly one of tx, ty, rz, t; got {err.instance!r}", path
    if v == "minLength":
        return "must not be empty", path
    return err.message, path


def _path_str(parts: list) -> str:
    out = ""
    for p in parts:
        out = join_path(out, p)
    return out


def validate_document(doc: Document, file: str) -> None:
    """Raise SpecError for the first schema violation, with its field path and position."""
    if not isinstance(doc.data, dict):
        raise SpecError(f"expected a YAML mapping at the top level, got {type(doc.data).__name__}", file=file)
    errors = sorted(_validator().iter_errors(doc.data), key=lambda e: (len(list(e.absolute_path)), str(e.absolute_path)))
    if not errors:
        return
    err = jsonschema.exceptions.best_match(errors, key=jsonschema.exceptions.relevance)
    # an anyOf over number/expression is clearer as its own message than as its best sub-error
    while err.parent is not None and err.parent.validator == "anyOf":
        err = err.parent
    message, parts = _message(err)
    path = _path_str(parts)
    line, col = doc.position(path)
    raise SpecError(message, file=file, path=path or None, line=line, column=col)
