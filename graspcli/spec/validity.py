"""Is a document valid against a JSON Schema (draft-07)? Yes or no, without jsonschema.

Importing jsonschema (with attrs, referencing and its bundled meta-schemas) costs every command
that reads a spec ~100 ms of start-up, most of ``graspcli analyze``'s own time. A valid spec
needs no error message, so :func:`is_valid` decides validity by itself for the keywords the
spec schema uses, with jsonschema's draft-07 semantics keyword by keyword (the type checker's
``number`` excludes booleans, ``integer`` admits integral floats, ``const``/``enum`` keep
``True`` apart from ``1``, a keyword applies only to instances of its type, ``if`` selects
``then``/``else``); only a document it rejects goes to jsonschema, which finds and words the
error (:func:`graspcli.spec.schema.validate_document`). A schema that uses a draft-07 keyword not
handled here is answered ``None`` (unknown), and the caller asks jsonschema. Keywords outside
draft-07 (``description``, ``title``, ``$id``…) are annotations, ignored as jsonschema ignores
them. ``tests/spec/test_validity.py`` compares the answers with jsonschema's on the example specs
and on random edits of them.
"""

from __future__ import annotations

import numbers
import re

#: the draft-07 keywords :func:`is_valid` evaluates
HANDLED = frozenset({
    "type", "properties", "additionalProperties", "required", "minProperties", "maxProperties",
    "items", "minItems", "maxItems", "const", "enum", "minimum", "maximum", "exclusiveMinimum",
    "exclusiveMaximum", "minLength", "maxLength", "pattern", "if", "then", "else",
})

TYPES = frozenset({"object", "array", "string", "boolean", "null", "number", "integer"})

#: every keyword jsonschema's Draft7Validator evaluates; the others are annotations
DRAFT7 = HANDLED | {
    "$ref", "additionalItems", "allOf", "anyOf", "contains", "dependencies", "format", "multipleOf",
    "not", "oneOf", "patternProperties", "propertyNames", "uniqueItems",
}


def is_valid(instance, schema: dict) -> bool | None:
    """True if ``instance`` (plain data: dict, list, str, int, float, bool, None) is valid
    against ``schema``, False if not, None if the schema uses a keyword not handled here."""
    if not supported(schema):
        return None
    return _valid(instance, schema)


def supported(schema) -> bool:
    """Whether every subschema of ``schema`` uses only keywords in :data:`HANDLED` (or annotations)."""
    # remembered by identity (the spec schema is one cached dict, walked once per process); the
    # schema is kept with its answer so that its id cannot be reused by another object
    key = id(schema)
    if key not in _SUPPORTED:
        _SUPPORTED[key] = (schema, _walk_supported(schema))
    return _SUPPORTED[key][1]


_SUPPORTED: dict[int, tuple[object, bool]] = {}


def _walk_supported(schema) -> bool:
    if isinstance(schema, bool):
        return True
    if not isinstance(schema, dict):
        return False
    if any(k in DRAFT7 and k not in HANDLED for k in schema):
        return False
    types = schema.get("type", [])
    if not set(types if isinstance(types, list) else [types]) <= TYPES:
        return False
    subs = list(schema.get("properties", {}).values())
    for key in ("items", "if", "then", "else", "additionalProperties"):
        if key in schema:
            value = schema[key]
            if key == "items" and isinstance(value, list):
                subs += value
            elif not (key == "additionalProperties" and isinstance(value, bool)):
                subs.append(value)
    return all(_walk_supported(s) for s in subs)


def _is_type(instance, name: str) -> bool:
    """jsonschema's draft-07 type checker."""
    if name == "object":
        return isinstance(instance, dict)
    if name == "array":
        return isinstance(instance, list)
    if name == "string":
        return isinstance(instance, str)
    if name == "boolean":
        return isinstance(instance, bool)
    if name == "null":
        return instance is None
    if isinstance(instance, bool):
        return False
    if name == "number":
        return isinstance(instance, numbers.Number)
    if name == "integer":
        return isinstance(instance, int) or (isinstance(instance, float) and instance.is_integer())
    raise ValueError(f"unknown JSON Schema type {name!r}")


def _equal(one, two) -> bool:
    """jsonschema's equality: booleans are not numbers, sequences and mappings element by element."""
    if one is two:
        return True
    if isinstance(one, str) or isinstance(two, str):
        return one == two
    if isinstance(one, (list, tuple)) and isinstance(two, (list, tuple)):
        return len(one) == len(two) and all(_equal(a, b) for a, b in zip(one, two))
    if isinstance(one, dict) and isinstance(two, dict):
        return one.keys() == two.keys() and all(_equal(one[k], two[k]) for k in one)
    if isinstance(one, bool) or isinstance(two, bool):
        return isinstance(one, bool) and isinstance(two, bool) and one == two
    return one == two


def _valid(instance, schema) -> bool:
    if schema is True:
        return True
    if schema is False:
        return False
    if "type" in schema:
        types = schema["type"]
        if not any(_is_type(instance, t) for t in (types if isinstance(types, list) else [types])):
            return False
    if "const" in schema and not _equal(instance, schema["const"]):
        return False
    if "enum" in schema and not any(_equal(each, instance) for each in schema["enum"]):
        return False
    if "if" in schema:
        branch = "then" if _valid(instance, schema["if"]) else "else"
        if branch in schema and not _valid(instance, schema[branch]):
            return False
    if isinstance(instance, dict):
        return _valid_object(instance, schema)
    if isinstance(instance, list):
        return _valid_array(instance, schema)
    if isinstance(instance, str):
        if "minLength" in schema and len(instance) < schema["minLength"]:
            return False
        if "maxLength" in schema and len(instance) > schema["maxLength"]:
            return False
        return "pattern" not in schema or re.search(schema["pattern"], instance) is not None
    if _is_type(instance, "number"):
        if "minimum" in schema and instance < schema["minimum"]:
            return False
        if "maximum" in schema and instance > schema["maximum"]:
            return False
        if "exclusiveMinimum" in schema and instance <= schema["exclusiveMinimum"]:
            return False
        if "exclusiveMaximum" in schema and instance >= schema["exclusiveMaximum"]:
            return False
    return True


def _valid_object(instance: dict, schema: dict) -> bool:
    properties = schema.get("properties", {})
    if any(key not in instance for key in schema.get("required", ())):
        return False
    if "minProperties" in schema and len(instance) < schema["minProperties"]:
        return False
    if "maxProperties" in schema and len(instance) > schema["maxProperties"]:
        return False
    for key, sub in properties.items():
        if key in instance and not _valid(instance[key], sub):
            return False
    extra = schema.get("additionalProperties", True)
    if extra is not True:
        for key, value in instance.items():
            if key not in properties and (extra is False or not _valid(value, extra)):
                return False
    return True


def _valid_array(instance: list, schema: dict) -> bool:
    if "minItems" in schema and len(instance) < schema["minItems"]:
        return False
    if "maxItems" in schema and len(instance) > schema["maxItems"]:
        return False
    items = schema.get("items", True)
    if isinstance(items, list):  # tuple form: item k against schema k
        return all(_valid(item, sub) for item, sub in zip(instance, items))
    return items is True or all(_valid(item, items) for item in instance)
