"""Result trees to and from HDF5 files.

Layout (format version :data:`graspcli.FORMAT_VERSION`):

* a :class:`~graspcli.results.Group` is an HDF5 group (the root group for the tree's root),
  created with ``track_order=True`` so children and attributes keep their insertion order;
  its attrs are HDF5 attributes (str as variable-length UTF-8, bool as numpy bool, int and
  float as-is) and a non-empty ``description`` is the attribute ``description``;
* an :class:`~graspcli.results.Array` is a dataset with the attribute ``units`` (a string,
  or a string array of the data's shape) and ``description`` when non-empty; string data is
  a variable-length UTF-8 dataset, complex data h5py's ``(r, i)`` compound; arrays of more
  than :data:`COMPRESS_ABOVE` elements are gzip-compressed;
* an array's ``dims`` (coordinates per axis: names of 1-D sibling arrays) are HDF5
  dimension scales: each named sibling is made a scale (``NAME`` its name) and attached to
  the axis, so netCDF readers (xarray with ``engine="h5netcdf"``) see named dimensions
  with coordinates; reading takes the attached scales' names back;
* the root carries the attribute ``format_version``; :func:`write_result` adds it when the
  tree lacks it, so a tree read back has it even if the written one did not.

Because a group's description lives in its attribute namespace, a group attr named
``description`` is rejected on write (use ``Group.description``).
"""

from __future__ import annotations

import itertools
import os
from pathlib import Path
from typing import Union

import h5py
import numpy as np

from graspcli import FORMAT_VERSION
from graspcli.errors import ResultFileError
from graspcli.io.atomic import replacing
from graspcli.results import Array, Group

__all__ = ["write_result", "read_result", "COMPRESS_ABOVE", "memory_image", "write_attrs", "attr_value", "STR"]

#: Arrays with more elements than this are stored gzip-compressed; smaller ones are not
#: worth the chunking overhead and stay readable by the simplest HDF5 tools.
COMPRESS_ABOVE = 1000

STR = _STR = h5py.string_dtype("utf-8")  # variable-length UTF-8, for every string graspcli writes
_images = itertools.count()
_DATA_KINDS = "biufcU"  # bool, int, uint, float, complex, unicode str


def write_result(root: Group, path: Union[str, Path]) -> None:
    """Write ``root`` to the HDF5 file ``path``, atomically.

    The file is built next to the target under a temporary name and renamed onto it only
    once complete and on disk, so an interrupted write (error, Ctrl-C) leaves the target as
    it was: absent, or the older file untouched.

    Raises
    ------
    ValueError, TypeError
        The tree cannot be stored (bad name, unsupported attribute or data type, or a
        ``format_version`` attr other than :data:`graspcli.FORMAT_VERSION`).
    OSError
        The folder is missing or not writable.
    """
    path = Path(path)
    attrs = dict(root.attrs)
    version = attrs.setdefault("format_version", FORMAT_VERSION)
    if version != FORMAT_VERSION or isinstance(version, bool):
        raise ValueError(f"root attr format_version is {version!r}; this graspcli writes {FORMAT_VERSION}")

    image = memory_image(lambda f: _write_group_contents(f, root, attrs, "/"))
    with replacing(path) as tmp:
        tmp.write_bytes(image)


def memory_image(fill) -> bytes:
    """The bytes of an HDF5 file that ``fill(h5py.File)`` builds in memory (creation order kept).

    Built in memory, then written by the caller in one plain write: a full disk is an ordinary
    OSError (ENOSPC) and never an HDF5 failure half-way through its own writes and closes.
    """
    name = f"graspcli-{os.getpid()}-{next(_images)}.h5"  # the in-memory file's name, unique per process
    with h5py.File(name, "w", driver="core", backing_store=False, track_order=True) as f:
        fill(f)
        f.flush()
        return f.id.get_file_image()


