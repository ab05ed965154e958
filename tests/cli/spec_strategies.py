"""Hypothesis strategies for grasp specs: drawn from the spec's JSON Schema, and valid
example specs mutated at a random place (for tests/cli/test_cli_properties.py)."""

from __future__ import annotations

import math
import re

import yaml
from hypothesis import strategies as st

from conftest import SPECS

EXAMPLES = {p.name: yaml.safe_load(p.read_text()) for p in sorted(SPECS.glob("*.yaml"))}

#: Expression strings a user might write, good and bad.
EXPRESSIONS = ["pi/6", "30 deg", "20 mm", "-5*pi/6", "sqrt(3)", "(1 + sqrt(3)) * 0.02", "1e3", "2 cm", "pi",
               "1/0", "sqrt(-1)", "(((", "1 +", "ten", "30 furlong", "", " ", "1e400", "-0", ":100:", "[red]x[/]"]

NASTY_NUMBERS = st.sampled_from([0, -0.0, 1, -1, 1e-300, -1e-300, 1e300, -1e300, 5e-324, 1.7976931348623157e308,
                                 10 ** 400, -(10 ** 400), 2 ** 63, 0.1, 1e-9, 1e9])
FINITE = st.floats(allow_nan=False, allow_infinity=False)


def numbers(schema: dict) -> st.SearchStrategy:
    lo = schema.get("minimum", schema.get("exclusiveMinimum"))
    hi = schema.get("maximum")
    bounded = st.floats(min_value=lo, max_value=hi, allow_nan=False, allow_infinity=False,
                        exclude_min="exclusiveMinimum" in schema)
    return st.one_of(bounded, FINITE, NASTY_NUMBERS, st.integers(-1000, 1000))


def strings(schema: dict) -> st.SearchStrategy:
    base = st.text(min_size=schema.get("minLength", 0), max_size=12)
    pattern = schema.get("pattern")
    if pattern:
        rx = re.compile(pattern)
        return st.one_of(base.filter(lambda s: rx.search(s) is not None), st.sampled_from(["a/b", ".", "attrs"]))
    return st.one_of(base, st.sampled_from(EXPRESSIONS))


def from_schema(schema: dict, depth: int = 0) -> st.SearchStrategy:
    """A value drawn from (a superset of) what ``schema`` describes: draft-07's keywords the
    spec schema uses (if/then/else ignored: the analyzers' checks judge those cases)."""
    if "const" in schema:
        return st.just(schema["const"])
    if "enum" in schema:
        return st.sampled_from(schema["enum"])
    kinds = schema.get("type", "object" if "properties" in schema else None)
    if kinds is None:
        return st.one_of(st.none(), st.booleans(), FINITE, st.text(max_size=5))
    if isinstance(kinds, list):
        return st.one_of([from_schema({**schema, "type": k}, depth) for k in kinds])
    if kinds == "object":
        return _objects(schema, depth)
    if kinds == "array":
        item = from_schema(schema.get("items", {}), depth + 1)
        lo = schema.get("minItems", 0)
        hi = schema.get("maxItems", lo + 3)
        return st.lists(item, min_size=lo, max_size=min(hi, lo + 3))
    if kinds in ("number", "integer"):
        return numbers(schema)
    if kinds == "string":
        return strings(schema)
    if kinds == "boolean":
        return st.booleans()
    if kinds == "null":
        return st.none()
    raise ValueError(f"schema type {kinds!r}")


def _objects(schema: dict, depth: int) -> st.SearchStrategy:
    props = schema.get("properties", {})
    required = [k for k in schema.get("required", []) if k in props]
    optional = [k for k in props if k not in required]
    lo, hi = schema.get("minProperties"), schema.get("maxProperties")

    @st.composite
    def draw(draw_):
        if hi is not None:  # e.g. a transform step: exactly one of tx, ty, rz, t
            keys = draw_(st.lists(st.sampled_from(list(props)), min_size=lo or 0, max_size=hi, unique=True))
        else:
            keys = required + [k for k in optional if depth < 4 and draw_(st.booleans())]
        return {k: draw_(from_schema(props[k], depth + 1)) for k in keys}

    return draw()


# --- mutations of valid specs ------------------------------------------------------------

def paths(data, prefix=()) -> list[tuple]:
    """Every path (tuple of keys and indices) into plain spec data, the root excluded."""
    out = []
    if isinstance(data, dict):
        items = data.items()
    elif isinstance(data, list):
        items = enumerate(data)
    else:
        return out
    for k, v in items:
        out.append(prefix + (k,))
        out += paths(v, prefix + (k,))
    return out


REPLACEMENTS = st.one_of(
    NASTY_NUMBERS, FINITE, st.sampled_from(EXPRESSIONS), st.none(), st.booleans(),
    st.just([]), st.just({}), st.lists(FINITE, max_size=4), st.dictionaries(st.sampled_from(["tx", "rz", "x"]), FINITE,
                                                                             max_size=2),
    st.text(max_size=8))


@st.composite
def mutated_specs(draw) -> dict:
    """An example spec with one to three edits at random places: a value replaced (odd numbers,
    expressions, wrong types), a key deleted, a list element repeated or dropped, a number scaled."""
    import copy

    name = draw(st.sampled_from(sorted(EXAMPLES)))
    data = copy.deepcopy(EXAMPLES[name])
    for _ in range(draw(st.integers(1, 3))):
        where = paths(data)
        if not where:
            break
        path = draw(st.sampled_from(where))
        parent = data
        for key in path[:-1]:
            parent = parent[key]
        key = path[-1]
        op = draw(st.sampled_from(["replace", "delete", "repeat", "scale"]))
        if op == "replace":
            parent[key] = draw(REPLACEMENTS)
        elif op == "delete":
            del parent[key]
        elif op == "repeat" and isinstance(parent, list):
            parent.insert(key, copy.deepcopy(parent[key]))
        elif op == "scale" and isinstance(parent[key], (int, float)) and not isinstance(parent[key], bool):
            factor = 10.0 ** draw(st.integers(-300, 300))
            value = parent[key] * factor
            parent[key] = value if math.isfinite(value) else parent[key]
    return data


TEXTS = {p.name: p.read_text() for p in sorted(SPECS.glob("*.yaml"))}
#: Characters that change what YAML reads: structure, anchors and aliases, tags, quotes, tabs.
YAML_CHARACTERS = list("[]{}:,-&*!|>'\"#%@`\t\n ") + ["!!python/object:os.system", "&a ", "*a", "<<: *a\n",
                                                       "\x00", "\ufeff", "\u2028", "💯", "\ud7ff"]


@st.composite
def mutated_texts(draw) -> str:
    """An example spec's text with one to four characters (or YAML tokens) inserted, deleted
    or replaced at random places: malformed YAML, anchors, tags, control characters."""
    text = TEXTS[draw(st.sampled_from(sorted(TEXTS)))]
    for _ in range(draw(st.integers(1, 4))):
        i = draw(st.integers(0, len(text)))
        op = draw(st.sampled_from(["insert", "delete", "replace"]))
        piece = draw(st.sampled_from(YAML_CHARACTERS))
        if op == "insert":
            text = text[:i] + piece + text[i:]
        elif op == "delete":
            text = text[:i] + text[i + 1:]
        else:
            text = text[:i] + piece + text[i + 1:]
    return text
