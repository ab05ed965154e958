"""The result tree every analyzer returns: groups of named arrays with units, and attributes.

One type for every analyzer, so HDF5, JSON, the terminal report and ``diff`` share one walker.
A :class:`Group` holds attributes (str, int, float, bool) and children (groups or
:class:`Array`); an :class:`Array` holds data plus its ``units``: one string for the whole
array, or an array of strings of the same shape when the entries mix units (a stiffness
matrix on (x, y, ζ) has N/m, N/rad and N·m/rad entries).

>>> g = Group(attrs={"verdict": "stable"})
>>> _ = g.add("eigenvalues", [3.0, 1.0], units="mixed")
>>> g["eigenvalues"].data.tolist(), g.attrs["verdict"]
([3.0, 1.0], 'stable')
"""

from __future__ import annotations

import functools

from dataclasses import dataclass, field
from typing import Iterator, Union

import numpy as np

Scalar = Union[str, int, float, bool]


@dataclass
class Array:
    """A named numeric array with units (SI) and an optional one-line description."""

    data: np.ndarray
    units: Union[str, np.ndarray] = ""
    description: str = ""
    #: optional names of the entries along each axis, e.g. (("x", "y", "ζ"), ("x", "y", "ζ"));
    #: None, or one entry per axis that is None or a tuple of that axis's length
    labels: tuple | None = None
    #: optional coordinates of each axis: per axis None or the name of a 1-D sibling array (in
    #: the same group) of that axis's length; HDF5 stores them as dimension scales, so xarray
    #: and netCDF tools see named dimensions with coordinates
    dims: tuple | None = None

    def __post_init__(self) -> None:
        self.data = np.asarray(self.data)
        if self.dims is not None:
            dims = tuple(None if d is None else str(d) for d in self.dims)
            if len(dims) != self.data.ndim:
                raise ValueError(f"dims {dims} do not fit data of {self.data.ndim} dimension(s)")
            self.dims = dims if any(d is not None for d in dims) else None
        if self.labels is not None:
            try:
                labels = _labels(self.labels, self.data.shape)
            except TypeError:  # unhashable (e.g. arrays of names): normalised without the cache
                labels = _labels.__wrapped__(self.labels, self.data.shape)
            self.labels = labels
        if not isinstance(self.units, str):
            self.units = np.asarray(self.units, dtype=str)
            if self.units.shape != self.data.shape:
                raise ValueError(f"units shape {self.units.shape} != data shape {self.data.shape}")


@functools.lru_cache(maxsize=1024)
def _labels(labels: tuple, shape: tuple) -> tuple | None:
    """Axis labels as tuples of str that fit ``shape`` (None if no axis has any); a result tree
    repeats the same few label sets thousands of times in a batch, so each is checked once."""
    out = tuple(None if a is None else tuple(str(x) for x in a) for a in labels)
    if len(out) != len(shape) or any(a is not None and len(a) != n for a, n in zip(out, shape)):
        raise ValueError(f"labels {out} do not fit data of shape {shape}")
    return out if any(a is not None for a in out) else None


@dataclass
class Group:
    """A node of the result tree."""

    attrs: dict[str, Scalar] = field(default_factory=dict)
    children: dict[str, Union["Group", Array]] = field(default_factory=dict)
    description: str = ""

    def add(self, name: str, data, units: Union[str, np.ndarray] = "", description: str = "",
            labels: tuple | None = None, dims: tuple | None = None) -> Array:
        """Add (or replace) an array child and return it."""
        arr = Array(data, units, description, labels, dims)
        self.children[name] = arr
        return arr

    def group(self, name: str, description: str = "", **attrs: Scalar) -> "Group":
        """The child group ``name``, created when missing; ``attrs`` are merged in."""
        node = self.children.get(name)
        if node is None:
            node = Group(description=description)
            self.children[name] = node
        if not isinstance(node, Group):
            raise TypeError(f"{name} is an array, not a group")
        node.attrs.update(attrs)
        return node

    def __getitem__(self, path: str) -> Union["Group", Array]:
        node: Union[Group, Array] = self
        for part in path.strip("/").split("/"):
            if not isinstance(node, Group):
                raise KeyError(path)
            node = node.children[part]
        return node

    def __contains__(self, path: str) -> bool:
        try:
            self[path]
        except KeyError:
            return False
        return True

    def walk(self, prefix: str = "") -> Iterator[tuple[str, Union["Group", Array]]]:
        """Yield ``(path, node)`` depth-first, children in insertion order, self first."""
        yield prefix or "/", self
        for name, child in self.children.items():
            path = f"{prefix}/{name}"
            if isinstance(child, Group):
                yield from child.walk(path)
            else:
                yield path, child


#: Names of the planar object displacement coordinates, for labelling rows and columns.
POSE_LABELS = ("x", "y", "ζ")

def units_text(units: Union[str, np.ndarray], limit: int = 1) -> str:
    """An array's units as one label: the string itself, the common unit of a per-entry array,
    up to ``limit`` distinct ones joined, else "mixed".

    >>> units_text(np.array(["N/m", "N/m"])), units_text(np.array(["N/m", "N/rad"]))
    ('N/m', 'mixed')
    """
    if isinstance(units, str):
        return units
    distinct = list(dict.fromkeys(str(u) for u in np.asarray(units).ravel()))
    if len(distinct) <= limit:
        return ", ".join(distinct)
    return (", ".join(distinct[:limit]) + ", …") if limit > 1 else "mixed"


# Units of the planar object displacement ε = (x, y, ζ) and of what is built on it.
POSE_UNITS = np.array(["m", "m", "rad"])
WRENCH_UNITS = np.array(["N", "N", "N·m"])


def stiffness_units(row_units=POSE_UNITS, col_units=POSE_UNITS, energy: str = "J") -> np.ndarray:
    """Units of the Hessian of an energy over coordinates with the given units (a read-only
    array: the same few are asked for thousands of times in a batch).

    >>> stiffness_units().tolist()[0], stiffness_units().tolist()[2]
    (['N/m', 'N/m', 'N/rad'], ['N/rad', 'N/rad', 'N·m/rad'])
    """
    return _stiffness_units(tuple(str(u) for u in row_units), tuple(str(u) for u in col_units), energy)


@functools.lru_cache(maxsize=64)
def _stiffness_units(row_units: tuple, col_units: tuple, energy: str) -> np.ndarray:
    def entry(a: str, b: str) -> str:
        if a == "m" and b == "m":
            return "N/m"
        if {a, b} == {"m", "rad"}:
            return "N/rad"
        if a == "rad" and b == "rad":
            return "N·m/rad"
        return f"{energy}/({a}·{b})"

    out = np.array([[entry(a, b) for b in col_units] for a in row_units])
    out.flags.writeable = False
    return out