def read_result(path: Union[str, Path]) -> Group:
    """Read a result tree written by :func:`write_result`.

    Strings come back as Python ``str`` (attrs, scalar units) or numpy ``str`` arrays
    (string data, per-entry units); attrs come back as Python scalars.

    Raises
    ------
    ResultFileError
        The file is missing, not HDF5, not a graspcli result (no ``format_version``), of
        another format version, or damaged.
    """
    path = Path(path)
    if not path.is_file():
        raise ResultFileError(f"{path}: no such file" if not path.exists() else f"{path}: not a file")
    try:
        is_hdf5 = h5py.is_hdf5(path)
    except OSError as exc:
        raise ResultFileError(f"{path}: cannot read: {_one_line(exc)}") from exc
    if not is_hdf5:
        raise ResultFileError(f"{path}: not an HDF5 file")
    try:
        with h5py.File(path, "r") as f:
            if "format_version" not in f.attrs:
                raise ResultFileError(f"{path}: not a graspcli result file (no format_version attribute)")
            version = _attr_value(f.attrs["format_version"], "/format_version")
            if version != FORMAT_VERSION or isinstance(version, bool):
                raise ResultFileError(
                    f"{path}: written by format version {version!r}, this graspcli reads {FORMAT_VERSION!r}"
                )
            return _read_group(f, "")
    except ResultFileError as exc:
        if str(exc).startswith(f"{path}:"):
            raise
        raise ResultFileError(f"{path}: {exc}") from exc
    except (OSError, KeyError, ValueError, TypeError) as exc:
        # h5py reports damaged files and unexpected structure with these.
        raise ResultFileError(f"{path}: damaged or unreadable result file: {_one_line(exc)}") from exc


# --- writing ---------------------------------------------------------------------------


def _write_group_contents(h5group: h5py.Group, group: Group, attrs: dict, where: str) -> None:
    if "description" in attrs:
        raise ValueError(f"{where}: attr name 'description' is reserved, set Group.description instead")
    _write_attrs(h5group, attrs, where)
    if group.description:
        h5group.attrs.create("description", group.description, dtype=_STR)
    prefix = where.rstrip("/")
    for name, child in group.children.items():
        child_where = f"{prefix}/{name}"
        _check_name(name, child_where)
        if isinstance(child, Group):
            sub = h5group.create_group(name, track_order=True)
            _write_group_contents(sub, child, child.attrs, child_where)
        elif isinstance(child, Array):
            _write_array(h5group, name, child, child_where)
        else:
            raise TypeError(f"{child_where}: expected a Group or an Array, got {type(child).__name__}")
    _attach_scales(h5group, group, prefix)


def _attach_scales(h5group: h5py.Group, group: Group, prefix: str) -> None:
    """Make the coordinates the arrays of ``group`` name in ``dims`` dimension scales and
    attach them (after all children exist, so order in the group does not matter)."""
    for name, child in group.children.items():
        if not isinstance(child, Array) or child.dims is None:
            continue
        ds = h5group[name]
        for axis, coord in enumerate(child.dims):
            if coord is None:
                continue
            target = group.children.get(coord)
            if not isinstance(target, Array) or target.data.ndim != 1 \
                    or target.data.shape[0] != child.data.shape[axis]:
                raise ValueError(f"{prefix}/{name}: dims[{axis}] names {coord!r}, which is not a 1-D sibling "
                                 f"array of length {child.data.shape[axis]}")
            scale = h5group[coord]
            if not scale.is_scale:
                scale.make_scale(coord)
            if coord != name:
                ds.dims[axis].attach_scale(scale)


def _write_array(parent: h5py.Group, name: str, array: Array, where: str) -> None:
    data = np.asarray(array.data)
    if data.dtype.kind not in _DATA_KINDS:
        raise TypeError(f"{where}: cannot store data of dtype {data.dtype} (numbers, bools or str only)")
    options = {}
    if data.size > COMPRESS_ABOVE:
        options = {"compression": "gzip", "shuffle": data.dtype.kind != "U"}
    if data.dtype.kind == "U":
        ds = parent.create_dataset(name, data=data.astype(object), dtype=_STR, **options)
    else:
        ds = parent.create_dataset(name, data=data, **options)
    if isinstance(array.units, str):
        ds.attrs.create("units", array.units, dtype=_STR)
    else:
        ds.attrs.create("units", np.asarray(array.units, dtype=str).astype(object), dtype=_STR)
    if array.description:
        ds.attrs.create("description", array.description, dtype=_STR)
    for axis, names in enumerate(array.labels or ()):
        if names is not None:
            ds.attrs.create(f"labels_{axis}", np.array(names, dtype=object), dtype=_STR)


def write_attrs(h5obj: Union[h5py.Group, h5py.File], attrs: dict, where: str = "") -> None:
    """Attributes as the format stores them: str as UTF-8, bool as numpy bool, numbers as-is."""
    _write_attrs(h5obj, attrs, where)


