"""Field paths as written in error messages and sweeps: ``planar.fingers[1].joints[2].stiffness``.

>>> parse_path("fingers[*].contact.kappa_object")
['fingers', '*', 'contact', 'kappa_object']
"""

from __future__ import annotations

import re

from graspcli.errors import SpecError

_TOKEN = re.compile(r"([^.\[\]]+)|\[(\d+|\*)\]")


def parse_path(path: str) -> list:
    """``a.b[2].c[*]`` → ``['a', 'b', 2, 'c', '*']``."""
    parts: list = []
    pos = 0
    text = path.strip()
    while pos < len(text):
        if text[pos] == ".":
            pos += 1
            continue
        m = _TOKEN.match(text, pos)
        if m is None:
            raise SpecError(f"cannot read field path {path!r} (expected e.g. fingers[0].contact.kappa_object)")
        name, index = m.groups()
        parts.append(name if name is not None else ("*" if index == "*" else int(index)))
        pos = m.end()
    if not parts:
        raise SpecError("empty field path")
    return parts
