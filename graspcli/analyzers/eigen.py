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


def definiteness_tolerance(eigenvalues: np.ndarray, rtol: float) -> np.ndarray:
    """tol = rtol · max |λ|, at least the smallest positive normal float, of each eigenvalue
    vector of a stack (..., k) → (...)."""
    lam = np.asarray(eigenvalues, float)
    return np.maximum(rtol * np.max(np.abs(lam), axis=-1, initial=0.0), np.finfo(float).tiny)


def definiteness_verdicts(eigenvalues: np.ndarray, rtol: float) -> np.ndarray:
    """"stable" (all > tol), "unstable" (any < −tol) or "not guaranteed" (a zero within tol) of
    each eigenvalue vector of a stack (..., k) → (...) str; tol from :func:`definiteness_tolerance`."""
    lam = np.asarray(eigenvalues, float)
    tol = definiteness_tolerance(lam, rtol)[..., None]
    return np.where(np.all(lam > tol, axis=-1), "stable",
                    np.where(np.any(lam < -tol, axis=-1), "unstable", "not guaranteed"))


def definiteness_verdict(eigenvalues: np.ndarray, rtol: float) -> tuple[str, float]:
    """(verdict, tol) of one eigenvalue vector: :func:`definiteness_verdicts` of a stack of one."""
    return str(definiteness_verdicts(eigenvalues, rtol)), float(definiteness_tolerance(eigenvalues, rtol))
