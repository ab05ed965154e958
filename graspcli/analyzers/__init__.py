"""The analyzer registry: name → module, and the contract every analyzer module keeps.

An analyzer module (:class:`Analyzer`) has ``NAME`` (as in ``--analyzer`` and the result group),
``SECTION`` (the spec section it reads, see :mod:`graspcli.spec.sections`; optionally
``SECTIONS``, every section it can read, any one of which makes it available), ``analyze(spec,
options) -> Group`` whose group carries the verdict record (:mod:`graspcli.verdict`), and
optionally ``sweep(spec, options, overrides) -> SweepFigures | None``, the vectorized
evaluation of a sweep (None: evaluate point by point). Analyzers compute; they never print or
touch files.

Stacks of specs: an analyzer that can analyze many specs as one stack of arrays has
``stack_key(spec) -> Hashable`` (specs with equal keys have the same structure: finger, joint,
contact counts and whatever else fixes its arrays' shapes and its result tree's layout) and
``analyze_stack(specs, options) -> list[Group | Exception]``: for specs of one key and one set of
options, exactly what ``analyze`` returns for each, or in its place the exception ``analyze``
raises for it (SpecError with its field path, NumericalError). ``analyze(spec, options)`` is then
``analyze_stack([spec], options)[0]`` (raised if it is an exception): one code path for one spec
and for many. :func:`graspcli.pipeline.analyze_many` groups a batch's specs by key and options;
an analyzer without ``analyze_stack`` is called spec by spec.

The registry imports an analyzer's module the first time it is looked up, not before: a
command that runs only the planar analyzers never pays for the others' imports (and their
spec sections' or scipy's), which is most of a short command's start-up time.
"""

from __future__ import annotations

import importlib
from collections.abc import Iterator, Mapping
from typing import Protocol, runtime_checkable

from graspcli.results import Group


@runtime_checkable
class Analyzer(Protocol):
    """What the pipeline, sweeps and batches rely on in an analyzer module."""

    NAME: str
    SECTION: str

    def analyze(self, spec, options: dict) -> Group:
        """The analyzer's result group for ``spec`` with the given options (SI units)."""


def stack_of_one(analyze_stack, spec, options: dict) -> Group:
    """``analyze`` as the stack of one of ``analyze_stack``: the spec's group, or its exception
    raised (one code path for one spec and for many)."""
    (out,) = analyze_stack([spec], options)
    if isinstance(out, Exception):
        raise out
    return out


def stacked_sweep(figures):
    """The ``sweep(spec, options, overrides)`` hook of an analyzer from ``figures(stack, options)
    -> SweepFigures``, where ``stack`` is the spec rebuilt with the swept fields as (P,) arrays
    (:func:`graspcli.spec.stack.build_stack`: the section builders' own checks give each point's
    rejection). ``figures`` raises :class:`~graspcli.spec.stack.NotStackable` for swept leaves
    its stacked core does not take, and a breakdown of the stacked core as a whole (NumericalError,
    LinAlgError) is not localised to points: the hook then returns None (the sweep goes point by point)."""
    def sweep(spec, options: dict, overrides: dict):
        import numpy as np

        from graspcli.errors import NumericalError
        from graspcli.spec.stack import NotStackable, build_stack

        if not overrides:
            return None
        # what rejected points compute is discarded; non-finite values there are expected
        with np.errstate(all="ignore"):
            try:
                return figures(build_stack(spec, overrides), options)
            except (NotStackable, NumericalError, np.linalg.LinAlgError):  # a breakdown the stack does not
                return None  # localise to points: each point on its own, which is always right

    sweep.__doc__ = figures.__doc__
    return sweep


def each_alone(analyze, specs, options: dict) -> list:
    """Each spec through ``analyze`` on its own, its exception in its place: what a stack that
    broke down as a whole (a singular system at one spec) falls back to."""
    out = []
    for spec in specs:
        try:
            out.append(analyze(spec, options))
        except Exception as exc:  # the spec's own outcome, as analyze_stack returns it
            out.append(exc)
    return out


def outcomes(specs, verdict, error, error_path, name: str, tree) -> list:
    """Each spec's outcome from a stacked evaluation's per-point record: its SpecError (verdict
    "invalid": ``error`` at ``error_path``), its NumericalError ("failed"), else ``tree(i)``."""
    from graspcli.errors import NumericalError, SpecError

    out = []
    for i, spec in enumerate(specs):
        if verdict[i] == "invalid":
            out.append(SpecError(error[i], file=spec.source, path=error_path[i]))
        elif verdict[i] == "failed":
            out.append(NumericalError(error[i], path=name))
        else:
            out.append(tree(i))
    return out


def stacked(module) -> bool:
    """Whether an analyzer module analyzes stacks of specs (``stack_key`` and ``analyze_stack``)."""
    return callable(getattr(module, "stack_key", None)) and callable(getattr(module, "analyze_stack", None))


#: name → module of each analyzer, in registry order (graspcli.ANALYZER_NAMES is the same list)
MODULES = {
    "sliding": "graspcli.analyzers.sliding",
    "rolling": "graspcli.analyzers.rolling",
    "gravity-spring": "graspcli.analyzers.gravity_spring",
    "contact-dynamics": "graspcli.analyzers.contact_dynamics",
    "modal": "graspcli.analyzers.modal",
    "closure": "graspcli.analyzers.closure",
}


class Registry(Mapping):
    """A read-only mapping name → analyzer module that imports each module on first lookup.

    Iterating, ``len`` and ``in`` see the names only; ``registry[name]`` (and ``values()``,
    ``items()``) import the modules they return. A module whose ``NAME`` is not its key is an
    error at lookup, so a renamed analyzer cannot hide behind the list.
    """

    def __init__(self, modules: dict[str, str]):
        self._modules = dict(modules)

    def __getitem__(self, name: str) -> Analyzer:
        module = importlib.import_module(self._modules[name])
        if module.NAME != name:
            raise RuntimeError(f"{self._modules[name]} has NAME {module.NAME!r}, registered as {name!r}")
        return module

    def __iter__(self) -> Iterator[str]:
        return iter(self._modules)

    def __len__(self) -> int:
        return len(self._modules)

    def __contains__(self, name: object) -> bool:
        return name in self._modules

    def __repr__(self) -> str:
        return f"Registry({list(self._modules)})"


ANALYZERS: Mapping[str, Analyzer] = Registry(MODULES)
