"""The analyzer registry: name → module, and the contract every analyzer module keeps.

An analyzer module (:class:`Analyzer`) has ``NAME`` (as in ``--analyzer`` and the result group),
``SECTION`` (the spec section it reads, see :mod:`graspcli.spec.sections`; optionally
``SECTIONS``, every section it can read, any one of which makes it available), ``analyze(spec,
options) -> Group`` whose group carries the verdict record (:mod:`graspcli.verdict`), and
optionally ``sweep(spec, options, overrides) -> SweepFigures | None``, the vectorized
evaluation of a sweep (None: evaluate point by point). Analyzers compute; they never print or
touch files.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

from graspcli.analyzers import closure, contact_dynamics, gravity_spring, modal, rolling, sliding
from graspcli.results import Group


@runtime_checkable
class Analyzer(Protocol):
    """What the pipeline, sweeps and batches rely on in an analyzer module."""

    NAME: str
    SECTION: str

    def analyze(self, spec, options: dict) -> Group:
        """The analyzer's result group for ``spec`` with the given options (SI units)."""


ANALYZERS: dict[str, Analyzer] = {m.NAME: m for m in (sliding, rolling, gravity_spring, contact_dynamics, modal,
                                                         closure)}
