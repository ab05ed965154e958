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
from pathlib import Path

import numpy as np

from graspcli import FORMAT_VERSION, __version__
from graspcli.analyzers import ANALYZERS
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
    """Run the analyzers on ``spec`` and return the root result tree (without provenance)."""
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
    for name, options in selected_analyses(spec, names).items():
        try:
            root.children[name] = ANALYZERS[name].analyze(spec, options)
        except SpecError as exc:
            raise locate(exc, spec) from None
        except (np.linalg.LinAlgError, FloatingPointError) as exc:
            # e.g. an SVD that does not converge on absurd magnitudes: a numerical failure
            raise NumericalError(f"{name}: {exc} (are the spec's magnitudes sensible?)") from None
    return root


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
