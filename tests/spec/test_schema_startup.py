"""A spec without a hand section is judged valid against the schema less the hand's entry, which
spares it the hand section's URDF reader; the answer is the whole schema's."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from graspcli.errors import SpecError
from graspcli.spec import hand
from graspcli.spec.load import parse_yaml
from graspcli.spec.schema import HAND_KEY, _schema_without_hand, spec_schema, validate_document
from graspcli.spec.validity import is_valid
from tests.spec.test_validity import EXAMPLES, edited


def test_the_schema_without_the_hand_is_the_whole_schema_less_one_entry():
    assert HAND_KEY == hand.KEY
    whole, less = spec_schema(), _schema_without_hand()
    assert whole["properties"][HAND_KEY] is hand.SCHEMA
    assert {**whole, "properties": {k: v for k, v in whole["properties"].items() if k != HAND_KEY}} == less
    assert list(less["properties"]) == [k for k in whole["properties"] if k != HAND_KEY]


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.stem)
def test_edits_of_specs_without_a_hand_are_judged_alike_by_both_schemas(path):
    data = yaml.safe_load(path.read_text())
    rng = np.random.default_rng(sum(path.stem.encode()) + 1)
    judged = 0
    for k in range(60):
        doc = edited(data, rng)
        if not isinstance(doc, dict) or HAND_KEY in doc:
            continue
        assert is_valid(doc, _schema_without_hand()) is is_valid(doc, spec_schema()), (k, doc)
        judged += 1
    assert judged or HAND_KEY in data


def test_a_bad_hand_section_is_still_refused_with_its_path():
    text = (EXAMPLES[0].parent / "example1_urdf.yaml").read_text()
    doc = parse_yaml(text.replace("hand:", "hand:\n  bogus_key: 1", 1), "s.yaml")
    with pytest.raises(SpecError, match="bogus_key"):
        validate_document(doc, "s.yaml")
