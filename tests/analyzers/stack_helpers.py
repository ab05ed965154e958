"""Shared by the stacked-analyzer tests: each spec's outcome of ``analyze`` (its tree or the
exception it raises), and exact equality of result trees and of errors."""

from __future__ import annotations

import numpy as np

from graspcli.results import Group


def outcome(analyze, spec, options: dict):
    """What ``analyze(spec, options)`` returns, or the exception it raises."""
    try:
        return analyze(spec, options)
    except Exception as exc:
        return exc


def _same_values(a, b) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    if a.shape != b.shape or a.dtype != b.dtype:
        return False
    return bool(np.array_equal(a, b, equal_nan=a.dtype.kind in "fc"))


def tree_differences(a: Group, b: Group) -> list[str]:
    """Every path where two trees differ: structure, attrs (value and type), array data (to the
    bit), units, labels, dims and descriptions. Empty when they are the same."""
    out = []
    nodes_a, nodes_b = dict(a.walk()), dict(b.walk())
    if list(nodes_a) != list(nodes_b):
        out.append(f"paths: {sorted(set(nodes_a) ^ set(nodes_b))}")
    for path in nodes_a.keys() & nodes_b.keys():
        x, y = nodes_a[path], nodes_b[path]
        if isinstance(x, Group) != isinstance(y, Group):
            out.append(f"{path}: group against array")
        elif isinstance(x, Group):
            if x.description != y.description:
                out.append(f"{path}: description")
            if list(x.attrs) != list(y.attrs):
                out.append(f"{path}: attrs {sorted(set(x.attrs) ^ set(y.attrs))}")
            for key in x.attrs.keys() & y.attrs.keys():
                u, v = x.attrs[key], y.attrs[key]
                if type(u) is not type(v) or not _same_values(u, v):
                    out.append(f"{path}@{key}: {u!r} against {v!r}")
        else:
            if not _same_values(x.data, y.data):
                out.append(f"{path}: data")
            for attr in ("units", "description", "labels", "dims"):
                if repr(getattr(x, attr)) != repr(getattr(y, attr)):
                    out.append(f"{path}: {attr}")
    return out


def assert_same_outcomes(got: list, expected: list) -> None:
    """Spec for spec: the same tree to the bit, or an exception of the same type, message and
    field path."""
    assert len(got) == len(expected)
    for i, (g, e) in enumerate(zip(got, expected)):
        if isinstance(e, Exception) or isinstance(g, Exception):
            assert type(g) is type(e), f"spec {i}: {g!r} against {e!r}"
            assert str(g) == str(e) and getattr(g, "path", None) == getattr(e, "path", None), f"spec {i}"
        else:
            assert tree_differences(g, e) == [], f"spec {i}"
