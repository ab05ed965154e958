"""The limits of graspcli/limits.py: documented in the README with their values, and each
enforced with exit 2 and a message naming it."""

from __future__ import annotations

import re

import yaml

from conftest import ROOT, SPECS
from conftest import validate_text as validate
from graspcli import limits

EX1 = (SPECS / "example1.yaml").read_text()


def test_the_readme_limits_table_is_the_one_of_the_limits_module():
    readme = (ROOT / "README.md").read_text()
    section = readme.split("### Limits", 1)[1].split("\n## ", 1)[0]
    rows = [tuple(c.strip() for c in line.strip("|").split("|")) for line in section.splitlines()
            if line.startswith("| ") and not line.startswith("| limit ")]
    assert rows == [tuple(r) for r in limits.TABLE]


def test_the_table_states_the_values_in_force():
    values = {name: value for name, value, _ in limits.TABLE}
    assert values["spec size"] == f"{limits.MAX_SPEC_BYTES:,} bytes"
    assert values["YAML keys and values"] == f"{limits.MAX_SPEC_VALUES:,}"
    assert values["YAML nesting"] == str(limits.MAX_NESTING)
    assert values["expression length"] == f"{limits.MAX_EXPRESSION_LENGTH:,} characters"
    assert values["fingers"] == str(limits.MAX_FINGERS) and values["joints"] == str(limits.MAX_JOINTS)
    from graspcli import sweep
    from graspcli.spec import expr, load

    assert (load.MAX_BYTES, load.MAX_NODES) == (limits.MAX_SPEC_BYTES, limits.MAX_SPEC_VALUES)
    assert expr.MAX_DEPTH == limits.MAX_EXPRESSION_DEPTH and sweep.MAX_POINTS == limits.MAX_SWEEP_POINTS


def _with_fingers(n: int) -> str:
    data = yaml.safe_load(EX1)
    fingers = data["planar"]["fingers"]
    data["planar"]["fingers"] = [dict(fingers[i % 2], name=f"f{i}") for i in range(n)]
    return yaml.safe_dump(data, sort_keys=False)


def test_more_fingers_than_the_limit_is_exit_2_naming_the_limit(tmp_path):
    code, out = validate(tmp_path, _with_fingers(limits.MAX_FINGERS + 1))
    assert code == 2 and "planar.fingers" in out and f"at most {limits.MAX_FINGERS} item(s)" in out


def test_more_joints_than_the_limit_is_exit_2_naming_the_limit(tmp_path):
    data = yaml.safe_load(EX1)
    joints = data["planar"]["fingers"][0]["joints"]
    data["planar"]["fingers"][0]["joints"] = (joints * (limits.MAX_JOINTS // len(joints) + 1))[:limits.MAX_JOINTS + 1]
    code, out = validate(tmp_path, yaml.safe_dump(data, sort_keys=False))
    assert code == 2 and "planar.fingers[0].joints" in out and f"at most {limits.MAX_JOINTS} item(s)" in out


def test_an_expression_longer_than_the_limit_is_exit_2_naming_the_limit(tmp_path):
    long = "0.01" + " + 0" * (limits.MAX_EXPRESSION_LENGTH // 4)
    code, out = validate(tmp_path, EX1.replace("{tx: 0.025}", f'{{tx: "{long}"}}', 1))
    assert code == 2 and f"longer than {limits.MAX_EXPRESSION_LENGTH:,} characters (the limit)" in out
    assert re.search(r"planar\.fingers\[0\]\.base\[0\]\.tx", out)
