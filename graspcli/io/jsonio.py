"""Result trees to and from JSON.

Shape (strict JSON: no ``NaN``/``Infinity`` literals)::

    Group  {"attrs": {"<name>": <attr>, ...},     always present: it marks a group
            "description": "...",                  only when non-empty
            "<child>": <Group or Array>, ...}      children in insertion order

    Array  {"data": <nested lists>,                or a bare value for a 0-d array
            "units": "N/m" | <nested lists of str, the data's shape>,
            "description": "...",                  only when non-empty
            "labels": [["x", "y", "ζ"], null],     only when set: entry names per axis
            "dims": ["kappa_object", null],         only when set: coordinate arrays per axis
            "dtype": "float64" | "int64" | "bool" | "complex128" | ... | "str",
            "shape": [3, 3]}

``dtype`` and ``shape`` make the reading exact (a ``float32`` array stays ``float32``, an
empty ``(0, 3)`` array keeps its shape, a string array holding ``"nan"`` stays strings);
a hand-written file may leave them out. Numbers:

* floats are written with ``repr`` precision (they read back bit for bit);
* NaN and ±∞ are ``null``, and beside them the object's ``"nonfinite"`` says which each
  is: in an array ``"nonfinite": {"nan": [[i, j], ...], "inf": [...], "-inf": [...]}``
  lists the indices of the entries (a complex entry's index ends in ``"re"`` or ``"im"``);
  in a group ``"nonfinite": {"<attr>": "nan"}`` names the attrs. So a numeric field is
  always a number or null for any JSON reader, and nothing is lost on reading back. NaN
  means undefined there (e.g. the angle of an empty stable set, a boundary never crossed);
* complex numbers are ``{"re": x, "im": y}`` (x, y as floats above);
* attrs are JSON strings, numbers and booleans (non-finite floats and complex as above);
  a *string* attr that is literally ``"nan"``, ``"inf"`` or ``"-inf"`` is written
  ``{"str": "nan"}`` (files of earlier versions wrote non-finite numbers as those strings,
  and they still read back as numbers).

``attrs``, ``description`` and ``nonfinite`` cannot be child names. A 0-d ``units`` array reads back as
a plain string. Unlike :func:`graspcli.io.hdf5.write_result`, nothing is added to the
tree: the root has ``format_version`` only if the tree has it, and
:func:`result_from_json` checks it only when present.
"""

from __future__ import annotations

import json
import math
from typing import Any, Union

import numpy as np

from graspcli import FORMAT_VERSION
from graspcli.errors import ResultFileError
from graspcli.results import Array, Group

__all__ = ["result_to_json", "result_from_json"]

_RESERVED = ("attrs", "description", "nonfinite")
_NONFINITE = {"nan": math.nan, "inf": math.inf, "-inf": -math.inf}
_DATA_KINDS = "biufcU"


def result_to_json(root: Group) -> str:
    """The tree ``root`` as JSON text: 2-space indented, innermost lists on one line, no
    trailing newline (like :func:`json.dumps`).

    Raises
    ------
    ValueError, TypeError
        A reserved child name, or an attribute or data type JSON cannot carry.
    """
    return _pretty(_encode_group(root, "/"), 0)


def result_from_json(text: str, *, source: str = "<json>") -> Group:
    """The tree encoded by :func:`result_to_json`; ``source`` names the text in errors.

    Raises
    ------
    ResultFileError
        The text is not JSON, not of the shape above, or has a ``format_version`` other
        than :data:`graspcli.FORMAT_VERSION`.
    """
    try:
        obj = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ResultFileError(f"{source}: not JSON: {exc}") from exc
    try:
        root = _decode_node(obj, "/")
    except _FormatError as exc:
        raise ResultFileError(f"{source}: not a graspcli result: {exc}") from exc
    if not isinstance(root, Group):
        raise ResultFileError(f"{source}: not a graspcli result: the top level is an array, not a group")
    if "format_version" in root.attrs:
        version = root.attrs["format_version"]
        if version != FORMAT_VERSION or isinstance(version, bool):
            raise ResultFileError(
                f"{source}: written by format version {version}, this graspcli reads {FORMAT_VERSION}"
            )
    return root


