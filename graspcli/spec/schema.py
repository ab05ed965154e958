"""The spec format as JSON Schema (draft-07), and validation with readable messages.

The schema is built here, in one place; ``schemas/grasp-spec.schema.json`` is its committed
rendering (``graspcli schema > schemas/grasp-spec.schema.json``; a test keeps the two equal),
so editors using yaml-language-server validate and complete specs. Everything is strict:
an unknown key is an error with a "did you mean" hint.
"""

from __future__ import annotations

from functools import lru_cache
from typing import TYPE_CHECKING

from graspcli import SPEC_FORMAT_VERSION
from graspcli.errors import SpecError
from graspcli.spec import sections
from graspcli.spec.fields import LENGTH, obj, quantity
from graspcli.spec.load import Document, join_path
from graspcli.spec.validity import is_valid

if TYPE_CHECKING:
    import jsonschema

SCHEMA_ID = "https://graspcli.invalid/schemas/grasp-spec.schema.json"



#: The hand section's key (:data:`graspcli.spec.hand.KEY`; a test keeps the two equal).
HAND_KEY = "hand"


@lru_cache(maxsize=1)
def spec_schema() -> dict:
    """The JSON Schema of spec format version 1."""
    from graspcli.spec import hand

    return _schema(hand.SCHEMA)


@lru_cache(maxsize=1)
def _schema_without_hand() -> dict:
    """:func:`spec_schema` less the hand section's entry: a spec without a ``hand`` key is valid
    against it exactly when it is valid against the whole schema (the entry is the top-level
    mapping's ``properties.hand``, and nothing else in the schema refers to it), and it spares a
    spec without a hand the hand section's URDF reader (xml.etree) at start-up."""
    return _schema(None)


def _schema(hand_schema: dict | None) -> dict:
    return {
        "$schema": "http://json-schema.org/draft-07/schema#",
        "$id": SCHEMA_ID,
        "title": "graspcli grasp specification",
        "description": "One grasp per file. SI units throughout (m, rad, N, N·m, kg).",
        **obj({
            "format_version": {"const": SPEC_FORMAT_VERSION, "description": "Spec format version."},
            "name": {"type": "string", "minLength": 1},
            "description": {"type": "string"},
            "gravity": {"type": "array", "items": {"type": ["number", "string"]}, "minItems": 2, "maxItems": 3,
                        "description": "Gravitational acceleration in the base frame, m/s², e.g. [0, -9.81]. Default 0."},
            "object": obj({
                "mass": quantity("kg; >= 0.", minimum=0),
                "inertia": {"description": "kg·m²: a number (planar, about z), or a 3×3 matrix as three "
                                           "rows or as its diagonal [I1, I2, I3] (principal axes on the "
                                           "object frame's).",
                            "type": ["number", "string", "array"], "minimum": 0,
                            "items": {"type": ["array", "number", "string"], "items": {"type": ["number", "string"]},
                                      "minItems": 3, "maxItems": 3},
                            "minItems": 3, "maxItems": 3},
                "com": {"type": "array", "items": LENGTH, "minItems": 2, "maxItems": 3,
                        "description": "Centre of mass, m, where a model takes it separately from the object frame."},
            }, (), "The grasped object."),
            **({HAND_KEY: hand_schema} if hand_schema is not None else {}),
            **{section.KEY: section.SCHEMA for section in sections.SECTIONS},
            "analyses": {
                "type": "object", "additionalProperties": False,
                "description": "Analyzers to run with their options; omitted: every analyzer whose model is given.",
                "properties": {name: options for section in sections.SECTIONS
                               for name, options in section.ANALYZER_OPTIONS.items()},
            },
        }, ("format_version", "name")),
    }


def schema_json() -> str:
    """The schema as the text of ``schemas/grasp-spec.schema.json``."""
    import json  # here: reading a spec needs the schema as data, not as text

    return json.dumps(spec_schema(), indent=2, ensure_ascii=False) + "\n"


@lru_cache(maxsize=1)
def _validator() -> jsonschema.Draft7Validator:
    """The jsonschema validator, built once per process and only for a spec that is invalid
    (a valid one is recognised by :func:`graspcli.spec.validity.is_valid` without jsonschema)."""
    import jsonschema

    return jsonschema.Draft7Validator(spec_schema())


def field_schema(path: list) -> dict:
    """The schema of the field at ``path`` (keys, int indices or "*"); {} when there is none.

    Follows ``properties`` (or ``additionalProperties`` for keys it does not list) and ``items``,
    looking also into the ``if``/``then``/``else``,
    ``anyOf``, ``oneOf`` and ``allOf`` branches where a section builds its fields that way.
    """
    node = spec_schema()
    for part in path:
        node = _child_schema(node, part)
    return node


