"""Batch result files: the result trees of many specs in one HDF5 file, stacked by structure.

A batch writes one file (``results.h5``) instead of one file per spec: writing an HDF5 object
costs far more than its bytes, so a spec's ~100 datasets and attributes are stored once per
*structure* — the specs whose result trees have the same groups, arrays (shape, dtype, units,
labels, descriptions) and attribute names — with the specs along a leading axis.

Layout (format version :data:`graspcli.FORMAT_VERSION`, root attr ``kind = "batch"``)::

    /specs                      the index, one entry per spec along the dimension ``result``
        result       (N,) str   the spec's result name: its relative path without suffix
        output       (N,) str   the per-spec result file it stands for ("sub/a.h5")
        spec_sha256  (N,) str   sha256 of the spec text
        status       (N,) str   ok, invalid, numerical, error or not run
        message      (N,) str   why a spec failed ("" when ok)
        structure    (N,) int   the /structures/<k> group holding its results (-1: none)
        row          (N,) int   its position along that group's ``spec`` axis (-1: none)
    /structures/<k>             attrs: ``template`` (JSON of the tree's skeleton), ``specs``
        result       (n,) str   dimension scale: the result names of the n specs
        <the result tree>       groups as in a per-spec file; every array stacked to (n, ...)
                                with its units, description and labels stored once; an
                                attribute equal for all n specs stays an attribute, one that
                                varies is the dataset ``@NAME`` (n,) beside the group's children

Every axis of a stacked dataset is a dimension scale — ``result``, else one shared by every axis
of that structure with the same entries: named by its labels (``x,y,ζ``, ``λ1,λ2,λ3``) or its
length (``n6``) — so
``xarray.open_dataset(path, group="structures/0/sliding/grasp", engine="h5netcdf")`` opens a
group with no options, and ``group="specs"`` gives the index (``.to_dataframe()`` for pandas).

:class:`Stack` is the in-memory form of one structure: building it from trees, joining,
selecting rows and rebuilding one spec's tree are array operations on it.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable, Sequence, Union

import h5py
import numpy as np

from graspcli import FORMAT_VERSION
from graspcli.errors import ResultFileError
from graspcli.io.hdf5 import STR, attr_value, memory_image, write_attrs
from graspcli.results import Array, Group

__all__ = ["BATCH_FILE", "Entry", "Stack", "stacks_of", "write_batch", "batch_image", "BatchFile",
           "is_batch_file", "INDEX_COLUMNS"]

#: The batch result file's name inside a batch folder.
BATCH_FILE = "results.h5"
#: Datasets of /specs, in order.
INDEX_COLUMNS = ("result", "output", "spec_sha256", "status", "message", "structure", "row")

_COMPRESS_ABOVE = 4096  # stacked arrays larger than this are gzip-compressed (level 1: speed first)


@dataclass
class Entry:
    """One spec of the index."""

    result: str
    output: str
    spec_sha256: str = ""
    status: str = "ok"
    message: str = ""
    structure: int = -1
    row: int = -1


# --- templates: the skeleton of a result tree -------------------------------------------


def _attr_type(value) -> str:
    if isinstance(value, (bool, np.bool_)):
        return "bool"
    if isinstance(value, (int, np.integer)):
        return "int"
    if isinstance(value, (float, np.floating)):
        return "float"
    if isinstance(value, (complex, np.complexfloating)):
        return "complex"
    if isinstance(value, str):
        return "str"
    raise TypeError(f"attr of type {type(value).__name__} cannot be stored")


def template_of(tree: Group) -> dict:
    """The skeleton of a tree: what must be equal for two trees to stack (JSON-able)."""
    children = []
    for name, child in tree.children.items():
        if isinstance(child, Group):
            children.append([name, template_of(child)])
        else:
            data = child.data
            children.append([name, {
                "dtype": "str" if data.dtype.kind == "U" else data.dtype.str,
                "shape": list(data.shape),
                "units": child.units if isinstance(child.units, str) else child.units.tolist(),
                "description": child.description,
                "labels": None if child.labels is None else [None if a is None else list(a) for a in child.labels],
                "dims": None if child.dims is None else list(child.dims),
            }])
    return {"attrs": [[k, _attr_type(v)] for k, v in tree.attrs.items()], "description": tree.description,
            "children": children}


def _is_array_template(node: dict) -> bool:
    return "dtype" in node


def _walk_template(template: dict, prefix: str = ""):
    """(path, template) of every group and array, depth first in the tree's order."""
    yield prefix, template
    for name, child in template["children"]:
        path = f"{prefix}/{name}"
        if _is_array_template(child):
            yield path, child
        else:
            yield from _walk_template(child, path)


