"""The analyzer registry: name → function ``analyze(spec, options) -> Group``.

Analyzers compute; they never print or touch files.
"""

from __future__ import annotations

from typing import Callable

from graspcli.analyzers import rolling, sliding
from graspcli.results import Group

ANALYZERS: dict[str, Callable[..., Group]] = {
    sliding.NAME: sliding.analyze,
    rolling.NAME: rolling.analyze,
}
