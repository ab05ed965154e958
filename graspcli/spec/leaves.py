"""Leaves of a model that may be stacked: floats for one spec, (P,) arrays in a sweep's build.

A section builder run by :class:`graspcli.spec.stack.StackBuilder` reads each swept field as a
(P,) array and every other field as one number; what it computes from them keeps that shape
(numpy broadcasting), so one builder serves one spec and P points.
"""

from __future__ import annotations

import numpy as np


def stack_last(items: list) -> np.ndarray:
    """Numbers read one by one (floats, or (P,) arrays where swept) as one vector on the last
    axis: (n,) for one spec, (P, n) when any is swept.

    >>> stack_last([1.0, 2.0]).shape, stack_last([1.0, np.array([2.0, 3.0])]).tolist()
    ((2,), [[1.0, 2.0], [1.0, 3.0]])
    """
    if all(np.ndim(v) == 0 for v in items):
        return np.array(items, dtype=float)
    return np.stack(np.broadcast_arrays(*[np.asarray(v, float) for v in items]), axis=-1)


def stack_rows(items: list) -> np.ndarray:
    """Vectors (d,) — or (P, d) where swept — as the rows of one matrix: (n, d), or (P, n, d).

    >>> stack_rows([np.zeros(2), np.ones(2)]).shape, stack_rows([np.zeros(2), np.ones((3, 2))]).shape
    ((2, 2), (3, 2, 2))
    """
    if all(np.ndim(v) <= 1 for v in items):
        return np.array(items, dtype=float)
    return np.stack(np.broadcast_arrays(*[np.asarray(v, float) for v in items]), axis=-2)


def diagonal(d) -> np.ndarray:
    """diag(d): (n, n) for d (n,), or (P, n, n) for each row of d (P, n) (the entries np.diag gives).

    >>> diagonal([1.0, 2.0]).tolist(), diagonal(np.ones((3, 2))).shape
    ([[1.0, 0.0], [0.0, 2.0]], (3, 2, 2))
    """
    d = np.asarray(d, dtype=float)
    return np.diag(d) if d.ndim == 1 else d[..., :, None] * np.eye(d.shape[-1])


def number(v):
    """A computed leaf as the model stores it: a float for one spec, the (P,) array when stacked.

    >>> number(np.float64(2.0)), number(np.array([1.0, 2.0])).tolist()
    (2.0, [1.0, 2.0])
    """
    return v if np.ndim(v) else float(v)


def full(leaf, size: int, shape: tuple = ()) -> np.ndarray:
    """A model leaf as (P, *shape): a stacked leaf as it is, an unstacked one repeated (a view).

    >>> full(2.0, 3).tolist(), full(np.array([[1.0], [2.0]]), 2, (1,)).tolist()
    ([2.0, 2.0, 2.0], [[1.0], [2.0]])
    """
    return np.broadcast_to(np.asarray(leaf, float), (size,) + tuple(shape))
