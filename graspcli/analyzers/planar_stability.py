"""When a planar grasp is stable: the one definition the sliding and rolling analyzers use.

The grasp is at a strict minimum of its total energy iff the object stiffness H is positive
definite **and** every finger's internal conditions hold — U_αα ≻ 0 and the redundant-joint
Schur complement U_ββ − U_βα U_αα⁻¹ U_αβ ≻ 0 (eqs. 34 sliding, 46 rolling), or, for a finger
of fewer than three joints, its whole internal stiffness U_tt ≻ 0. (H is the Schur complement
of the internal block in the full energy Hessian, so the full Hessian is positive definite iff
both H and the internal block are.) The same function decides one grasp (``analyze``) and a
stack of them (sweeps), so the verdict cannot differ between the two.

Each part is judged with :func:`graspcli.analyzers.eigen.definiteness_verdicts` against its own
scale (an eigenvalue within ``eigen_rtol · max|λ|`` of zero counts as zero). The margin is > 0
exactly where the grasp is stable: the smallest eigenvalue of H while every part holds, else
the smallest eigenvalue of the deciding part (the failing part with the smallest eigenvalue
relative to its own scale), clipped to ≤ 0. Units: H's eigenvalues are N/m, N/rad or N·m/rad;
U_αα is N/m; the Schur complement N·m/rad (revolute joints) or N/m (prismatic).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from graspcli.analyzers import eigen
from graspcli.analyzers import planar as pl
from graspcli.results import POSE_LABELS

MARGIN_NAME = ("smallest eigenvalue of H while every finger's conditions hold, else of the failing "
               "condition (≤ 0)")
MARGIN_UNITS = "mixed (N/m, N/rad, N·m/rad)"
_CONDITION_TEXT = {
    "U_aa": ("contact stiffness U_αα", {"sliding": "eq. 34a", "rolling": "eq. 46a"}),
    "schur": ("redundant-joint Schur complement", {"sliding": "eq. 34b", "rolling": "eq. 46b"}),
    "U_tt": ("internal stiffness U_tt", {"sliding": "the freedom a finger of < 3 joints keeps",
                                         "rolling": "the freedom a finger of < 3 joints keeps"}),
}


@dataclass
class Part:
    """One condition of the definition, over the stack."""

    label: str  # "H", or "<finger>.<condition>" (condition: U_aa, schur, U_tt)
    matrix: np.ndarray  # (..., k, k) the matrix judged
    units: str
    eigenvalues: np.ndarray  # (..., k) descending
    verdict: np.ndarray  # (...) str
    tolerance: np.ndarray  # (...) zero tolerance of this part


@dataclass
class GraspStability:
    """The verdict of a planar grasp and what it rests on, over the stack (leading shape (...))."""

    verdict: np.ndarray  # (...) "stable" | "unstable" | "not guaranteed"
    stable: np.ndarray  # (...) bool
    margin: np.ndarray  # (...) > 0 exactly where stable
    deciding: np.ndarray  # (...) label of the deciding part ("H" where stable)
    parts: list[Part]


def condition_units(finger) -> dict[str, str]:
    """Units of each internal condition of ``finger`` (a spec PlanarFinger)."""
    kinds = {j.kind for j in finger.joints}
    joint = "N·m/rad" if kinds == {"revolute"} else ("N/m" if kinds == {"prismatic"} else "N·m/rad or N/m")
    return {"U_aa": "N/m", "schur": joint, "U_tt": "mixed (N/m, N·m/rad)"}


def parts_of(H: np.ndarray, fingers, reds: list[pl.FingerReduction], rtol: float,
             lam_H: np.ndarray | None = None) -> list[Part]:
    """H and every finger's conditions, each with its eigenvalues (descending) and verdict;
    ``lam_H``: H's eigenvalues (descending) when already at hand."""
    parts = [_part("H", MARGIN_UNITS, H, rtol, lam_H)]
    for finger, red in zip(fingers, reds):
        units = condition_units(finger)
        for name, M in pl.stability_conditions(red).items():
            if M.shape[-1]:
                parts.append(_part(f"{finger.name}.{name}", units[name], M, rtol))
    return parts


def _part(label: str, units: str, M: np.ndarray, rtol: float, lam: np.ndarray | None = None) -> Part:
    finite = np.all(np.isfinite(M), axis=(-1, -2))
    if lam is None:
        lam = np.full(M.shape[:-1], np.nan)
        if np.any(finite):
            lam[finite] = symmetric_eigenvalues(M[finite])
    verdict = np.where(finite, eigen.definiteness_verdicts(np.where(finite[..., None], lam, 0.0), rtol),
                       "not guaranteed")
    tol = eigen.definiteness_tolerance(np.where(finite[..., None], lam, 0.0), rtol)
    return Part(label=label, matrix=M, units=units, eigenvalues=lam, verdict=np.asarray(verdict, dtype="U14"),
                tolerance=tol)


