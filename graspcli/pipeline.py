"""Spec → result tree: runs the requested analyzers and assembles the root of a result file.

Root layout (README "Output"): attributes ``graspcli_version``, ``format_version``, ``name``;
``spec`` (group: dataset ``text``, attribute ``sha256``); one group per analyzer; ``provenance`` (the
only part that changes from run to run: time, host, input path, command line).
"""

from __future__ import annotations

import datetime as _dt
import os
import platform
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from graspcli import FORMAT_VERSION, __version__
from graspcli.analyzers import ANALYZERS, each_alone, stacked
from graspcli.errors import NumericalError, SpecError
from graspcli.results import Group
from graspcli.spec.model import GraspSpec


def selected_analyses(spec: GraspSpec, names: tuple[str, ...] = ()) -> dict[str, dict]:
    """The analyzers to run: ``names`` when given (options from the spec), else the spec's."""
    if not names:
        return dict(spec.analyses)
    out = {}
    for name in names:
        if name not in ANALYZERS:
            raise SpecError(f"unknown analyzer {name!r} (available: {', '.join(ANALYZERS)})")
        module = ANALYZERS[name]
        sources = getattr(module, "SECTIONS", (module.SECTION,))
        if not any(s in spec.sections for s in sources):
            raise SpecError(f"the {name} analyzer needs a " + " or ".join(repr(s) for s in sources) + " section",
                            file=spec.source, path=module.SECTION)
        out[name] = dict(spec.analyses.get(name, {}))
    return out


def analyze(spec: GraspSpec, names: tuple[str, ...] = ()) -> Group:
    """Run the analyzers on ``spec`` and return the root result tree (without provenance).

    The case P = 1 of :func:`analyze_many`: raises the spec's error (a SpecError located at its
    line and column, or a NumericalError) instead of returning it.
    """
    (out,) = analyze_many([spec], names)
    if isinstance(out, Exception):
        raise out
    return out


def analyze_many(specs: Sequence[GraspSpec], names: tuple[str, ...] = ()) -> list[Group | Exception]:
    """The root result tree of every spec, or the exception analyzing it raises (returned, not
    raised: a SpecError located at its line and column, a NumericalError, or a bug's exception).

    Each analyzer sees the specs that run it in stacks: those with the same options and the same
    structure (the analyzer's ``stack_key``) go to its ``analyze_stack`` together, so a batch of
    similar specs costs array operations (see :mod:`graspcli.analyzers`). A spec's error is that
    of the first of its analyzers (in the spec's order) that fails, as running them one by one
    would give; an unexpected exception of a stacked call is isolated by analyzing that stack's
    specs one by one, so one spec's bug never fails another.
    """
    roots: list[Group | Exception] = []
    plans: list[dict[str, dict]] = []
    for spec in specs:
        try:
            plans.append(selected_analyses(spec, names))
            roots.append(_root(spec))
        except SpecError as exc:  # an analyzer the spec has no section for: no line to point at
            plans.append({})
            roots.append(exc)
    results: list[dict[str, Group | Exception]] = [{} for _ in specs]
    order = list(dict.fromkeys(name for plan in plans for name in plan))
    for name in order:
        module = ANALYZERS[name]
        # a spec whose analyzer before this one (in its own order) failed is done: that is its error
        live = [plan if not _failed_before(plan, results[i], name) else {} for i, plan in enumerate(plans)]
        for members, options in _stacks(module, specs, live, name):
            for i, out in zip(members, _run_stack(module, name, [specs[i] for i in members], options)):
                results[i][name] = locate(out, specs[i]) if isinstance(out, SpecError) else out
    for i, plan in enumerate(plans):
        if isinstance(roots[i], Exception):
            continue
        failed = next((results[i][n] for n in plan if isinstance(results[i].get(n), Exception)), None)
        if failed is not None:
            roots[i] = failed
            continue
        for n in plan:
            roots[i].children[n] = results[i][n]
    return roots


def _failed_before(plan: dict, results: dict, name: str) -> bool:
    """Whether an analyzer ahead of ``name`` in the spec's ``plan`` has failed already."""
    for n in plan:
        if n == name:
            return False
        if isinstance(results.get(n), Exception):
            return True
    return False


def _root(spec: GraspSpec) -> Group:
    """The root of a spec's result tree before the analyzers' groups: version, name, the spec."""
    root = Group(attrs={"graspcli_version": __version__, "format_version": FORMAT_VERSION, "name": spec.name})
    if spec.description:
        root.description = spec.description.strip()
    root.attrs["spec_sha256"] = spec.sha256
    if spec.notes:  # e.g. joint values beyond a URDF's limits, package:// URIs ignored
        root.attrs["notes"] = "; ".join(spec.notes)
    root.group("spec", "the spec as read", sha256=spec.sha256).add("text", np.array(spec.text), "", "YAML text")
    for path, sha, text in spec.files:  # the URDF of hand.urdf: the result holds everything it came from
        # relative to the spec file, as hand.urdf is: the same result whichever way the spec was reached
        relative = os.path.relpath(path, os.path.dirname(spec.source) if spec.source not in ("", "-", "<stdin>") else ".")
        root.group("spec").attrs.update(urdf_file=Path(relative).as_posix(), urdf_sha256=sha)
        root.group("spec").add("urdf", np.array(text), "", "the URDF file hand.urdf named (urdf_file, relative to the spec)")
    return root