# --- the in-memory stack ---------------------------------------------------------------


@dataclass
class Stack:
    """The result trees of n specs of one structure, each array and attribute stacked.

    ``arrays[path]`` has shape (n, ...); ``attrs[(group path, key)]`` has shape (n,).
    """

    template: dict
    names: np.ndarray  # (n,) str: result names
    arrays: dict = field(default_factory=dict)
    attrs: dict = field(default_factory=dict)

    @property
    def key(self) -> str:
        return _template_key(self.template)

    def __len__(self) -> int:
        return len(self.names)

    def take(self, rows: Sequence[int]) -> "Stack":
        rows = np.asarray(rows, dtype=int)
        return Stack(self.template, self.names[rows], {p: a[rows] for p, a in self.arrays.items()},
                     {k: a[rows] for k, a in self.attrs.items()})

    @classmethod
    def join(cls, stacks: Sequence["Stack"]) -> "Stack":
        first = stacks[0]
        if len(stacks) == 1:
            return first
        return cls(first.template, np.concatenate([s.names for s in stacks]),
                   {p: np.concatenate([s.arrays[p] for s in stacks]) for p in first.arrays},
                   {k: np.concatenate([s.attrs[k] for s in stacks]) for k in first.attrs})

    def tree(self, row: int) -> Group:
        """The result tree of the spec at ``row``, as a per-spec result file holds it."""
        return self._group(self.template, "", row)

    def _group(self, template: dict, path: str, row: int) -> Group:
        group = Group(attrs={key: _scalar(self.attrs[(path, key)][row]) for key, _ in template["attrs"]},
                      description=template["description"])
        for name, child in template["children"]:
            sub = f"{path}/{name}"
            if _is_array_template(child):
                units = child["units"] if isinstance(child["units"], str) else np.array(child["units"], dtype=str)
                labels = None if child["labels"] is None else tuple(
                    None if a is None else tuple(a) for a in child["labels"])
                dims = None if child["dims"] is None else tuple(child["dims"])
                group.children[name] = Array(self.arrays[sub][row], units, child["description"], labels, dims)
            else:
                group.children[name] = self._group(child, sub, row)
        return group


_ATTR_DTYPES = {"bool": bool, "int": np.int64, "float": float, "complex": complex, "str": object}


def _scalar(value):
    return value.item() if isinstance(value, np.generic) else value


def _template_key(template: dict) -> str:
    return hashlib.sha1(json.dumps(template, ensure_ascii=False).encode("utf-8")).hexdigest()


def stacks_of(named_trees: Iterable[tuple[str, Group]]) -> list[Stack]:
    """Group trees by structure and stack each group, in order of first appearance.

    Each tree is walked once: its skeleton as a hashable signature, its arrays and attribute
    values in walk order; the JSON template is made once per structure.
    """
    groups: dict[tuple, tuple[Group, list[str], list[list], list[list]]] = {}
    for name, tree in named_trees:
        signature, arrays, attrs = [], [], []
        _flatten(tree, signature, arrays, attrs)
        first, names, all_arrays, all_attrs = groups.setdefault(tuple(signature), (tree, [], [], []))
        names.append(name)
        all_arrays.append(arrays)
        all_attrs.append(attrs)
    stacks = []
    for first, names, all_arrays, all_attrs in groups.values():
        template = template_of(first)
        stack = Stack(template, np.array(names, dtype=str))
        array_paths, attr_keys = [], []
        for path, node in _walk_template(template):
            if _is_array_template(node):
                array_paths.append(path)
            else:
                attr_keys += [((path, key), kind) for key, kind in node["attrs"]]
        for k, path in enumerate(array_paths):
            stack.arrays[path] = np.stack([arrays[k] for arrays in all_arrays])
        for k, (key, kind) in enumerate(attr_keys):
            stack.attrs[key] = np.array([attrs[k] for attrs in all_attrs], dtype=_ATTR_DTYPES[kind])
        stacks.append(stack)
    return stacks


