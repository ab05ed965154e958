"""Helpers of the result-file tests: a representative tree and a structural comparison.

A plain module, not a conftest.py: ``tests/conftest.py`` is imported by name elsewhere, and a
second conftest module would shadow it. ``Group.__eq__`` (a dataclass ``==``) cannot compare
numpy arrays of more than one element, so round trips are checked with :func:`assert_same_tree`.
"""

from __future__ import annotations

import math

import numpy as np

from graspcli import FORMAT_VERSION
from graspcli.results import POSE_UNITS, WRENCH_UNITS, Group, stiffness_units


def _same_float(a: float, b: float) -> bool:
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return a == b and math.copysign(1.0, a) == math.copysign(1.0, b)


def _same_scalar(a, b) -> bool:
    if type(a) is not type(b):  # True == 1, so the type has to be checked on its own
        return False
    if isinstance(a, float):
        return _same_float(a, b)
    if isinstance(a, complex):
        return _same_float(a.real, b.real) and _same_float(a.imag, b.imag)
    return a == b


def _same_data(a: np.ndarray, b: np.ndarray) -> bool:
    if a.shape != b.shape:
        return False
    if a.dtype.kind == "U" or b.dtype.kind == "U":
        # str arrays may come back with another itemsize ('<U3' vs '<U10'); the values count.
        return a.dtype.kind == b.dtype.kind and bool(np.all(a == b))
    if a.dtype != b.dtype:
        return False
    if a.dtype.kind in "fc":
        return all(_same_scalar(complex(x), complex(y)) for x, y in zip(a.ravel(), b.ravel()))
    return bool(np.array_equal(a, b))


def assert_same_tree(a, b, where: str = "/") -> None:
    """Assert two result trees are equal: same order, types, values (NaN = NaN), units, texts."""
    assert type(a) is type(b), f"{where}: {type(a).__name__} != {type(b).__name__}"
    assert a.description == b.description, f"{where}: description {a.description!r} != {b.description!r}"
    prefix = where.rstrip("/")
    if isinstance(a, Group):
        assert list(a.attrs) == list(b.attrs), f"{where}: attrs {list(a.attrs)} != {list(b.attrs)}"
        for key in a.attrs:
            assert _same_scalar(a.attrs[key], b.attrs[key]), (
                f"{prefix}/{key}: {a.attrs[key]!r} ({type(a.attrs[key]).__name__}) != "
                f"{b.attrs[key]!r} ({type(b.attrs[key]).__name__})")
        assert list(a.children) == list(b.children), f"{where}: children {list(a.children)} != {list(b.children)}"
        for name in a.children:
            assert_same_tree(a.children[name], b.children[name], f"{prefix}/{name}")
        return
    assert _same_data(a.data, b.data), f"{where}: data {a.data!r} != {b.data!r}"
    assert isinstance(a.units, str) == isinstance(b.units, str), f"{where}: units {a.units!r} vs {b.units!r}"
    if isinstance(a.units, str):
        assert a.units == b.units, f"{where}: units {a.units!r} != {b.units!r}"
    else:
        assert a.units.shape == b.units.shape and np.all(a.units == b.units), f"{where}: units {a.units!r} != {b.units!r}"


def make_sample_tree() -> Group:
    """A tree shaped like a real run: root attrs, spec text, analyzers, nested finger groups."""
    root = Group(attrs={"graspcli_version": "0.1.0", "format_version": FORMAT_VERSION, "name": "two fingers",
                        "spec_sha256": "3f2a9c1b4d5e6f708192a3b4c5d6e7f8091a2b3c4d5e6f708192a3b4c5d6e7f8"},
                 description="a two-finger test grasp")
    root.add("spec", np.array("name: two fingers\nplanar: {}\n"), "", "the spec text as read")

    sliding = root.group("sliding", "frictionless sliding contact", verdict="stable", stable=True,
                         n_fingers=2, eigen_tolerance=1.5e-9, condition_number=float("inf"),
                         lowest=float("-inf"))
    k = np.array([[1550.0, 2.0, 3e-3], [2.0, 1.0e5, 4.0], [3e-3, 4.0, 0.0123]])
    sliding.add("stiffness", k, stiffness_units(), "H on (x, y, ζ)")
    sliding.add("eigenvalues", np.linalg.eigvalsh(k)[::-1], "mixed: N/m, N/rad, N·m/rad", "descending")
    sliding.add("displacement", [1e-3, -2e-3, 0.05], POSE_UNITS, "test displacement")
    sliding.add("wrench", np.array([[1.0, 2.0, 3.0]]).T, WRENCH_UNITS.reshape(3, 1))
    sliding.add("labels", np.array(["x", "y", "ζ"]), description="coordinate names")
    sliding.add("energy", 4.25e-3, "J")
    sliding.add("method", np.array("analytic"))
    sliding.add("large", np.linspace(-1.0, 1.0, 1600).reshape(40, 40), "N/m", "a big array")
    sliding.add("precise", [0.1 + 0.2, 1 / 3, 5e-324, 1.7976931348623157e308, -0.0, math.pi])

    rolling = root.group("rolling", "pure rolling contact", verdict="asymptotically stable",
                         damped=False, margin=float("nan"))
    rolling.add("poles", np.array([-1 + 2j, -1 - 2j, complex(float("nan"), float("-inf"))]), "1/s")
    rolling.add("active", np.array([True, False, True]))
    rolling.add("counts", np.array([[1, 2], [3, 4]], dtype=np.int32))
    rolling.add("none", np.zeros((0, 3)), np.zeros((0, 3), dtype=str))
    rolling.add("rate", np.float32(0.1), "1/s")
    rolling.add("gains", np.array([0.1, 0.7], dtype=np.float32), "1")

    fingers = rolling.group("fingers", "per finger")
    for name, verdict in (("index", "stable"), ("thumb", "unstable")):
        finger = fingers.group(name, f"finger {name!r}", n_joints=3, sliding=name == "thumb")
        conditions = finger.group("conditions", "stability conditions", verdict=verdict)
        conditions.add("U_aa", [[2.0, 0.0], [0.0, -0.25 if name == "thumb" else 0.25]], "N/m")

    root.group("provenance", "run metadata", python="3.11.7", host="lab-7")
    return root

