import re

import pytest

from graspcli.errors import SpecError
from graspcli.spec.load import parse_yaml


def test_parse_yaml_records_line_and_column_of_each_value():
    doc = parse_yaml("a: 1\nb:\n  - x: 2\n", "f.yaml")
    assert doc.data == {"a": 1, "b": [{"x": 2}]}
    assert doc.positions["b[0].x"] == (3, 5)
    assert doc.position("b[0].x.missing") == (3, 5)


@pytest.mark.parametrize("text, fragment, line", [
    ("a: !!python/object/apply:os.system ['true']\n", "not allowed", 1),
    ("a: !custom 3\n", "not allowed", 1),
    ("a: 1\na: 2\n", "duplicate key 'a'", 2),
    ("a: [1,\n", "malformed YAML", 2),
    ("a: .inf\n", "finite", 1),
    ("a: .nan\n", "finite", 1),
])
def test_parse_yaml_rejects_unsafe_or_malformed_yaml_with_position(text, fragment, line):
    with pytest.raises(SpecError) as info:
        parse_yaml(text, "f.yaml")
    assert fragment in str(info.value)
    assert info.value.line == line
    assert str(info.value).startswith("f.yaml:")


def test_parse_yaml_caps_alias_expansion():
    bomb = "a: &a [x, x, x, x, x, x, x, x, x, x]\n"
    for i in range(1, 8):
        prev = chr(ord("a") + i - 1)
        cur = chr(ord("a") + i)
        bomb += f"{cur}: &{cur} [*{prev}, *{prev}, *{prev}, *{prev}, *{prev}, *{prev}, *{prev}, *{prev}, *{prev}, *{prev}]\n"
    with pytest.raises(SpecError, match="alias"):
        parse_yaml(bomb, "bomb.yaml")


def test_parse_yaml_rejects_an_empty_document():
    with pytest.raises(SpecError, match="empty"):
        parse_yaml("", "f.yaml")


def test_merge_keys_let_a_mapping_override_an_anchored_one():
    doc = parse_yaml("base: &b {x: 1, y: 2}\nother:\n  <<: *b\n  y: 3\n", "f.yaml")
    assert doc.data["other"] == {"x": 1, "y": 3}


# --- the C loader, its pure Python fallback, and the limits counted before building ------

import yaml  # noqa: E402

from conftest import SPECS  # noqa: E402
from graspcli import limits  # noqa: E402
from graspcli.spec import load  # noqa: E402


@pytest.mark.skipif(not yaml.__with_libyaml__, reason="PyYAML built without libyaml")
def test_the_c_loader_is_used_and_gives_the_pure_python_loaders_data_and_positions(monkeypatch):
    assert load._LOADER is yaml.CSafeLoader
    for path in sorted(SPECS.glob("*.yaml")):
        text = path.read_text()
        fast = parse_yaml(text, path.name)
        monkeypatch.setattr(load, "_LOADER", yaml.SafeLoader)
        slow = parse_yaml(text, path.name)
        monkeypatch.setattr(load, "_LOADER", yaml.CSafeLoader)
        assert fast.data == slow.data and fast.positions == slow.positions, path.name


@pytest.mark.parametrize("loader", ["C", "pure Python"])
def test_values_and_nesting_are_limited_with_either_loader(monkeypatch, loader):
    if loader == "C" and not yaml.__with_libyaml__:
        pytest.skip("PyYAML built without libyaml")
    monkeypatch.setattr(load, "_LOADER", yaml.CSafeLoader if loader == "C" else yaml.SafeLoader)
    with monkeypatch.context() as patch, pytest.raises(SpecError, match="more than 50 keys and values") as info:
        patch.setattr(load, "MAX_NODES", 50)
        parse_yaml("".join(f"k{i}: {i}\n" for i in range(40)), "f.yaml")
    # the top mapping is one value, each line two: the 51st is the value on line 25
    assert info.value.line == 25
    n = limits.MAX_NESTING - 1  # lists inside the top mapping: the deepest allowed
    doc = parse_yaml("a: " + "[" * n + "]" * n + "\n", "f.yaml")
    depth, node = 0, doc.data["a"]
    while node:
        node, depth = node[0], depth + 1
    assert depth == n - 1
    with pytest.raises(SpecError, match=f"nested more than {limits.MAX_NESTING} deep"):
        parse_yaml("a: " + "[" * (n + 1) + "]" * (n + 1) + "\n", "f.yaml")


def test_a_lone_surrogate_is_an_input_error_not_a_crash():
    with pytest.raises(SpecError, match="Unicode"):
        parse_yaml("a: \ud800\n", "f.yaml")


@pytest.mark.parametrize("text, fragment", [
    ("a: &x [*x]\n", "recursive structure"),
    ("a: &x {b: *x}\n", "recursive structure"),
    ("a: &x {b: 1, c: {<<: *x}}\n", "recursive structure"),
    ("k0: &k0 [1]\n" + "".join(f"k{i}: &k{i} [*k{i - 1}]\n" for i in range(1, 300)),
     f"aliases nest mappings and lists more than {limits.MAX_NESTING} deep"),
])
def test_aliases_that_recurse_or_nest_too_deep_are_input_errors_not_a_recursion_error(text, fragment):
    with pytest.raises(SpecError, match=re.escape(fragment)):
        parse_yaml(text, "f.yaml")