def symmetric_eigenvalues(M: np.ndarray) -> np.ndarray:
    """Descending eigenvalues of symmetric (..., n, n); closed form for n ≤ 2 (the contact blocks
    U_αα and most Schur complements are 1×1 or 2×2, where LAPACK's per-matrix cost dominates).

    >>> symmetric_eigenvalues(np.array([[[2.0, 1.0], [1.0, 2.0]]])).tolist()
    [[3.0, 1.0]]
    """
    n = M.shape[-1]
    if n == 1:
        return M[..., 0, :].copy()
    if n == 2:
        mean = 0.5 * (M[..., 0, 0] + M[..., 1, 1])
        radius = np.hypot(0.5 * (M[..., 0, 0] - M[..., 1, 1]), M[..., 0, 1])
        return np.stack([mean + radius, mean - radius], axis=-1)
    return np.linalg.eigvalsh(M)[..., ::-1]


def grasp_stability(H: np.ndarray, fingers, reds: list[pl.FingerReduction], rtol: float,
                    lam_H: np.ndarray | None = None) -> GraspStability:
    """Stable iff H ≻ 0 and every finger's conditions hold (eqs. 34/46), batched over (...);
    ``lam_H``: H's eigenvalues (descending) when already at hand."""
    parts = parts_of(H, fingers, reds, rtol, lam_H)
    rank = np.stack([(p.verdict == "not guaranteed") + 2 * (p.verdict == "unstable") for p in parts])
    worst = np.max(rank, axis=0)
    lam_min = np.stack([p.eigenvalues[..., -1] for p in parts])
    scale = np.stack([np.max(np.abs(np.nan_to_num(p.eigenvalues)), axis=-1) for p in parts])
    with np.errstate(invalid="ignore", divide="ignore"):
        relative = np.where(np.isfinite(lam_min), lam_min / np.where(scale > 0, scale, 1.0), -np.inf)
    # among the parts with the worst verdict, the one with the smallest relative eigenvalue decides
    relative = np.where(rank == worst, relative, np.inf)
    pick = np.argmin(relative, axis=0)
    picked = np.take_along_axis(lam_min, pick[None], axis=0)[0]
    stable = worst == 0
    margin = np.where(stable, lam_min[0], np.minimum(np.nan_to_num(picked, nan=0.0), 0.0))
    labels = np.array([p.label for p in parts])
    verdict = np.asarray(np.array(["stable", "not guaranteed", "unstable"])[worst])
    return GraspStability(verdict=verdict, stable=np.asarray(stable), margin=np.asarray(margin),
                          deciding=np.asarray(np.where(stable, "H", labels[pick])), parts=parts)


def reason(gs: GraspStability, eigenvectors: np.ndarray, contact: str, rtol: float) -> str:
    """The verdict of one grasp (stack shape ``()``) in words, naming every failing part.

    ``eigenvectors``: H's unit eigenvectors (columns, descending order), to name the direction
    of its softest eigenvalue.

    >>> H = np.diag([3.0, -2.0, 1.0])
    >>> gs = GraspStability(verdict=np.array("unstable"), stable=np.array(False), margin=np.array(-2.0),
    ...     deciding=np.array("H"), parts=[_part("H", MARGIN_UNITS, H, 1e-9)])
    >>> reason(gs, np.eye(3)[:, [0, 2, 1]], "sliding", 1e-9)
    'unstable: stiffness -2 N/m along y (translation)'
    """
    verdict = str(gs.verdict[()])
    if verdict == "stable":
        lam = float(gs.parts[0].eigenvalues[-1])
        units, kind, axis = _direction(eigenvectors[:, -1])
        return f"stable: smallest eigenvalue {fmt(lam)} {units}, {kind} {axis}; fingers hold"
    failing = [p for p in gs.parts if str(p.verdict[()]) != "stable"]
    deciding = str(gs.deciding[()])
    failing.sort(key=lambda p: p.label != deciding)
    texts = [_part_text(p, eigenvectors, contact, rtol) for p in failing]
    return f"{verdict}: " + "; ".join(texts)


def _part_text(p: Part, eigenvectors: np.ndarray, contact: str, rtol: float) -> str:
    lam = float(p.eigenvalues[-1])
    if p.label == "H":
        units, kind, axis = _direction(eigenvectors[:, -1])
        what = f"stiffness {fmt(lam)} {units} {'along' if kind == 'translation' else 'about'} {axis} ({kind})"
    else:
        finger, cond = p.label.rsplit(".", 1)
        name, eq = _CONDITION_TEXT[cond]
        what = f"finger {finger}, {name} {fmt(lam)} {p.units} ({eq[contact]})"
        if not np.isfinite(lam):
            what = f"finger {finger}, {name} undefined (U_αα is singular)"
    if str(p.verdict[()]) == "not guaranteed":
        what += (f", within the zero tolerance ±{fmt(float(p.tolerance))} (eigen_rtol {rtol:g} × max |λ|), "
                 f"so the second-order test cannot decide")
    return what


def _direction(v: np.ndarray) -> tuple[str, str, str]:
    """(units, "translation" | "rotation", coordinate) of an eigenvector of H over (x, y, ζ):
    its dominant coordinate."""
    k = int(np.argmax(np.abs(v)))
    return ("N/m", "translation", POSE_LABELS[k]) if k < 2 else ("N·m/rad", "rotation", POSE_LABELS[2])


def fmt(x: float) -> str:
    """Three significant figures, exponent without padding: -1.41e3, 0.92, 3.1e-6."""
    if not np.isfinite(x):
        return str(x)
    text = f"{x:.3g}"
    if "e" in text:
        mant, exp = text.split("e")
        text = f"{mant}e{int(exp)}"
    return text
