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
