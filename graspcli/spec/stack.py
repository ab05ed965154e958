"""One spec's model with swept leaves: the section builders run once on (P,) arrays.

A sweep varies a few numeric fields of one spec over P points. Instead of building P specs,
:func:`build_stack` runs the spec's own builder once with a :class:`StackBuilder`: every swept
field reads as its (P,) array of values (SI), every other field as the spec gives it, and each
semantic check a section states with ``b.check`` records, per point, the first check that point
fails — the same field path and words :class:`~graspcli.spec.build.Builder` raises for a spec
with that value. What comes out is the section models with a leading stack axis on the leaves
that depend on a swept field (and no axis on the others: use :func:`full` to broadcast).

The common part (``object``, ``gravity``) is always built stacked. A section opts in with
``STACKABLE = True`` (and ``STACKABLE_OPTIONS = True`` for its analyzers' numeric options, when
their hooks read the options of the stacked spec) once its builder states every value-dependent check
with ``b.check`` and computes with numpy on values that may be arrays. A swept field that a
section not stackable reads, that no ``number`` reads (a field the builder reads otherwise) or
that feeds a construction the stacked build cannot express raises :class:`NotStackable`: the
sweep is then evaluated point by point, which is always right, only slower.

>>> from graspcli.spec import load_spec
>>> stack = build_stack(load_spec("specs/gravity_spring_cone.yaml"), {"object.mass": np.array([4.0, -1.0])})
>>> stack.spec.sections["gravity_spring"].mass.tolist(), stack.rejections.text().tolist()
([4.0, -1.0], ['', 'object.mass: must be >= 0, got -1'])
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from typing import Any

import numpy as np

from graspcli.errors import SpecError
from graspcli.spec.build import Builder
from graspcli.spec.checks import Message, NotStackable, Rejections, bound_message
from graspcli.spec.leaves import diagonal, stack_last
from graspcli.spec.load import Document
from graspcli.spec.model import GraspSpec
from graspcli.spec.paths import parse_path


__all__ = ["NotStackable", "StackBuilder", "StackedSpec", "build_stack"]


@dataclass(frozen=True)
class StackedSpec:
    """One spec's model at P points: ``spec`` with stacked leaves, and each point's rejection."""

    spec: GraspSpec
    rejections: Rejections
    size: int  # P

    @property
    def valid(self) -> np.ndarray:
        """(P,) bool: the points the builder accepts."""
        return self.rejections.valid


class StackBuilder(Builder):
    """A :class:`Builder` whose swept fields read as (P,) arrays and whose checks record per point."""

    def __init__(self, doc: Document, file: str, overrides: dict[str, np.ndarray]):
        super().__init__(doc, file)
        self.overrides = {path: np.asarray(v, float) for path, v in overrides.items()}
        self.size = len(next(iter(self.overrides.values())))
        self.rejections = Rejections(self.size)
        self.read: set[str] = set()  # the swept fields read so far
        self.common: set[str] | None = None  # those of the common part, once a section begins

    @property
    def valid(self) -> np.ndarray:
        return self.rejections.valid

    def begin_section(self, section) -> None:
        if self.common is None:  # the common part (object, gravity) is built before every section
            self.common = set(self.read)
        if self.common and not getattr(section, "STACKABLE", False):
            # the swept object or gravity would reach a builder that takes each as one number
            raise NotStackable(f"the {section.KEY} section reads the swept {sorted(self.common)[0]} one spec at a time")
        super().begin_section(section)

    def check(self, ok, path: str, message: Message) -> None:
        ok = np.asarray(ok, bool)
        if ok.size == 1 and not isinstance(message, str):  # one value for every point: one message
            message = message(0) if not ok.all() else ""
        self.rejections.check(ok.reshape(-1) if ok.size == self.size and ok.ndim else ok, path, message)

    def number(self, value: Any, path: str, kind: str | None = None, *, gt: float | None = None,
               ge: float | None = None):
        if path not in self.overrides:
            return super().number(value, path, kind, gt=gt, ge=ge)
        if not getattr(self.section, "STACKABLE_OPTIONS" if path.startswith("analyses.") else "STACKABLE",
                       self.section is None):
            # a section not stackable reads numbers one by one; options are one set per stack unless the
            # section's analyzers take them stacked (their hooks then read the stacked spec's options)
            raise NotStackable(f"{path}: built one spec at a time")
        self.read.add(path)
        v = self.overrides[path]
        self.check(np.isfinite(v), path, lambda i: f"expected a finite number, got {float(v[i])!r}")
        if gt is not None:
            self.check(v > gt, path, bound_message(v, gt=gt))
        if ge is not None:
            self.check(v >= ge, path, bound_message(v, ge=ge))
        return v

    def vector(self, values: list, path: str, kind: str | None = None) -> np.ndarray:
        """(n,) as one spec gives it, or (P, n) when an entry is swept."""
        return stack_last([self.number(v, f"{path}[{i}]", kind) for i, v in enumerate(values)])

    def matrix(self, rows: list, path: str, kind: str | None = None) -> np.ndarray:
        """(n, m), or (P, n, m) when an entry is swept."""
        got = [self.vector(r, f"{path}[{i}]", kind) for i, r in enumerate(rows)]
        if all(np.ndim(r) == 1 for r in got):
            return np.array(got)
        return np.stack([np.broadcast_to(r, (self.size, np.shape(r)[-1])) for r in got], axis=-2)

    def square_or_diagonal(self, value: list, path: str, kind: str | None = None) -> np.ndarray:
        if any(isinstance(v, list) for v in value):
            return super().square_or_diagonal(value, path, kind)
        return diagonal(self.vector(value, path, kind))

    def one_value(self, path: str) -> None:
        if any(q == path or q.startswith((path + "[", path + ".")) for q in self.overrides):
            raise NotStackable(f"{path}: one value for every point in the stacked model")

    def transform(self, steps: list, path: str) -> np.ndarray:
        """The frame as one spec builds it; memoised on its written steps, since a sweep rebuilds
        its spec for every chunk and every step of a boundary search with the same frames."""
        if any(p.startswith(path + "[") for p in self.overrides):
            raise NotStackable(f"{path}: a swept frame is built point by point")
        key = repr(steps)
        frame = _FRAMES.get(key)
        if frame is None:
            if len(_FRAMES) >= 1024:  # the frames of a few specs' sweeps; dropped wholesale beyond
                _FRAMES.clear()
            frame = _FRAMES[key] = super().transform(steps, path)
        return frame.copy()


#: The frames of stacked builds by their written steps (a transform's value depends on them alone).
_FRAMES: dict = {}


def _with_leaves(data, overrides: dict) -> dict:
    """``data`` with a number at every swept path, as the sweep's point-by-point path sets one
    into each point's document: a leaf the spec leaves to a default is created (a contact's own
    μ, a joint's own stiffness beside joint_defaults), a list the sweep sets as one number (a
    matrix written as its diagonal) becomes that number. The builder reads the values from
    ``overrides``; the placeholder is the first point's."""
    unset = [path for path in overrides if not _is_number(_at(data, parse_path(path)))]
    if not unset:
        return data
    data = copy.deepcopy(data)
    for path in unset:
        *parents, leaf = parse_path(path)
        node = _at(data, parents)
        try:
            node[leaf] = float(overrides[path][0])
        except (KeyError, IndexError, TypeError):
            raise NotStackable(f"{path}: no such field to sweep") from None
    return data