# --- encoding --------------------------------------------------------------------------


def _encode_group(group: Group, where: str) -> dict:
    out: dict[str, Any] = {"attrs": {k: _encode_attr(v, f"{where.rstrip('/')}/{k}") for k, v in group.attrs.items()}}
    if group.description:
        out["description"] = group.description
    nonfinite = {k: kind for k, v in group.attrs.items() if (kind := _attr_nonfinite(v))}
    if nonfinite:
        out["nonfinite"] = nonfinite
    for name, child in group.children.items():
        child_where = f"{where.rstrip('/')}/{name}"
        if name in _RESERVED:
            raise ValueError(f"{child_where}: {name!r} is reserved in the JSON layout, rename the child")
        if isinstance(child, Group):
            out[name] = _encode_group(child, child_where)
        elif isinstance(child, Array):
            out[name] = _encode_array(child, child_where)
        else:
            raise TypeError(f"{child_where}: expected a Group or an Array, got {type(child).__name__}")
    return out


def _encode_array(array: Array, where: str) -> dict:
    data = np.asarray(array.data)
    kind = data.dtype.kind
    if kind not in _DATA_KINDS:
        raise TypeError(f"{where}: cannot encode data of dtype {data.dtype} (numbers, bools or str only)")
    if kind == "f":
        leaf = _encode_float
    elif kind == "c":
        leaf = _encode_complex
    elif kind == "U":
        leaf = str
    elif kind == "b":
        leaf = bool
    else:
        leaf = int
    out: dict[str, Any] = {"data": _map_nested(data.tolist(), leaf)}
    if kind in "fc":
        nonfinite = _array_nonfinite(data)
        if nonfinite:
            out["nonfinite"] = nonfinite
    out["units"] = array.units if isinstance(array.units, str) else np.asarray(array.units, dtype=str).tolist()
    if array.description:
        out["description"] = array.description
    if array.labels is not None:
        out["labels"] = [None if a is None else list(a) for a in array.labels]
    if array.dims is not None:
        out["dims"] = list(array.dims)
    out["dtype"] = "str" if kind == "U" else data.dtype.name
    out["shape"] = list(data.shape)
    return out


def _encode_attr(value: object, where: str) -> object:
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, str):
        return {"str": value} if value in _NONFINITE else value
    if isinstance(value, (bool, int)):
        return value
    if isinstance(value, float):
        return _encode_float(value)
    if isinstance(value, complex):
        return _encode_complex(value)
    raise TypeError(f"{where}: attr must be str, int, float or bool, got {type(value).__name__}")


def _encode_float(x: float) -> Union[float, None]:
    """A finite float as itself, NaN and ±∞ as None (named in the object's ``nonfinite``)."""
    x = float(x)
    return x if math.isfinite(x) else None


def _kind(x: float) -> str:
    return "nan" if math.isnan(x) else ("inf" if x > 0 else "-inf")


def _attr_nonfinite(value: object) -> Union[str, dict, None]:
    """What a non-finite attr was ("nan", "inf", "-inf"; for complex {"re": ...}), else None."""
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return _kind(value)
    if isinstance(value, complex):
        parts = {p: _kind(x) for p, x in (("re", value.real), ("im", value.imag)) if not math.isfinite(x)}
        return parts or None
    return None


def _array_nonfinite(data: np.ndarray) -> dict:
    """``{"nan": [index, ...], "inf": [...], "-inf": [...]}`` of a float or complex array."""
    parts = [(data.real, "re"), (data.imag, "im")] if data.dtype.kind == "c" else [(data, None)]
    out: dict[str, list] = {}
    for values, part in parts:
        for kind, mask in (("nan", np.isnan(values)), ("inf", np.isposinf(values)), ("-inf", np.isneginf(values))):
            for index in np.argwhere(mask):
                out.setdefault(kind, []).append([int(i) for i in index] + ([part] if part else []))
    return out


def _encode_complex(z: complex) -> dict:
    z = complex(z)
    return {"re": _encode_float(z.real), "im": _encode_float(z.imag)}


def _map_nested(value: object, leaf) -> object:
    if isinstance(value, list):
        return [_map_nested(v, leaf) for v in value]
    return leaf(value)


