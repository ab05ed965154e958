"""Closed-form inverses, determinants and condition numbers of stacks of 1×1 to 3×3 matrices.

A sweep evaluates one small matrix per point; LAPACK's per-matrix call then costs more than
the arithmetic, so the blocks of the planar reduction (U_αα, U_tt) and the modal series
stiffness are inverted here by cofactors, elementwise over the stack (``(..., n, n)``).

>>> M = np.array([[[2.0, 1.0], [1.0, 3.0]]])
>>> inv, det = inverse(M)
>>> inv.tolist(), det.tolist(), bool(np.isclose(condition_1(M)[0], np.linalg.cond(M[0], 1)))
([[[0.6, -0.2], [-0.2, 0.4]]], [5.0], True)
"""

from __future__ import annotations

import numpy as np


def adjugate(m: list) -> tuple[list, np.ndarray]:
    """Adjugate and determinant of the n × n matrices (n ≤ 3) with entries ``m[r][k]`` (each an
    array over the stack), in closed form (M⁻¹ = adj / det); adj as nested lists of entries."""
    n = len(m)
    if n == 1:
        return [[np.ones_like(m[0][0])]], m[0][0]
    if n == 2:
        (a, b), (c, d) = m
        return [[d, -b], [-c, a]], a * d - b * c
    (a, b, c), (d, e, f), (g, h, i) = m
    co = [[e * i - f * h, f * g - d * i, d * h - e * g],
          [c * h - b * i, a * i - c * g, b * g - a * h],
          [b * f - c * e, c * d - a * f, a * e - b * d]]  # cofactors C_rk
    return [[co[k][r] for k in range(3)] for r in range(3)], a * co[0][0] + b * co[0][1] + c * co[0][2]  # adj = Cᵀ


def _entries(M: np.ndarray) -> list:
    """The entries of (..., n, n) as contiguous (...) arrays: the closed forms read each entry
    of every matrix, and strided reads of a (P, n, n) stack cost more than one copy."""
    c = np.ascontiguousarray(np.moveaxis(M, (-2, -1), (0, 1)))
    return [[c[r, k] for k in range(M.shape[-1])] for r in range(M.shape[-2])]


def inverse(M: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Inverse and determinant of (..., n, n): by cofactors for n ≤ 3 (NaN/inf where singular),
    else LAPACK."""
    n = M.shape[-1]
    if n > 3:
        return np.linalg.inv(M), np.linalg.det(M)
    adj, det = adjugate(_entries(M))
    return np.stack([np.stack(row, -1) for row in adj], -2) / det[..., None, None], det


def condition_1(M: np.ndarray) -> np.ndarray:
    """The 1-norm condition number ‖M‖₁ ‖M⁻¹‖₁ of (..., n, n), inf where M is singular (NaN
    where an entry is NaN); by cofactors for n ≤ 3, else LAPACK. Within a factor n of the
    2-norm condition number: it tells a singular matrix from a regular one as well."""
    n = M.shape[-1]
    if n > 3:
        return np.linalg.cond(M, 1)
    # scaled by the largest entry (the condition number is scale-free): the cofactors of
    # entries of 1e±150 would over- or underflow
    scale = np.max(np.abs(M), axis=(-2, -1))
    scale = np.where((scale > 0) & np.isfinite(scale), scale, 1.0)
    m = _entries(M / scale[..., None, None])
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        adj, det = adjugate(m)
        norm_1 = lambda X: np.max([sum(np.abs(X[r][k]) for r in range(n)) for k in range(n)], axis=0)  # noqa: E731
        cond = norm_1(m) * norm_1(adj) / np.abs(det)
    return np.where(det == 0, np.inf, cond)
