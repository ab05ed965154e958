"""The equilibrium test every analyzer makes: a residual is zero within a tolerance relative
to the problem's own force (or moment) scale, with an absolute floor.

``residual ≤ max(rtol · scale, FLOOR)``, where the scale (the largest contact force, N; times
the largest lever arm, m, for moments) and the residual's length are computed without
underflow or overflow (:func:`norm`; ``numpy.linalg.norm`` squares its entries, so a force of
1e-300 N has length 0 there and the tolerance vanished with it). FLOOR is the smallest normal
double, 2.2e-308 (in the residual's units): below it the residual is subnormal, i.e. pure
rounding, so the verdict is the same at every magnitude a spec can state.

>>> f = np.array([[1e-300, 0.0, 0.0], [-1e-300, 1e-316, 0.0]])
>>> bool(within(norm(f.sum(0)), np.max(norm(f)), 1e-6)), float(np.linalg.norm(f[0]))
(True, 0.0)
"""

from __future__ import annotations

import numpy as np

#: The absolute floor of every equilibrium tolerance (the smallest normal double).
FLOOR = float(np.finfo(float).tiny)


def norm(x, axis: int = -1) -> np.ndarray:
    """Euclidean length along ``axis`` without underflow or overflow (hypot, pairwise)."""
    x = np.abs(np.asarray(x, float))
    if x.shape[axis] == 0:
        return np.zeros(np.delete(x.shape, axis if axis >= 0 else x.ndim + axis))
    return np.hypot.reduce(x, axis=axis)


def within(residual, scale, rtol: float) -> np.ndarray:
    """``residual ≤ max(rtol · scale, FLOOR)``, elementwise (same units for both)."""
    return np.asarray(residual) <= np.maximum(rtol * np.asarray(scale, float), FLOOR)
