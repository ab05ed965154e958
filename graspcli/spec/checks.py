"""Semantic checks stated once, on stacks: one grasp raises, a sweep gets a rejection per point.

A section states each check as a predicate on arrays with its field path and a message that
shows the offending value. Building one spec is a stack of one: the first failed check raises
:class:`graspcli.errors.SpecError` with that path. A sweep or batch evaluates the same checks on
a stack of P points and keeps, per point, the first check it fails — the same path and the same
words as the single spec would raise.

>>> import numpy as np
>>> rej = Rejections(3)
>>> rej.check(np.array([1.0, -2.0, 3.0]) > 0, "planar.fingers[0].contact.normal_force",
...           lambda i: f"must be > 0, got {[1.0, -2.0, 3.0][i]:g}")
>>> rej.text().tolist()
['', 'planar.fingers[0].contact.normal_force: must be > 0, got -2', '']
"""

from __future__ import annotations

from typing import Callable, Union

import numpy as np

Message = Union[str, Callable[[int], str]]


class NotStackable(Exception):
    """Swept fields a stacked build or core cannot take as (P,) arrays (a frame, a field read
    other than as a number, …): evaluate those points one by one instead."""


class Rejections:
    """The first failed check of each of P points: its field path and message ("" where none)."""

    def __init__(self, n: int):
        self.paths = np.full(n, "", dtype=object)
        self.messages = np.full(n, "", dtype=object)
        self._valid = np.ones(n, dtype=bool)

    def check(self, ok, path: str, message: Message) -> None:
        """Record ``message`` (a string, or a function of the point index that formats the
        point's values) at every point where ``ok`` is false and no earlier check failed."""
        ok = np.broadcast_to(np.asarray(ok, bool), self._valid.shape)
        new = np.flatnonzero(~ok & self._valid)
        if new.size == 0:
            return
        self._valid[new] = False
        self.paths[new] = path
        self.messages[new] = message if isinstance(message, str) else [message(int(i)) for i in new]

    @property
    def valid(self) -> np.ndarray:
        """(P,) bool: the points that passed every check so far."""
        return self._valid.copy()

    def text(self) -> np.ndarray:
        """(P,) str: ``"<path>: <message>"`` as a sweep records it, "" for valid points."""
        bad = np.flatnonzero(~self._valid)
        texts = [f"{p}: {m}" if p else str(m) for p, m in zip(self.paths[bad], self.messages[bad])]
        out = np.full(self._valid.shape, "", dtype=f"U{max([1] + [len(t) for t in texts])}")
        out[bad] = texts
        return out

    def first(self) -> tuple[str, str] | None:
        """(path, message) of the first rejected point, None if every point is valid."""
        bad = np.flatnonzero(~self._valid)
        return None if bad.size == 0 else (str(self.paths[bad[0]]), str(self.messages[bad[0]]))


def bound_message(value, gt: float | None = None, ge: float | None = None) -> Callable[[int], str]:
    """The message of a violated bound, as the schema and the builder word it.

    >>> bound_message([-1.0], gt=0)(0)
    'must be > 0, got -1'
    """
    values = np.atleast_1d(np.asarray(value, float))
    op, bound = (">", gt) if gt is not None else (">=", ge)
    return lambda i: f"must be {op} {bound:g}, got {values[i if values.size > 1 else 0]:g}"
