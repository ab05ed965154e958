"""The analyzer registry: name → module.

An analyzer module has ``NAME`` (as in ``--analyzer`` and the result group), ``SECTION`` (the
spec section it reads, see :mod:`graspcli.spec.sections`; optionally ``SECTIONS``, every
section it can read, any one of which makes it available) and ``analyze(spec, options) ->
Group``. Analyzers compute; they never print or touch files.
"""

from __future__ import annotations

from types import ModuleType

from graspcli.analyzers import closure, contact_dynamics, gravity_spring, rolling, sliding, modal

ANALYZERS: dict[str, ModuleType] = {m.NAME: m for m in (sliding, rolling, gravity_spring, contact_dynamics, modal,
                                                           closure)}