def _flatten(tree: Group, signature: list, arrays: list, attrs: list) -> None:
    """Append the tree's skeleton to ``signature``, and its data in the order of
    :func:`_walk_template`: a group's attrs before its children's, arrays after all groups'."""
    groups, leaves = [], []
    _collect(tree, "", groups, leaves)
    for path, group in groups:
        signature.append((path, group.description, tuple(group.children),
                          tuple((k, _attr_type(v)) for k, v in group.attrs.items())))
        attrs.extend(group.attrs.values())
    for path, array in leaves:
        data = array.data
        units = array.units if isinstance(array.units, str) else tuple(array.units.ravel().tolist())
        signature.append((path, "str" if data.dtype.kind == "U" else data.dtype.str, data.shape, units,
                          array.description, array.labels, array.dims))
        arrays.append(data)


def _collect(group: Group, path: str, groups: list, leaves: list) -> None:
    groups.append((path, group))
    for name, child in group.children.items():
        if isinstance(child, Group):
            _collect(child, f"{path}/{name}", groups, leaves)
        else:
            leaves.append((f"{path}/{name}", child))


def merge_stacks(stacks: Iterable[Stack]) -> list[Stack]:
    """Join stacks of the same structure (in order of first appearance)."""
    groups: dict[str, list[Stack]] = {}
    for s in stacks:
        if len(s):
            groups.setdefault(s.key, []).append(s)
    return [Stack.join(g) for g in groups.values()]


# --- writing ---------------------------------------------------------------------------


def batch_image(entries: Sequence[Entry], stacks: Sequence[Stack], attrs: dict) -> bytes:
    """The bytes of a batch file (built in memory: a full disk is a plain OSError on write).

    ``entries`` whose spec is in a stack get its structure and row; root ``attrs`` are written
    as given (``format_version`` and ``kind`` added).
    """
    where = {}
    for k, s in enumerate(stacks):
        for row, name in enumerate(s.names):
            where[str(name)] = (k, row)

    def fill(f: h5py.File) -> None:
        write_attrs(f, {**attrs, "format_version": FORMAT_VERSION, "kind": "batch"})
        _write_index(f.create_group("specs", track_order=True), entries, where)
        structures = f.create_group("structures", track_order=True)
        structures.attrs.create("description", "result trees stacked by structure (specs alike in "
                                "groups, arrays and attributes); /specs says which spec is where", dtype=STR)
        for k, s in enumerate(stacks):
            _write_stack(structures.create_group(str(k), track_order=True), s)

    return memory_image(fill)


def write_batch(path: Union[str, Path], entries: Sequence[Entry], stacks: Sequence[Stack], attrs: dict) -> None:
    """Write a batch file atomically (the old file stays whole until the new one is)."""
    from graspcli.io.atomic import replacing

    image = batch_image(entries, stacks, attrs)
    with replacing(path) as tmp:
        tmp.write_bytes(image)


def _write_index(g: h5py.Group, entries: Sequence[Entry], where: dict) -> None:
    g.attrs.create("description", "one entry per spec of the batch, in discovery order", dtype=STR)
    for e in entries:
        e.structure, e.row = where.get(e.result, (-1, -1)) if e.status == "ok" else (-1, -1)
    columns = {
        "result": ("result name: the spec's relative path without its suffix", str),
        "output": ("the per-spec result file this entry stands for (graspcli batch --per-spec)", str),
        "spec_sha256": ("sha256 of the spec text", str),
        "status": ("ok, invalid, numerical, error or not run", str),
        "message": ("why the spec failed (empty when ok)", str),
        "structure": ("the /structures/<k> group holding the spec's results (-1: none)", np.int64),
        "row": ("position along that group's spec axis (-1: none)", np.int64),
    }
    for name, (description, kind) in columns.items():
        values = [getattr(e, name) for e in entries]
        if kind is str:
            ds = g.create_dataset(name, data=np.array(values, dtype=object).reshape(len(values)), dtype=STR)
        else:
            ds = g.create_dataset(name, data=np.array(values, dtype=kind).reshape(len(values)))
        ds.attrs.create("units", "", dtype=STR)
        ds.attrs.create("description", description, dtype=STR)
    g["result"].make_scale("result")
    for name in columns:
        if name != "result":
            g[name].dims[0].attach_scale(g["result"])


