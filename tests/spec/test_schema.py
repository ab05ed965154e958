import json
from pathlib import Path

import jsonschema
import pytest
import yaml

from graspcli.errors import SpecError
from graspcli.spec.schema import schema_json, spec_schema
from tests.conftest import SPECS

ROOT = Path(__file__).resolve().parents[2]


def test_committed_schema_file_equals_the_schema_the_code_builds():
    committed = (ROOT / "schemas" / "grasp-spec.schema.json").read_text()
    assert committed == schema_json(), "regenerate: graspcli schema > schemas/grasp-spec.schema.json"


def test_schema_is_valid_draft07():
    jsonschema.Draft7Validator.check_schema(json.loads(schema_json()))


def test_every_example_spec_validates_against_the_published_schema_and_names_it():
    validator = jsonschema.Draft7Validator(spec_schema())
    specs = sorted((ROOT / "specs").glob("*.yaml"))
    assert specs
    for path in specs:
        text = path.read_text()
        assert text.startswith("# yaml-language-server: $schema=../schemas/grasp-spec.schema.json"), path
        errors = list(validator.iter_errors(yaml.safe_load(text)))
        assert not errors, (path, [e.message for e in errors])


def test_a_bound_broken_by_an_integer_beyond_float_range_is_a_clean_error():
    """Found by the Hypothesis suite: formatting -10**330 as a float raised OverflowError."""
    from graspcli.spec import load_spec

    text = (SPECS / "example1.yaml").read_text().replace("  rolling:\n", f"  rolling:\n    equilibrium_rtol: {-10 ** 330}\n", 1)
    with pytest.raises(SpecError) as err:
        load_spec("big.yaml", text)
    assert err.value.path == "analyses.rolling.equilibrium_rtol"
    assert err.value.message == "must be > 0, got -10000000000… (331 digits)"
