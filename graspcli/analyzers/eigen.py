"""Eigen-decompositions shared by the analyzers: sorted, sign-fixed, and a definiteness verdict."""

from __future__ import annotations

import numpy as np


def sorted_eigh(H: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues in descending order and unit eigenvectors (columns), sign fixed so that
    each vector's largest-magnitude component is positive (deterministic, diff-friendly)."""
    lam, V = np.linalg.eigh(H)
    lam, V = lam[..., ::-1], V[..., ::-1]
    idx = np.argmax(np.abs(V), axis=-2)[..., None, :]
    sign = np.sign(np.take_along_axis(V, idx, axis=-2))
    sign = np.where(sign == 0, 1.0, sign)
    return lam, V * sign


def definiteness_verdict(eigenvalues: np.ndarray, rtol: float) -> tuple[str, float]:
    """"stable" (all > tol), "unstable" (any < −tol) or "not guaranteed" (a zero within tol).

    tol = rtol · max |λ| (and at least the smallest positive normal float). One matrix only.
    """
    lam = np.asarray(eigenvalues, float)
    tol = max(rtol * float(np.max(np.abs(lam))) if lam.size else 0.0, np.finfo(float).tiny)
    if np.all(lam > tol):
        return "stable", tol
    if np.any(lam < -tol):
        return "unstable", tol
    return "not guaranteed", tol


def definiteness_verdicts(eigenvalues: np.ndarray, rtol: float) -> np.ndarray:
    """:func:`definiteness_verdict` for a stack of eigenvalue vectors (..., k) → (...) str."""
    lam = np.asarray(eigenvalues, float)
    tol = np.maximum(rtol * np.max(np.abs(lam), axis=-1), np.finfo(float).tiny)[..., None]
    return np.where(np.all(lam > tol, axis=-1), "stable",
                    np.where(np.any(lam < -tol, axis=-1), "unstable", "not guaranteed"))