def _write_stack(g: h5py.Group, stack: Stack) -> None:
    g.attrs.create("template", json.dumps(stack.template, ensure_ascii=False), dtype=STR)
    g.attrs.create("specs", len(stack))
    spec = g.create_dataset("result", data=stack.names.astype(object), dtype=STR)
    spec.make_scale("result")
    groups = {"": g}
    for path, node in _walk_template(stack.template):
        if not _is_array_template(node):
            h5 = groups[path] if path == "" else groups[path.rsplit("/", 1)[0]].create_group(
                path.rsplit("/", 1)[1], track_order=True)
            groups[path] = h5
            _write_group_attrs(h5, node, path, stack, spec)
    scales: dict[str, h5py.Dataset] = {"result": spec}
    for path, node in _walk_template(stack.template):
        if _is_array_template(node):
            parent, name = path.rsplit("/", 1)
            _write_stacked_array(groups[parent], name, node, stack.arrays[path], g, scales)


def _write_group_attrs(h5: h5py.Group, node: dict, path: str, stack: Stack, spec: h5py.Dataset) -> None:
    if node["description"]:
        h5.attrs.create("description", node["description"], dtype=STR)
    for key, kind in node["attrs"]:
        values = stack.attrs[(path, key)]
        first = values[0]
        if all(_same(v, first) for v in values[1:]):
            write_attrs(h5, {key: _scalar(first)})
        else:
            data = values.astype(object) if kind == "str" else values
            ds = h5.create_dataset(f"@{key}", data=data, dtype=STR if kind == "str" else None)
            ds.dims[0].attach_scale(spec)


def _same(a, b) -> bool:
    return type(a) is type(b) and (a == b or (a != a and b != b))


def _axis_scale(root: h5py.Group, scales: dict, labels, length: int, taken: set) -> h5py.Dataset:
    """The structure's dimension scale for an axis with these labels (or this length); ``taken``:
    the scales of the array's earlier axes (a square matrix gets two: xarray needs distinct dims)."""
    name = ",".join(labels) if labels is not None else f"n{length}"
    if name not in scales and (name in root or "/" in name or name in ("", ".")):
        name = f"labels_{hashlib.sha1(name.encode()).hexdigest()[:8]}"
    base, copy = name, 1
    while name in taken:
        copy += 1
        name = f"{base}_{copy}"
    taken.add(name)
    if name not in scales:
        values = np.array(labels, dtype=object) if labels is not None else np.arange(length)
        scale = root.create_dataset(name, data=values, dtype=STR if labels is not None else None)
        scale.make_scale(name)
        scales[name] = scale
    return scales[name]


def _write_stacked_array(parent: h5py.Group, name: str, node: dict, data: np.ndarray, root: h5py.Group,
                         scales: dict) -> None:
    options = {}
    if data.size > _COMPRESS_ABOVE:
        options = {"compression": "gzip", "compression_opts": 1, "shuffle": data.dtype.kind != "U"}
    if data.dtype.kind == "U":
        ds = parent.create_dataset(name, data=data.astype(object), dtype=STR, **options)
    else:
        ds = parent.create_dataset(name, data=data, **options)
    units = node["units"]
    ds.attrs.create("units", units if isinstance(units, str) else np.array(units, dtype=object), dtype=STR)
    if node["description"]:
        ds.attrs.create("description", node["description"], dtype=STR)
    for axis, names in enumerate(node["labels"] or ()):
        if names is not None:
            ds.attrs.create(f"labels_{axis}", np.array(names, dtype=object), dtype=STR)
    ds.dims[0].attach_scale(scales["result"])
    taken: set = set()
    for axis in range(1, data.ndim):
        # every axis named, so netCDF readers need no phony dimensions
        labels = (node["labels"] or [None] * (data.ndim - 1))[axis - 1]
        ds.dims[axis].attach_scale(_axis_scale(root, scales, labels, data.shape[axis], taken))


