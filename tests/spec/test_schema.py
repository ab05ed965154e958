import json
from pathlib import Path

import jsonschema
import yaml

from graspcli.spec.schema import schema_json, spec_schema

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