def _stacks(module, specs, plans, name) -> list[tuple[list[int], dict]]:
    """The indices of the specs that run analyzer ``name``, grouped into stacks of the same
    options and structure (in order of first appearance), each with its options."""
    key_of = module.stack_key if stacked(module) else None
    groups: dict[tuple, tuple[list[int], dict]] = {}
    for i, plan in enumerate(plans):
        if name not in plan:
            continue
        options = plan[name]
        try:
            structure = key_of(specs[i]) if key_of is not None else ("spec", i)
        except Exception:  # a spec the key cannot describe is analyzed on its own (and fails there)
            structure = ("spec", i)
        key = (_options_key(options), structure)
        groups.setdefault(key, ([], options))[0].append(i)
    return list(groups.values())


def _options_key(value):
    """A hashable, exact form of an analyzer's options (numbers, strings, lists, arrays), so
    that only specs with equal options share a stack (``repr`` would abbreviate large arrays)."""
    if isinstance(value, dict):
        return tuple(sorted((k, _options_key(v)) for k, v in value.items()))
    if isinstance(value, (list, tuple)):
        return tuple(_options_key(v) for v in value)
    if isinstance(value, np.ndarray):
        return ("array", value.shape, str(value.dtype), value.tobytes())
    return (type(value).__name__, repr(value))


def _run_stack(module, name: str, specs: list[GraspSpec], options: dict) -> list[Group | Exception]:
    """``module.analyze_stack`` on specs of one structure, or ``analyze`` on each; every spec's
    failure is its own (a stacked call that breaks is retried spec by spec)."""
    if len(specs) > 1 and stacked(module):
        try:
            return [_numerical(name, out) if isinstance(out, Exception) else out
                    for out in module.analyze_stack(specs, options)]
        except Exception:  # isolate: whatever broke the stack is found (and kept) spec by spec
            pass
    # each spec's own outcome: analyze() raises it again, a batch records it
    return [_numerical(name, out) if isinstance(out, Exception) else out
            for out in each_alone(module.analyze, specs, options)]


def _numerical(name: str, exc: Exception) -> Exception:
    """A numerical breakdown (e.g. an SVD that does not converge on absurd magnitudes) as the
    NumericalError the user sees; SpecErrors and NumericalErrors pass unchanged."""
    if isinstance(exc, (np.linalg.LinAlgError, FloatingPointError)):
        return NumericalError(f"{name}: {exc} (are the spec's magnitudes sensible?)")
    return exc


def locate(exc: SpecError, spec: GraspSpec) -> SpecError:
    """An analyzer's SpecError with the spec file and the line/column of its field path."""
    from graspcli.spec.load import nearest_position

    exc.file = exc.file or spec.source
    if exc.line is None and exc.path:
        exc.line, exc.column = nearest_position(spec.positions, exc.path)
    return exc


def provenance(spec: GraspSpec, argv: list[str] | None = None) -> Group:
    """Everything that changes from run to run, and nothing else."""
    return Group(attrs={
        "created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "host": platform.node(),
        "input_path": spec.source,
        "command": " ".join(argv if argv is not None else sys.argv),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "h5py": installed_version("h5py"),
    }, description="run metadata (ignored by diff)")


def installed_version(package: str) -> str:
    """The version of ``package`` without importing it where it is not loaded yet: importing
    h5py (or importlib.metadata) only to name its version costs a command that writes no HDF5
    file ~40 ms of start-up. Read from the package's ``*.dist-info/METADATA`` on ``sys.path``
    (as importlib.metadata reads it); the module's ``__version__`` when it is loaded or when no
    metadata is found.

    >>> import numpy
    >>> installed_version("numpy") == numpy.__version__
    True
    """
    import importlib
    import os

    loaded = sys.modules.get(package)
    if loaded is not None and getattr(loaded, "__version__", None):
        return loaded.__version__
    prefix = package.replace("-", "_").lower() + "-"
    for entry in sys.path:
        try:
            names = os.listdir(entry or ".")
        except OSError:
            continue
        for name in names:
            if name.lower().startswith(prefix) and name.endswith(".dist-info"):
                try:
                    with open(os.path.join(entry or ".", name, "METADATA"), encoding="utf-8") as fh:
                        for line in fh:
                            if line.startswith("Version:"):
                                return line.split(":", 1)[1].strip()
                            if not line.strip():  # end of the headers
                                break
                except OSError:
                    continue
    return importlib.import_module(package).__version__
