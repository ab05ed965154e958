"""Number fields replaced or inserted in a spec's text, everything else kept."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from graspcli.errors import SpecError
from graspcli.spec.edit import replace_numbers, yaml_number

TEXT = """# a comment that stays
a:
  b: 10 mm   # trailing comment
  c: [1, "2 deg", 3]
  flow: {x: 1}
  block:
    y: 2
    z:
      - 1
      - 2
d: 4
"""


def test_yaml_numbers_read_back_as_the_same_double():
    rng = np.random.default_rng(0)
    values = np.concatenate([rng.normal(size=50), 10.0 ** rng.uniform(-300, 300, 50), [0.0, -0.0, 1e-5, 3e20, 5.0]])
    for v in values:
        assert yaml.safe_load(yaml_number(v)) == v and isinstance(yaml.safe_load(yaml_number(v)), float)


def test_replaced_values_keep_comments_and_every_other_character():
    out = replace_numbers(TEXT, {"a.b": 0.0125, "a.c[1]": 0.5, "d": -1.0})
    assert out == TEXT.replace("10 mm", "0.0125").replace('"2 deg"', "0.5").replace("d: 4", "d: -1.0")


def test_absent_fields_are_inserted_into_flow_and_block_mappings():
    out = replace_numbers(TEXT, {"a.flow.w": 2.5, "a.block.v": 7.0, "a.block.u": [1.0, 2.0]})
    data = yaml.safe_load(out)
    assert data["a"]["flow"] == {"x": 1, "w": 2.5}
    assert data["a"]["block"] == {"y": 2, "z": [1, 2], "v": 7.0, "u": [1.0, 2.0]}
    assert "  flow: {x: 1, w: 2.5}\n" in out and "    v: 7.0\n    u: [1.0, 2.0]\nd: 4\n" in out


def test_a_field_whose_mapping_is_missing_is_an_error():
    with pytest.raises(SpecError, match="a.nothing"):
        replace_numbers(TEXT, {"a.nothing.x": 1.0})
    with pytest.raises(SpecError, match="not a number"):
        replace_numbers(TEXT, {"a.block": 1.0})
