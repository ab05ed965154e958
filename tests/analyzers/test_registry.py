"""Every registered analyzer keeps the contract and is documented, exemplified and baselined."""

from __future__ import annotations

import math

import numpy as np
import pytest

from graspcli import pipeline
from graspcli.analyzers import ANALYZERS, Analyzer
from graspcli.io.hdf5 import read_result
from graspcli.spec import load_spec
from graspcli.verdict import FIELDS

from tests.conftest import ROOT, SPECS

EXAMPLES = sorted(SPECS.glob("*.yaml"))


@pytest.mark.parametrize("name", sorted(ANALYZERS))
def test_each_analyzer_module_keeps_the_contract(name):
    module = ANALYZERS[name]
    assert isinstance(module, Analyzer) and module.NAME == name
    from graspcli.spec import sections

    assert module.SECTION in {s.KEY for s in sections.SECTIONS}


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.stem)
def test_every_result_carries_the_whole_verdict_record(path):
    """verdict, stable, margin (> 0 exactly where stable), margin_name, margin_units and a
    reason that starts with the verdict."""
    root = pipeline.analyze(load_spec(str(path)))
    groups = [n for n in root.children if n in ANALYZERS]
    assert groups
    for name in groups:
        attrs = root[name].attrs
        assert set(FIELDS) <= set(attrs), (name, set(FIELDS) - set(attrs))
        assert isinstance(attrs["stable"], (bool, np.bool_)) and math.isfinite(attrs["margin"])
        assert (attrs["margin"] > 0) == bool(attrs["stable"]), (name, attrs["margin"], attrs["verdict"])
        assert attrs["reason"].startswith(attrs["verdict"].split(":")[0]), (name, attrs["reason"])
        assert attrs["margin_name"] and attrs["margin_units"]


@pytest.mark.parametrize("name", sorted(ANALYZERS))
def test_each_analyzer_has_a_readme_row_an_example_spec_and_a_sample_run(name):
    readme = (ROOT / "README.md").read_text()
    assert f"| `{name}` |" in readme
    covering = [p for p in EXAMPLES if name in load_spec(str(p)).analyses]
    assert covering, f"no example spec in specs/ runs {name}"
    from graspcli.io.batchfile import BatchFile

    samples = BatchFile(ROOT / "sample_runs" / "results.h5")
    for p in covering:
        entry = samples.by_name.get(p.stem)
        assert entry is not None, f"{p.stem} missing in sample_runs/results.h5: regenerate with graspcli batch specs -o sample_runs"
        assert name in samples.tree(entry).children


def test_the_light_list_of_names_is_the_registry():
    from graspcli import ANALYZER_NAMES

    assert ANALYZER_NAMES == tuple(ANALYZERS)


def test_analyze_help_lists_every_analyzer(capsys):
    import io

    from rich.console import Console

    from graspcli.cli import Environment, run

    env = Environment(stdout=Console(file=io.StringIO(), width=100), stderr=Console(file=io.StringIO(), width=100))
    assert run(["analyze", "--help"], env) == 0
    text = " ".join((env.stdout.file.getvalue() + capsys.readouterr().out).split())
    for name in ANALYZERS:
        assert name in text


def test_every_analyzer_module_of_the_package_is_registered():
    """A module under graspcli/analyzers with a top-level NAME and analyze() is in MODULES (the lazy
    registry lists module names, so a forgotten one would be silently absent)."""
    import ast

    from graspcli.analyzers import MODULES

    folder = ROOT / "graspcli" / "analyzers"
    found = set()
    for path in folder.glob("*.py"):
        tree = ast.parse(path.read_text())
        names = {t.id for node in tree.body if isinstance(node, ast.Assign) for t in node.targets
                 if isinstance(t, ast.Name)}
        functions = {node.name for node in tree.body if isinstance(node, ast.FunctionDef)}
        if "NAME" in names and "analyze" in functions:
            found.add(f"graspcli.analyzers.{path.stem}")
    assert found == set(MODULES.values())


def test_the_registry_imports_an_analyzer_only_when_it_is_looked_up():
    import subprocess
    import sys

    probe = ("import sys; from graspcli.analyzers import ANALYZERS as A; names = list(A); 'modal' in A; len(A); "
             "before = sorted(m for m in sys.modules if m.startswith('graspcli.analyzers.')); A['modal']; "
             "after = sorted(m for m in sys.modules if m.startswith('graspcli.analyzers.')); print(before, after)")
    out = subprocess.run([sys.executable, "-c", probe], cwd=ROOT, capture_output=True, text=True, check=True).stdout
    before, after = out.strip().split("] [")
    assert before == "[", before
    assert "graspcli.analyzers.modal'" in after and "closure" not in after and "gravity_spring" not in after


def test_a_registered_module_whose_name_differs_is_refused():
    from graspcli.analyzers import Registry

    with pytest.raises(RuntimeError, match="NAME 'rolling', registered as 'slide'"):
        Registry({"slide": "graspcli.analyzers.rolling"})["slide"]