def _pretty(value: object, level: int) -> str:
    # Structure (groups, arrays, attrs, matrix rows) one item a line; number rows and
    # small tagged objects ({"re", "im"}, {"str"}) stay on one line so matrices read as such.
    pad = "  " * level
    if isinstance(value, dict) and value and not _is_tagged(value):
        items = [f"{pad}  {json.dumps(k)}: {_pretty(v, level + 1)}" for k, v in value.items()]
        return "{\n" + ",\n".join(items) + "\n" + pad + "}"
    if isinstance(value, list) and value and all(isinstance(v, list) for v in value):
        items = [f"{pad}  {_pretty(v, level + 1)}" for v in value]
        return "[\n" + ",\n".join(items) + "\n" + pad + "]"
    return json.dumps(value, allow_nan=False)


def _is_tagged(value: dict) -> bool:
    return set(value) in ({"re", "im"}, {"str"})


# --- decoding --------------------------------------------------------------------------


class _FormatError(Exception):
    """The JSON is valid but not of the result shape; the message names the path."""


def _decode_node(obj: object, where: str) -> Union[Group, Array]:
    if not isinstance(obj, dict):
        raise _FormatError(f"{where}: expected an object, got {type(obj).__name__}")
    if "attrs" in obj:
        return _decode_group(obj, where)
    if "data" in obj:
        return _decode_array(obj, where)
    raise _FormatError(f"{where}: an object with neither 'attrs' (group) nor 'data' (array)")


def _decode_group(obj: dict, where: str) -> Group:
    prefix = where.rstrip("/")
    raw_attrs = obj["attrs"]
    if not isinstance(raw_attrs, dict):
        raise _FormatError(f"{prefix}/attrs: expected an object")
    attrs = {k: _decode_attr(v, f"{prefix}/{k}") for k, v in raw_attrs.items()}
    nonfinite = obj.get("nonfinite", {})
    if not isinstance(nonfinite, dict):
        raise _FormatError(f"{prefix}/nonfinite: expected an object")
    for key, kind in nonfinite.items():
        if key not in attrs:
            raise _FormatError(f"{prefix}/nonfinite: names {key!r}, which is not an attr")
        attrs[key] = _restore_attr(attrs[key], kind, f"{prefix}/nonfinite/{key}")
    description = obj.get("description", "")
    if not isinstance(description, str):
        raise _FormatError(f"{prefix}/description: expected a string")
    group = Group(attrs=attrs, description=description)
    for name, child in obj.items():
        if name not in _RESERVED:
            group.children[name] = _decode_node(child, f"{prefix}/{name}")
    return group


def _decode_array(obj: dict, where: str) -> Array:
    raw = obj["data"]
    dtype_name = obj.get("dtype")
    try:
        if dtype_name is None:
            data = _infer_array(raw)
            if "nonfinite" in obj:
                data = _restore_array(data.astype(complex if data.dtype.kind == "c" else float), obj["nonfinite"], where)
        elif dtype_name == "str":
            data = np.array(raw, dtype=str)
        else:
            dtype = np.dtype(dtype_name)
            if dtype.kind not in _DATA_KINDS:
                raise _FormatError(f"{where}: unsupported dtype {dtype_name!r}")
            if dtype.kind == "c":
                raw = _map_nested(raw, _decode_complex)
            elif dtype.kind == "f":
                raw = _map_nested(raw, _decode_float)
            data = np.array(raw, dtype=dtype)
        if "nonfinite" in obj:
            data = _restore_array(data, obj["nonfinite"], where)
        shape = obj.get("shape")
        if shape is not None:
            shape = tuple(shape)
            if data.size == 0:
                data = data.reshape(shape)  # nested empty lists lose all but the first axis
            elif data.shape != shape:
                raise _FormatError(f"{where}: data has shape {data.shape}, 'shape' says {shape}")
        units = obj.get("units", "")
        if not isinstance(units, str):
            units = np.array(units, dtype=str)
            if units.size == 0:
                units = units.reshape(data.shape)
        description = obj.get("description", "")
        if not isinstance(description, str):
            raise _FormatError(f"{where}: description must be a string")
        labels, dims = obj.get("labels"), obj.get("dims")
        return Array(data, units, description, None if labels is None else tuple(labels),
                     None if dims is None else tuple(dims))
    except _FormatError:
        raise
    except (ValueError, TypeError) as exc:
        raise _FormatError(f"{where}: {' '.join(str(exc).split())}") from exc


