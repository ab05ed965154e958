"""The verdict record: what every analyzer concludes, in one shape.

Every analyzer's result group carries the same six attributes, written by :meth:`Verdict.write`
and read back by :func:`read` wherever a verdict is shown or counted (report, sweeps, batch
summaries, plots), so no consumer guesses where the answer is:

- ``verdict``: a word or phrase starting with "stable", "unstable", or an undecided word
  ("not guaranteed", "marginal", "borderline"); modal adds "asymptotically stable";
- ``stable``: bool, true exactly where the analyzer's every stated condition holds;
- ``margin``: float, > 0 exactly where ``stable`` (the analyzer says what it measures);
- ``margin_name``, ``margin_units``: what the margin is and its units;
- ``reason``: the verdict in words, naming the deciding condition and its value.

>>> from graspcli.results import Group
>>> g = Group()
>>> Verdict("unstable", False, -2.0, "smallest eigenvalue of H", "N/m", "unstable: stiffness -2 N/m along y").write(g)
>>> read(g).reason
'unstable: stiffness -2 N/m along y'
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

FIELDS = ("verdict", "stable", "margin", "margin_name", "margin_units", "reason")


@dataclass(frozen=True)
class Verdict:
    """One analyzer's conclusion about one grasp."""

    verdict: str
    stable: bool
    margin: float
    margin_name: str
    margin_units: str
    reason: str

    def write(self, group) -> None:
        """Set the record's attributes on a result group."""
        group.attrs.update({k: (float(v) if k == "margin" else v) for k, v in asdict(self).items()})


def signed_margin(value, stable):
    """The margin an analyzer reports: its figure where stable, else that figure clipped to ≤ 0, so
    that a point inside the zero band (undecided) never shows a positive margin. Batched.

    >>> signed_margin([3.0, 1e-14, -2.0], [True, False, False]).tolist()
    [3.0, 0.0, -2.0]
    """
    value = np.asarray(value, float)
    return np.where(np.asarray(stable, bool), value, np.minimum(value, 0.0))


def read(group) -> Verdict:
    """The record of a result group (an in-memory :class:`graspcli.results.Group` or a group read
    back from a file); a missing field reads as empty / NaN, never as a guess."""
    attrs = group.attrs
    margin = attrs.get("margin", math.nan)
    return Verdict(
        verdict=str(attrs.get("verdict", "")),
        stable=bool(attrs.get("stable", False)),
        margin=float(margin) if isinstance(margin, (int, float)) and not isinstance(margin, bool) else math.nan,
        margin_name=str(attrs.get("margin_name", "")),
        margin_units=str(attrs.get("margin_units", "")),
        reason=str(attrs.get("reason", "")),
    )
