"""What an analyzer gives at each of P points of a sweep: verdicts, margins, eigenvalues.

Below the analyzers (their vectorized sweep hooks return it) and above nothing but numpy, so
that :mod:`graspcli.sweep` and the analyzers can both use it without importing each other.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class SweepFigures:
    """What one analyzer gives at each of P points."""

    verdict: np.ndarray  # (P,) str
    stable: np.ndarray  # (P,) bool
    margin: np.ndarray  # (P,) float: the key figure, > 0 where stable (e.g. the smallest eigenvalue)
    eigenvalues: np.ndarray | None = None  # (P, k)
    margin_name: str = "smallest eigenvalue"
    margin_units: str = ""
    eigen_units: str = ""
    messages: np.ndarray | None = None  # (P,) str: why a point is invalid or failed ("" elsewhere)
    deciding: np.ndarray | None = None  # (P,) str: the condition that decides the verdict, where the analyzer names one