# --- reading ---------------------------------------------------------------------------


def is_batch_file(path: Union[str, Path]) -> bool:
    """Whether ``path`` is an HDF5 file written by :func:`write_batch`."""
    try:
        if not h5py.is_hdf5(path):
            return False
        with h5py.File(path, "r") as f:
            kind = f.attrs.get("kind")
            return (kind.decode() if isinstance(kind, bytes) else kind) == "batch"
    except OSError:
        return False


class BatchFile:
    """A batch file read whole: the index, the root attrs and every structure's stack.

    Raises ResultFileError for a file that is missing, not a batch file, of another format
    version, or damaged.
    """

    def __init__(self, path: Union[str, Path]):
        self.path = Path(path)
        try:
            with h5py.File(self.path, "r") as f:
                self.attrs = {k: attr_value(v) for k, v in f.attrs.items()}
                if self.attrs.get("kind") != "batch":
                    raise ResultFileError(f"{self.path}: not a graspcli batch file (no kind = batch attribute)")
                if self.attrs.get("format_version") != FORMAT_VERSION:
                    raise ResultFileError(f"{self.path}: written by format version "
                                          f"{self.attrs.get('format_version')!r}, this graspcli reads {FORMAT_VERSION!r}")
                self.entries = _read_index(f["specs"])
                self.stacks = [_read_stack(f["structures"][str(k)]) for k in range(len(f["structures"]))]
        except ResultFileError:
            raise
        except FileNotFoundError:
            raise ResultFileError(f"{self.path}: no such file") from None
        except (OSError, KeyError, ValueError, TypeError) as exc:
            raise ResultFileError(f"{self.path}: damaged or unreadable batch file: "
                                  f"{' '.join(str(exc).split()) or type(exc).__name__}") from None
        self.by_name = {e.result: e for e in self.entries}
        self.by_output = {e.output: e for e in self.entries}

    def tree(self, entry: Entry) -> Group:
        """The result tree of one spec (status ok), as its per-spec file would hold it."""
        if entry.structure < 0:
            raise ResultFileError(f"{self.path}: {entry.result} has no result (status {entry.status}"
                                  f"{': ' + entry.message if entry.message else ''})")
        return self.stacks[entry.structure].tree(entry.row)

    def find(self, name: str) -> Entry:
        """The entry of a spec by result name, output file or spec file name."""
        for key in (name, name.removesuffix(".h5"), Path(name).with_suffix("").as_posix()):
            if key in self.by_name:
                return self.by_name[key]
        if name in self.by_output:
            return self.by_output[name]
        close = sorted(self.by_name)[:5]
        raise ResultFileError(f"{self.path}: no spec named {name!r} in this batch "
                              f"({len(self.entries)} specs, e.g. {', '.join(close)})")


def _read_index(g: h5py.Group) -> list[Entry]:
    cols = {}
    for name in INDEX_COLUMNS:
        ds = g[name]
        cols[name] = ds.asstr()[()].tolist() if h5py.check_string_dtype(ds.dtype) else ds[()].tolist()
    return [Entry(*(cols[c][i] for c in INDEX_COLUMNS)) for i in range(len(cols["result"]))]


def _read_stack(g: h5py.Group) -> Stack:
    template = json.loads(attr_value(g.attrs["template"]))
    names = np.array(g["result"].asstr()[()], dtype=str)
    stack = Stack(template, names)
    n = len(names)
    for path, node in _walk_template(template):
        h5 = g[path.lstrip("/")] if path else g
        if _is_array_template(node):
            data = h5.asstr()[()] if h5py.check_string_dtype(h5.dtype) else h5[()]
            stack.arrays[path] = np.asarray(data, dtype=str) if node["dtype"] == "str" else np.asarray(data)
        else:
            for key, kind in node["attrs"]:
                if key in h5.attrs:
                    value = attr_value(h5.attrs[key])
                    stack.attrs[(path, key)] = np.array([value] * n, dtype=_ATTR_DTYPES[kind])
                else:
                    ds = h5[f"@{key}"]
                    values = ds.asstr()[()] if kind == "str" else ds[()]
                    stack.attrs[(path, key)] = np.array(list(values), dtype=_ATTR_DTYPES[kind])
    return stack