def _at(data, parts: list):
    """The node at ``parts`` of plain data, None where there is none."""
    node = data
    for part in parts:
        try:
            node = node[part]
        except (KeyError, IndexError, TypeError):
            return None
    return node


def _is_number(node) -> bool:
    """A field a builder reads as one quantity (a number, or an expression string)."""
    return isinstance(node, (int, float, str)) and not isinstance(node, bool)


def build_stack(spec: GraspSpec, overrides: dict[str, np.ndarray]) -> StackedSpec:
    """``spec`` rebuilt with the fields ``overrides`` maps (field path → (P,) values, SI) swept.

    Raises :class:`NotStackable` when the stacked build cannot take these fields.
    """
    builder = StackBuilder(Document(data=_with_leaves(spec.data, overrides), positions=dict(spec.positions)),
                           spec.source, overrides)
    try:
        stacked = builder.spec(spec.text)
    except SpecError as exc:  # a check that is not stated on stacks: each point is built on its own
        raise NotStackable(f"{exc.path}: {exc.message}") from None
    except (TypeError, ValueError) as exc:  # a stacked common leaf (object.mass) in a scalar-only builder
        raise NotStackable(f"a builder took a swept value as one number: {exc}") from None
    unread = set(builder.overrides) - builder.read
    if unread:
        raise NotStackable(f"{sorted(unread)[0]}: not read as a number by its section's builder")
    return StackedSpec(spec=stacked, rejections=builder.rejections, size=builder.size)
