"""Property-based tests (Hypothesis) of the whole command: whatever the spec — drawn from the
JSON Schema or a valid example mutated at random — ``graspcli analyze`` ends with exit 0, 2 or
3, never an internal error, leaves no file behind when it fails, and gives the same verdict
for a spec and its re-serialised copy.

Examples per property: GRASPCLI_HYPOTHESIS_EXAMPLES (default 15, a few seconds each in CI);
e.g. GRASPCLI_HYPOTHESIS_EXAMPLES=2000 for a long hunt.
"""

from __future__ import annotations

import io
import os
import tempfile
from pathlib import Path

import h5py
import yaml
from hypothesis import HealthCheck, given, settings
from rich.console import Console

from graspcli.cli import Environment, run
from graspcli.spec.schema import spec_schema
from spec_strategies import EXAMPLES, from_schema, mutated_specs, mutated_texts

HANDS = Path(__file__).resolve().parents[2] / "specs" / "hands"
EXAMPLE_COUNT = int(os.environ.get("GRASPCLI_HYPOTHESIS_EXAMPLES", "15"))
# CI runs the same examples every time (a red build names a change, not a lucky draw); setting
# GRASPCLI_HYPOTHESIS_EXAMPLES explores new random ones
EXPLORE = "GRASPCLI_HYPOTHESIS_EXAMPLES" in os.environ
SETTINGS = settings(max_examples=EXAMPLE_COUNT, deadline=None, database=None, print_blob=True,
                    derandomize=not EXPLORE,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                           HealthCheck.filter_too_much])


def analyze(text: str) -> tuple[int, dict, str]:
    """Run ``graspcli analyze SPEC -o OUT`` in a fresh folder: (exit code, verdict per
    analyzer, stderr); asserts the folder holds the result exactly when the run succeeded."""
    with tempfile.TemporaryDirectory() as folder:
        spec = Path(folder) / "spec.yaml"
        spec.write_text(text, encoding="utf-8")
        (Path(folder) / "hands").symlink_to(HANDS)  # the URDF files the examples name (hand.urdf)
        out = Path(folder) / "out"
        out.mkdir()
        env = Environment(stdout=Console(file=io.StringIO(), width=120), stderr=Console(file=io.StringIO(), width=120))
        code = run(["analyze", str(spec), "-o", str(out / "r.h5")], env)
        err = env.stderr.file.getvalue()
        left = sorted(p.name for p in out.iterdir())
        verdicts = {}
        if code == 0:
            assert left == ["r.h5"], left
            with h5py.File(out / "r.h5") as f:
                verdicts = {k: str(g.attrs.get("verdict", "")) for k, g in f.items() if k not in ("spec", "provenance")}
        else:
            assert left == [], (code, left, err)
    assert code in (0, 2, 3), err
    assert "internal error" not in err and "Traceback" not in err, err
    return code, verdicts, err


def dump(data, flow: bool) -> str:
    return yaml.safe_dump(data, default_flow_style=flow, sort_keys=flow, allow_unicode=True, width=1 << 20)


@SETTINGS
@given(from_schema(spec_schema()))
def test_a_spec_drawn_from_the_schema_is_a_result_or_a_clean_error(data):
    analyze(dump(data, flow=False))


@SETTINGS
@given(mutated_specs())
def test_a_mutated_example_is_a_result_or_a_clean_error_and_its_reserialised_copy_agrees(data):
    first = analyze(dump(data, flow=False))
    second = analyze(dump(data, flow=True))  # flow style, keys sorted: the same data
    assert (first[0], first[1]) == (second[0], second[1]), (first, second)


@SETTINGS
@given(mutated_texts())
def test_an_example_with_a_few_characters_changed_is_a_result_or_a_clean_error(text):
    analyze(text)


def test_every_example_spec_and_its_reserialised_copy_give_the_same_verdicts():
    from conftest import SPECS

    for name, data in EXAMPLES.items():
        original = analyze((SPECS / name).read_text())
        assert original[0] == 0, (name, original[2])
        assert analyze(dump(data, flow=True))[:2] == original[:2], name