def _child_schema(node: dict, part) -> dict:
    key = "items" if isinstance(part, int) or part == "*" else "properties"
    direct = node.get("items", {}) if key == "items" else node.get("properties", {}).get(part)
    if not direct and key == "properties" and isinstance(node.get("additionalProperties"), dict):
        direct = node["additionalProperties"]  # a mapping by name (hand.joint_values.<joint>)
    if direct:
        return direct if isinstance(direct, dict) else {}
    for branch in ("then", "else", "if"):
        if isinstance(node.get(branch), dict):
            found = _child_schema(node[branch], part)
            if found:
                return found
    for branch in ("anyOf", "oneOf", "allOf"):
        for sub in node.get(branch, ()):
            found = _child_schema(sub, part) if isinstance(sub, dict) else {}
            if found:
                return found
    return {}


def _describe_type(schema: dict) -> str:
    t = schema.get("type")
    if t == ["number", "string"]:
        return "a number or an expression string"
    names = {"object": "a mapping", "array": "a list", "number": "a number", "string": "a string",
             "boolean": "true or false", "integer": "an integer"}
    if "anyOf" in schema:
        kinds = [s.get("type", "value") for s in schema["anyOf"]]
        return " or ".join("an expression string" if k == "string" else names.get(k, str(k)) for k in kinds)
    if isinstance(t, list):
        return " or ".join(names.get(k, k) for k in t)
    return {"object": "a mapping", "array": "a list", "number": "a number", "string": "a string",
            "boolean": "true or false", "integer": "an integer"}.get(t, str(t))


def _message(err: jsonschema.ValidationError) -> tuple[str, list]:
    path = list(err.absolute_path)
    v = err.validator
    if v == "additionalProperties":
        allowed = list(err.schema.get("properties", {}))
        extra = [k for k in err.instance if k not in allowed]
        key = extra[0]
        import difflib  # here: only an invalid spec's message needs it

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
    if v in ("exclusiveMinimum", "minimum"):  # worded as the builder and the sweeps word a bound
        op = ">" if v == "exclusiveMinimum" else ">="
        got = _number_text(err.instance)
        return f"must be {op} {err.validator_value:g}, got {got}", path
    if v in ("minItems", "maxItems"):
        n = len(err.instance)
        lo = err.schema.get("minItems")
        hi = err.schema.get("maxItems")
        want = f"exactly {lo}" if lo == hi else (f"at least {lo}" if v == "minItems" else f"at most {hi}")
        return f"expected {want} item(s), got {n}", path
    if v in ("minProperties", "maxProperties") and "tx" in err.schema.get("properties", {}):
        return f"each transform step has exactly one of tx, ty, rz, t; got {err.instance!r}", path
    if v == "pattern":
        return f"{err.instance!r} is not allowed here: {err.schema.get('description', 'wrong form')}", path
    if v == "minLength":
        return "must not be empty", path
    return err.message, path


def _path_str(parts: list) -> str:
    out = ""
    for p in parts:
        out = join_path(out, p)
    return out


def _number_text(value) -> str:
    """A value as a bound's message shows it: ``-1`` for -1.0, shortened past float range.

    >>> _number_text(-1.0), _number_text(-10 ** 400)[:12]
    ('-1', '-10000000000')
    """
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return repr(value)
    try:
        return f"{value:g}"
    except OverflowError:  # an integer beyond float range
        text = str(value)
        return text if len(text) <= 24 else f"{text[:12]}… ({len(text.lstrip('-'))} digits)"


def _first_of(errors: list):
    """The top-level error best_match would pick, or the first one in document order that is the
    same violation of the same schema rule (``contacts[0]`` before ``contacts[2]``, as a sweep
    reports it)."""
    import jsonschema

    rank = jsonschema.exceptions.relevance
    top = jsonschema.exceptions.best_match(errors, key=rank)
    while top.parent is not None:
        top = top.parent
    return next((e for e in errors if e.validator == top.validator and list(e.schema_path) == list(top.schema_path)
                 and len(e.absolute_path) == len(top.absolute_path)), top)


def validate_document(doc: Document, file: str) -> None:
    """Raise SpecError for the first schema violation, with its field path and position."""
    if not isinstance(doc.data, dict):
        raise SpecError(f"expected a YAML mapping at the top level, got {type(doc.data).__name__}", file=file)
    if is_valid(doc.data, spec_schema() if HAND_KEY in doc.data else _schema_without_hand()):
        return
    import jsonschema

    errors = sorted(_validator().iter_errors(doc.data), key=lambda e: (len(list(e.absolute_path)), str(e.absolute_path)))
    if not errors:
        return
    err = jsonschema.exceptions.best_match([_first_of(errors), ], key=jsonschema.exceptions.relevance)
    # an anyOf over number/expression is clearer as its own message than as its best sub-error
    while err.parent is not None and err.parent.validator == "anyOf":
        err = err.parent
    message, parts = _message(err)
    path = _path_str(parts)
    line, col = doc.position(path)
    raise SpecError(message, file=file, path=path or None, line=line, column=col)