def _infer_array(raw: object) -> np.ndarray:
    # Hand-written JSON without "dtype": complex if any {"re", "im"}, strings if only
    # strings, else numbers with "nan"/"inf" allowed.
    leaves = list(_leaves(raw))
    if any(isinstance(v, dict) for v in leaves):
        return np.array(_map_nested(raw, _decode_complex), dtype=complex)
    if leaves and all(isinstance(v, str) for v in leaves):
        return np.array(raw, dtype=str)
    if any(isinstance(v, str) for v in leaves):
        return np.array(_map_nested(raw, _decode_float), dtype=float)
    return np.array(raw)


def _leaves(value: object):
    if isinstance(value, list):
        for v in value:
            yield from _leaves(v)
    else:
        yield value


def _restore_array(data: np.ndarray, nonfinite: object, where: str) -> np.ndarray:
    """Put the entries ``nonfinite`` names back into ``data`` (whose nulls read as NaN)."""
    if not isinstance(nonfinite, dict) or not set(nonfinite) <= set(_NONFINITE):
        raise _FormatError(f"{where}/nonfinite: expected an object with keys among nan, inf, -inf")
    data = np.array(data)
    for kind, indices in nonfinite.items():
        if not isinstance(indices, list):
            raise _FormatError(f"{where}/nonfinite/{kind}: expected a list of indices")
        for index in indices:
            part = index[-1] if isinstance(index, list) and index and isinstance(index[-1], str) else None
            idx = tuple(index[:-1] if part else index) if isinstance(index, list) else None
            if idx is None or len(idx) != data.ndim or not all(isinstance(i, int) for i in idx):
                raise _FormatError(f"{where}/nonfinite/{kind}: bad index {index!r}")
            try:
                if part == "im":
                    data[idx] = complex(data[idx].real, _NONFINITE[kind])
                elif part == "re":
                    data[idx] = complex(_NONFINITE[kind], data[idx].imag)
                else:
                    data[idx] = _NONFINITE[kind]
            except IndexError:
                raise _FormatError(f"{where}/nonfinite/{kind}: index {index!r} outside the data") from None
    return data


def _restore_attr(value: object, kind: object, where: str) -> object:
    if isinstance(kind, str) and kind in _NONFINITE and value is None:
        return _NONFINITE[kind]
    if isinstance(kind, dict) and isinstance(value, complex) and set(kind) <= {"re", "im"}:
        re_, im_ = (_NONFINITE[kind[p]] if p in kind else getattr(value, a) for p, a in (("re", "real"), ("im", "imag")))
        return complex(re_, im_)
    raise _FormatError(f"{where}: {kind!r} does not fit the attr's value {value!r}")


def _decode_float(value: object) -> float:
    if value is None:
        return math.nan  # a null is named in "nonfinite"; NaN until restored from there
    if isinstance(value, str):
        if value not in _NONFINITE:
            raise ValueError(f"{value!r} is not a number")
        return _NONFINITE[value]
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{value!r} is not a number")
    return float(value)


def _decode_complex(value: object) -> complex:
    if isinstance(value, dict) and set(value) == {"re", "im"}:
        return complex(_decode_float(value["re"]), _decode_float(value["im"]))
    return complex(_decode_float(value))


def _decode_attr(value: object, where: str) -> object:
    if value is None:
        return None  # a non-finite number: the group's "nonfinite" says which
    if isinstance(value, str):
        return _NONFINITE.get(value, value)
    if isinstance(value, (bool, int, float)):
        return value
    if isinstance(value, dict):
        if set(value) == {"str"} and isinstance(value["str"], str):
            return value["str"]
        if set(value) == {"re", "im"}:
            try:
                return complex(*(math.nan if value[p] is None else _decode_float(value[p]) for p in ("re", "im")))
            except ValueError as exc:
                raise _FormatError(f"{where}: {exc}") from exc
    raise _FormatError(f"{where}: unsupported attribute value {json.dumps(value)[:60]}")
