"""The jsonschema-free validity check answers as jsonschema's Draft7Validator does."""

from __future__ import annotations

import copy
import math

import jsonschema
import numpy as np
import pytest
import yaml

from graspcli.spec.schema import spec_schema
from graspcli.spec.validity import is_valid, supported
from tests.conftest import SPECS

EXAMPLES = sorted(SPECS.glob("*.yaml"))

# values a random edit puts somewhere: every JSON type, the bool/number and float/integer
# corners, bounds' edges, expression strings, steps of a transform
POOL = [None, True, False, 0, 1, -1, 2, 3.0, 0.5, -0.5, 1e-300, -1e300, 10 ** 400, -(10 ** 400), math.inf, -math.inf,
        math.nan, "", "x", "pi/6", "30 deg", "20 mm", "revolute", "prismatic", "sliding", "rolling", [], [1], [1, 2],
        [1, 2, 3], [[1, 0], [0, 1]], ["a"], {}, {"tx": 1}, {"tx": 1, "ty": 2}, {"rz": "pi"}, {"bogus": 1}, {1: 2}]


def nodes(data, path=()):
    """(path, value) of every node of plain data, the root included."""
    yield path, data
    if isinstance(data, dict):
        for k, v in data.items():
            yield from nodes(v, path + (k,))
    elif isinstance(data, list):
        for i, v in enumerate(data):
            yield from nodes(v, path + (i,))


def edited(data, rng: np.random.Generator):
    """A copy of ``data`` with one to three random edits: a value replaced, a key deleted or
    added, an item appended or removed, a number scaled or negated, a value wrapped in a list."""
    out = copy.deepcopy(data)
    for _ in range(rng.integers(1, 4)):
        found = list(nodes(out))[1:]
        path, value = found[rng.integers(len(found))]
        parent = out
        for p in path[:-1]:
            parent = parent[p]
        key = path[-1]
        kind = rng.integers(6)
        if kind == 0:
            parent[key] = copy.deepcopy(POOL[rng.integers(len(POOL))])
        elif kind == 1 and isinstance(parent, dict):
            del parent[key]
        elif kind == 2 and isinstance(value, dict):
            value[["bogus", "name", "type", "mass", "stiffness", True][rng.integers(6)]] = POOL[rng.integers(len(POOL))]
        elif kind == 3 and isinstance(value, list):
            if value and rng.integers(2):
                value.pop(rng.integers(len(value)))
            else:
                value.append(copy.deepcopy(value[0]) if value and rng.integers(2) else POOL[rng.integers(len(POOL))])
        elif kind == 4 and isinstance(value, (int, float)) and not isinstance(value, bool):
            parent[key] = [-value, 0, value * 1e6, value / 3][rng.integers(4)]
        else:
            parent[key] = [value]
    return out


@pytest.fixture(scope="module")
def validator():
    return jsonschema.Draft7Validator(spec_schema())


def test_the_spec_schema_uses_only_keywords_the_check_handles():
    """Else every spec would go through jsonschema again (the check answers None)."""
    assert supported(spec_schema())


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.stem)
def test_every_example_spec_is_valid(path, validator):
    data = yaml.safe_load(path.read_text())
    assert is_valid(data, spec_schema()) is True
    assert validator.is_valid(data)


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.stem)
def test_random_edits_of_the_example_specs_are_judged_as_jsonschema_judges_them(path, validator):
    data = yaml.safe_load(path.read_text())
    rng = np.random.default_rng(sum(path.stem.encode()))  # fixed per spec: the same edits every run
    verdicts = {True: 0, False: 0}
    for k in range(80):
        doc = edited(data, rng)
        expected = validator.is_valid(doc)
        assert is_valid(doc, spec_schema()) is expected, (k, doc)
        verdicts[expected] += 1
    assert verdicts[True] and verdicts[False], verdicts  # the edits reach both answers


@pytest.mark.parametrize("schema, instances", [
    ({"type": "number"}, [1, 1.5, True, False, None, "1", 10 ** 400]),
    ({"type": "integer"}, [1, 3.0, 3.5, True, math.inf, math.nan, "2"]),
    ({"type": ["number", "string"]}, [1, "a", None, [1], False]),
    ({"const": 1}, [1, 1.0, True, "1", [1]]),
    ({"const": True}, [True, 1, 1.0, False]),
    ({"enum": ["a", 0]}, ["a", 0, 0.0, False, "0", None]),
    ({"minimum": 0}, [0, -1e-300, -1, "x", None, True, -math.inf, math.nan]),
    ({"exclusiveMinimum": 0}, [0, 1e-300, -1, [], math.inf]),
    ({"maximum": 1}, [1, 1.0000001, "9"]),
    ({"minItems": 2, "maxItems": 3, "items": {"type": "number"}}, [[1], [1, 2], [1, 2, 3, 4], [1, "a"], "ab", {}]),
    ({"items": [{"type": "string"}, {"type": "number"}]}, [["a", 1], [1, "a"], ["a"], ["a", 1, None]]),
    ({"minLength": 1, "pattern": "^[a-z]+$"}, ["", "abc", "aB", 1, None]),
    ({"type": "object", "properties": {"a": {"type": "number"}}, "additionalProperties": False, "required": ["a"]},
     [{"a": 1}, {"a": "x"}, {}, {"a": 1, "b": 2}, {1: 2, "a": 1}, [], None]),
    ({"properties": {"a": {"const": 1}}, "additionalProperties": {"type": "string"}},
     [{"a": 1, "b": "x"}, {"b": 2}, {"a": True}]),
    ({"minProperties": 1, "maxProperties": 1}, [{}, {"tx": 1}, {"tx": 1, "ty": 2}, [1, 2]]),
    ({"if": {"type": "string"}, "then": {"minLength": 2}, "else": {"type": "number"}}, ["a", "ab", 1, None]),
    ({"if": {"type": "array"}, "then": {"maxItems": 1}}, [[1], [1, 2], "x"]),
    ({"properties": {"a": False, "b": True}}, [{"a": 1}, {"b": 1}, {}]),
])
def test_each_keyword_answers_as_jsonschema_does(schema, instances):
    reference = jsonschema.Draft7Validator(schema)
    for instance in instances:
        assert is_valid(instance, schema) is reference.is_valid(instance), (schema, instance)


@pytest.mark.parametrize("schema", [{"anyOf": [{"type": "number"}]}, {"properties": {"a": {"$ref": "#"}}},
                                    {"items": {"uniqueItems": True}}, {"type": "decimal"}])
def test_a_keyword_it_does_not_handle_is_left_to_jsonschema(schema):
    assert supported(schema) is False
    assert is_valid(1, schema) is None


def test_an_invalid_spec_still_gets_jsonschemas_message(tmp_path, example1_text):
    from graspcli.errors import SpecError
    from graspcli.spec import load_spec

    text = example1_text.replace("planar:", "planar:\n  fingerz: 1", 1)
    with pytest.raises(SpecError) as err:
        load_spec("x.yaml", text)
    assert err.value.path == "planar.fingerz" and "did you mean 'fingers'" in err.value.message