def _write_attrs(h5obj: Union[h5py.Group, h5py.File], attrs: dict, where: str) -> None:
    for key, value in attrs.items():
        if not isinstance(key, str) or not key:
            raise ValueError(f"{where}: attr names must be non-empty strings, got {key!r}")
        if isinstance(value, np.generic):
            value = value.item()
        if isinstance(value, str):
            h5obj.attrs.create(key, value, dtype=_STR)
        elif isinstance(value, bool):
            h5obj.attrs.create(key, np.bool_(value))
        elif isinstance(value, (int, float, complex)):
            h5obj.attrs[key] = value
        else:
            raise TypeError(f"{where.rstrip('/')}/{key}: attr must be str, int, float or bool, got {type(value).__name__}")


def _check_name(name: object, where: str) -> None:
    if not isinstance(name, str) or not name or "/" in name or name == ".":
        raise ValueError(f"{where}: {name!r} is not a valid child name (non-empty, no '/')")


# --- reading ---------------------------------------------------------------------------


def _read_group(h5group: h5py.Group, prefix: str) -> Group:
    attrs = {}
    description = ""
    for key, raw in h5group.attrs.items():
        value = _attr_value(raw, f"{prefix}/{key}")
        if key == "description" and isinstance(value, str):
            description = value
        else:
            attrs[key] = value
    group = Group(attrs=attrs, description=description)
    for name, obj in h5group.items():
        where = f"{prefix}/{name}"
        if isinstance(obj, h5py.Group):
            group.children[name] = _read_group(obj, where)
        elif isinstance(obj, h5py.Dataset):
            group.children[name] = _read_array(obj, where)
        else:
            raise ResultFileError(f"{where}: unexpected HDF5 object {type(obj).__name__}")
    return group


def _read_array(ds: h5py.Dataset, where: str) -> Array:
    if h5py.check_string_dtype(ds.dtype) is not None:
        data = np.array(ds.asstr()[()], dtype=str)
    else:
        data = np.asarray(ds[()])
        if data.dtype.kind not in _DATA_KINDS:
            raise ResultFileError(f"{where}: unsupported dataset type {ds.dtype}")
    units: Union[str, np.ndarray] = ""
    if "units" in ds.attrs:
        raw = ds.attrs["units"]
        if isinstance(raw, np.ndarray) and raw.ndim > 0:
            units = np.array([_as_str(u) for u in raw.ravel()], dtype=str).reshape(raw.shape)
        else:
            units = _as_str(raw.item() if isinstance(raw, np.ndarray) else raw)
        if not isinstance(units, str) and units.shape != data.shape:
            raise ResultFileError(f"{where}: units shape {units.shape} != data shape {data.shape}")
    description = _as_str(ds.attrs["description"]) if "description" in ds.attrs else ""
    labels = None
    if any(f"labels_{k}" in ds.attrs for k in range(data.ndim)):
        labels = tuple(tuple(_as_str(x) for x in ds.attrs[f"labels_{k}"]) if f"labels_{k}" in ds.attrs else None
                       for k in range(data.ndim))
    dims = None
    if "DIMENSION_LIST" in ds.attrs:
        parent = ds.parent.name.rstrip("/")
        found = []
        for axis in range(data.ndim):
            scales = [s.name for s in ds.dims[axis].values()] if axis < len(ds.dims) else []
            own = [n.rsplit("/", 1)[-1] for n in scales if n.rsplit("/", 1)[0] == parent]
            found.append(own[0] if own else None)
        dims = tuple(found)
    try:
        return Array(data, units, description, labels, dims)
    except ValueError as exc:
        raise ResultFileError(f"{where}: {exc}") from None


def attr_value(raw: object, where: str = ""):
    """An attribute as Python data (str, bool, int, float); ResultFileError for array values."""
    return _attr_value(raw, where)


def _attr_value(raw: object, where: str):
    if isinstance(raw, np.ndarray):
        if raw.ndim != 0:
            raise ResultFileError(f"{where}: array-valued attributes are not part of the format")
        raw = raw.item()
    if isinstance(raw, (bytes, str)):
        return _as_str(raw)
    if isinstance(raw, np.generic):
        raw = raw.item()  # numpy bool/int/float → Python bool/int/float
    if isinstance(raw, (bool, int, float, complex)):
        return raw
    raise ResultFileError(f"{where}: unsupported attribute type {type(raw).__name__}")


def _as_str(value: object) -> str:
    if isinstance(value, bytes):
        return value.decode("utf-8")
    return str(value)


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__
