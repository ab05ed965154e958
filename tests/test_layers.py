"""The package's layers: no module imports one above it, at module level or inside a function.

Bottom to top (docs/architecture.md): foundations (errors, the result tree, the verdict record,
sweep figures, limits) → kinematics → the spec layer → analyzers and result-file I/O →
pipeline and diff → sweep and batch → report and plot → the CLI. A module may import its own
layer and the ones below.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "graspcli"

LAYERS = [
    {"graspcli", "graspcli.errors", "graspcli.results", "graspcli.verdict", "graspcli.figures", "graspcli.limits"},
    {"graspcli.kinematics", "graspcli.spatial", "graspcli.chains"},
    {"graspcli.spec"},
    {"graspcli.analyzers", "graspcli.io"},
    {"graspcli.pipeline", "graspcli.diff"},
    {"graspcli.sweep", "graspcli.sampling", "graspcli.batch", "graspcli.api", "graspcli.optimize",
     "graspcli.contact_planning"},
    {"graspcli.report", "graspcli.layout", "graspcli.plot", "graspcli.optimize_report"},
    {"graspcli.cli", "graspcli.__main__"},
]


def layer_of(module: str) -> int:
    """The layer of a module: that of the longest listed name it is or lies inside."""
    best, rank = "", None
    for k, names in enumerate(LAYERS):
        for name in names:
            if (module == name or module.startswith(name + ".")) and len(name) > len(best):
                best, rank = name, k
    if rank is None:
        raise KeyError(module)
    return rank


def modules() -> dict[str, Path]:
    out = {}
    for path in PACKAGE.rglob("*.py"):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = path
    return out


def imports_of(name: str, path: Path) -> list[tuple[str, int]]:
    """(imported graspcli module, line) for every import statement, at any depth."""
    tree = ast.parse(path.read_text(), str(path))
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(a.name, node.lineno) for a in node.names if a.name.split(".")[0] == "graspcli"]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(anchor + ([base] if base else []))
            if base.split(".")[0] != "graspcli":
                continue
            for alias in node.names:  # `from graspcli.analyzers import planar` imports a module
                sub = f"{base}.{alias.name}"
                found.append((sub if sub in MODULES else base, node.lineno))
    return found


MODULES = modules()


def test_every_module_has_a_layer():
    unplaced = [m for m in MODULES if not any(m == n or m.startswith(n + ".") for names in LAYERS for n in names)]
    assert not unplaced, f"give these modules a layer in tests/test_layers.py: {unplaced}"


@pytest.mark.parametrize("name", sorted(MODULES))
def test_no_module_imports_a_layer_above_its_own(name):
    mine = layer_of(name)
    upward = [f"line {line}: {target} (layer {layer_of(target)} > {mine})"
              for target, line in imports_of(name, MODULES[name]) if layer_of(target) > mine]
    assert not upward, f"{name} imports upward: " + "; ".join(upward)


def test_the_check_sees_function_level_imports(tmp_path):
    """A late import inside a function counts as much as one at the top (the check can fail)."""
    fake = tmp_path / "fake.py"
    fake.write_text("def f():\n    from graspcli.sweep import run_sweep\n")
    assert [(t, layer_of(t)) for t, _ in imports_of("graspcli.analyzers.fake", fake)] == [("graspcli.sweep", 5)]
