"""Parameter sweeps: the spec's analyzers over a grid of field values, and the stability boundary.

A sweep varies one or more spec fields (``--vary PATH=START:STOP:N``, ``START:STOP:Nlog``,
``--values PATH=v1,v2,...``). Field paths are written as in error messages
(``planar.fingers[0].contact.kappa_object``); ``[*]`` stands for every index, and the section
prefix may be left out when only one section has the field (``fingers[0].contact.kappa_object``).

Evaluation, per analyzer:

- **vectorized**: an analyzer module may offer ``sweep(spec, options, overrides)`` returning
  :class:`SweepFigures` for all points at once (stacked numpy, evaluated in chunks of
  :data:`CHUNK` points), or None when a varied field is not one it can vectorize;
- **per point** otherwise: the spec is rebuilt with each point's values and analyzed — in this
  process, or spread over worker processes (``jobs``).

Along each axis the boundary between stable and not-stable points is located by bisection on
the field value (all brackets of all grid lines refined together), not just to the grid cell.
"""

from __future__ import annotations

import copy
import math
import re
from concurrent.futures import ProcessPoolExecutor
import dataclasses
from dataclasses import dataclass

import numpy as np

from graspcli import FORMAT_VERSION, __version__
from graspcli.errors import NumericalError, SpecError
from graspcli.limits import MAX_SWEEP_POINTS
from graspcli.results import Group, units_text
from graspcli.spec.build import spec_from_document
from graspcli.spec.load import Document, join_path, parse_yaml
from graspcli.figures import SweepFigures  # noqa: F401 (part of this module's interface)
from graspcli.spec.model import GraspSpec
from graspcli.spec.checks import Rejections, bound_message
from graspcli.spec.paths import parse_path
from graspcli.verdict import read as read_verdict

CHUNK = 50_000  # points per vectorized evaluation: bounds the memory of the stacked matrices
#: points analyzed together where no hook takes the fields (each a built spec and its result
#: tree in memory until the chunk's figures are read)
POINT_CHUNK = 256
MAX_POINTS = MAX_SWEEP_POINTS  # a grid larger than this would not fit the figures in memory
BISECTION_STEPS = 40


# Units of the spec fields a sweep may vary, by the field's own name (SI, as in the schema).
FIELD_UNITS = {
    "kappa_object": "1/m", "kappa_finger": "1/m", "normal_force": "N", "tangential_force": "N",
    "stiffness": "N·m/rad or N/m", "damping": "N·m·s/rad or N·s/m", "mass": "kg", "tx": "m", "ty": "m",
    "rz": "rad", "r": "m", "r_g": "m", "alpha": "rad", "beta": "rad", "alpha_g": "rad", "beta_g": "rad",
    "k_x": "N/m", "k_y": "N/m", "k_z": "N/m", "force": "N", "rolling_resistance": "m·s", "mu": "1",
}


@dataclass
class Axis:
    """One varied field: its path as written, the concrete paths it stands for, its values."""

    path: str
    targets: list[str]
    values: np.ndarray
    units: str


# --- parsing ------------------------------------------------------------------------------

def _expand(node, parts: list, prefix: str) -> list[str]:
    if not parts:
        return [prefix]
    head, rest = parts[0], parts[1:]
    if head == "*":
        if not isinstance(node, list):
            return []
        return [p for i, child in enumerate(node) for p in _expand(child, rest, join_path(prefix, i))]
    if isinstance(head, int):
        if not isinstance(node, list) or head >= len(node):
            return []
        return _expand(node[head], rest, join_path(prefix, head))
    if not isinstance(node, dict):
        return []
    if head not in node:
        # a leaf may be absent (a default applies): setting it creates it
        return [join_path(prefix, head)] if not rest else []
    return _expand(node[head], rest, join_path(prefix, head))


def resolve(data: dict, path: str) -> list[str]:
    """The concrete field paths ``path`` stands for in ``data`` (``[*]`` expanded)."""
    parts = parse_path(path)
    found = _expand(data, parts, "") if parts[0] in data else []
    if not found:
        reachable = [key for key, value in data.items() if isinstance(value, dict) and _expand(value, parts, key)]
        candidates = [key for key in reachable if any(_known_field(p) for p in _expand(data[key], parts, key))]
        if not candidates and len(reachable) == 1:
            _check_leaf(_expand(data[reachable[0]], parts, reachable[0])[0])  # says "did you mean"
        if len(candidates) == 1:
            found = _expand(data[candidates[0]], parts, candidates[0])
        elif len(candidates) > 1:
            raise SpecError(f"field path {path!r} is ambiguous: prefix it with one of {', '.join(candidates)}")
    if not found:
        raise SpecError(f"field path {path!r} matches nothing in the spec")
    _check_leaf(found[0])
    return found


def _known_field(concrete: str) -> bool:
    """Whether the spec format has a field at this concrete path."""
    from graspcli.spec.schema import field_schema

    return bool(field_schema(parse_path(concrete)))


def _check_leaf(concrete: str) -> None:
    """A leaf that a sweep would create must be a field the spec format knows."""
    import difflib

    from graspcli.spec.schema import field_schema

    parts = parse_path(concrete)
    parent = field_schema(parts[:-1])
    allowed = list(parent.get("properties", {}))
    if allowed and parts[-1] not in allowed:
        close = difflib.get_close_matches(str(parts[-1]), allowed, n=1, cutoff=0.6)
        hint = f" (did you mean {close[0]!r}?)" if close else f" (allowed: {', '.join(allowed)})"
        raise SpecError(f"field path {concrete!r} matches nothing in the spec: unknown key {parts[-1]!r}{hint}")
    types = field_schema(parts).get("type")  # None where the schema does not say (if/then, anyOf)
    if types is not None and "number" not in (types if isinstance(types, list) else [types]):
        raise SpecError(f"field path {concrete!r} is not a number field (a sweep varies numbers)")


def set_value(data: dict, concrete: str, value: float) -> None:
    """Set the field at a concrete path (its parent must exist)."""
    parts = parse_path(concrete)
    node = data
    for part in parts[:-1]:
        node = node[part]
    node[parts[-1]] = float(value)


def parse_range(text: str, kind: str | None = None) -> np.ndarray:
    """``START:STOP:N`` (linear) or ``START:STOP:Nlog`` (log-spaced) → values (SI; ``kind``
    "angle" or "length" lets START and STOP carry a unit, e.g. ``0 deg:90 deg:10``)."""
    from graspcli.spec.expr import ExpressionError, parse_quantity

    pieces = text.split(":")
    if len(pieces) != 3:
        raise SpecError(f"expected START:STOP:N or START:STOP:Nlog, got {text!r}")
    log = pieces[2].strip().endswith("log")
    count = pieces[2].strip()[:-3] if log else pieces[2].strip()
    try:
        start, stop = parse_quantity(pieces[0], kind), parse_quantity(pieces[1], kind)
        n = int(count)
    except (ExpressionError, ValueError) as exc:
        raise SpecError(f"cannot read range {text!r}: {exc}") from None
    if n < 2:
        raise SpecError(f"a range needs N >= 2 points, got {n}")
    if n > MAX_POINTS:
        raise SpecError(f"a range of {n} points is more than the {MAX_POINTS} a sweep takes")
    if log:
        if start <= 0 or stop <= 0:
            raise SpecError(f"a log-spaced range needs START, STOP > 0, got {text!r}")
        return np.geomspace(start, stop, n)
    values = np.linspace(start, stop, n)
    # the grid point the range crosses zero at is 0 as the user means it, not round-off beside it
    # (−2.8e-17 at -0.2:1.5:18, which a field that must be >= 0 would refuse)
    values[np.abs(values) < 1e-9 * abs(stop - start) / (n - 1)] = 0.0
    return values


def parse_values(text: str, kind: str | None = None) -> np.ndarray:
    """``v1,v2,...`` → values (SI; see :func:`parse_range` for ``kind``)."""
    from graspcli.spec.expr import ExpressionError, parse_quantity

    try:
        values = [parse_quantity(v.strip(), kind) for v in text.split(",") if v.strip()]
    except ExpressionError as exc:
        raise SpecError(f"cannot read values {text!r}: {exc}") from None
    if not values:
        raise SpecError("--values needs at least one value")
    return np.array(values)


def make_axis(data: dict, assignment: str, kind: str) -> Axis:
    """An :class:`Axis` from ``PATH=RANGE`` (``kind`` "range") or ``PATH=v1,v2`` ("values")."""
    if "=" not in assignment:
        raise SpecError(f"expected PATH=..., got {assignment!r}")
    path, _, spec = assignment.partition("=")
    targets = resolve(data, path.strip())
    unit_kind = _unit_kind(targets[0])
    values = parse_range(spec, unit_kind) if kind == "range" else parse_values(spec, unit_kind)
    units = {"angle": "rad", "length": "m"}.get(unit_kind or "") or field_units(targets[0])
    return Axis(path=path.strip(), targets=targets, values=values, units=units)


_UNIT_IN_TEXT = re.compile(r"(?:,|in)\s+(1/m|m·s|kg·m²|N·m·s/rad|N·s/m|N·m/rad|N/m|N·m|kg|m/s²|rad|1/s|N|m)\b")


def field_units(concrete: str) -> str:
    """The SI units of a spec field: as its schema description states them ("…, N/m"), else by
    the field's name (:data:`FIELD_UNITS`); "" when neither says."""
    from graspcli.spec.schema import field_schema

    parts = parse_path(concrete)
    for depth in (len(parts), len(parts) - 1):
        m = _UNIT_IN_TEXT.search(str(field_schema(parts[:depth]).get("description", "")))
        if m:
            return m.group(1)
    names = [p for p in parts if isinstance(p, str) and p != "*"]
    return FIELD_UNITS.get(names[-1], "") if names else ""


def make_axes(spec: GraspSpec, ranges: tuple[str, ...] = (), lists: tuple[str, ...] = ()) -> list[Axis]:
    """The axes of ``--vary`` ranges and ``--values`` lists over the fields of ``spec``."""
    data = parse_yaml(spec.text, spec.source).data
    try:
        axes = [make_axis(data, r, "range") for r in ranges] + [make_axis(data, v, "values") for v in lists]
    except SpecError as exc:
        raise exc.with_file(spec.source) from None
    seen: dict[str, str] = {}
    for axis in axes:
        for target in axis.targets:
            if target in seen:
                raise SpecError(f"{target} is varied twice (by {seen[target]!r} and {axis.path!r})")
            seen[target] = axis.path
    total = int(np.prod([len(a.values) for a in axes]))
    if total > MAX_POINTS:
        raise SpecError(f"the grid has {total} points, more than the {MAX_POINTS} a sweep takes; use fewer points")
    return axes


def _unit_kind(concrete: str) -> str | None:
    """"angle" or "length" when the field's schema is the angle or length quantity."""
    from graspcli.spec.fields import ANGLE, LENGTH
    from graspcli.spec.schema import field_schema

    schema = field_schema(parse_path(concrete))
    units = field_units(concrete)
    if schema == ANGLE or "carry a unit: rad" in str(schema.get("description", "")) or units == "rad":
        return "angle"
    if schema == LENGTH or "carry a unit: m" in str(schema.get("description", "")) or units == "m":
        return "length"
    return None


# --- evaluation ---------------------------------------------------------------------------

def _overrides(axes: list[Axis], points: np.ndarray) -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}
    for k, axis in enumerate(axes):
        for target in axis.targets:
            out[target] = points[:, k]
    return out


def _variant(doc: Document, values: dict[str, float]) -> Document:
    data = copy.deepcopy(doc.data)
    for target, value in values.items():
        set_value(data, target, value)
    return Document(data=data, positions=doc.positions)


def _points_figures(doc: Document, name: str, text: str, analyzer: str, rows: list[dict[str, float]]) -> list[dict]:
    """Analyze the variants ``rows`` (concrete path → value each): per point verdict, stable,
    margin, eigenvalues (or None), message, and the names/units of margin and eigenvalues. A
    point the spec builder or the analyzer rejects is verdict "invalid", a numerical breakdown
    "failed"; the message says why, in the words ``graspcli analyze`` uses for that spec. The
    variants are built one by one and analyzed together (:func:`graspcli.pipeline.analyze_many`:
    variants of one structure as one stack)."""
    from graspcli import pipeline

    if len(rows) > POINT_CHUNK:  # bounded memory: a chunk's specs and trees at a time
        return [r for start in range(0, len(rows), POINT_CHUNK)
                for r in _points_figures(doc, name, text, analyzer, rows[start:start + POINT_CHUNK])]
    out: list = [None] * len(rows)
    built = {}
    for i, values in enumerate(rows):
        try:
            built[i] = spec_from_document(_variant(doc, values), name, text)
        except SpecError as exc:
            out[i] = _rejected(exc)
    for i, root in zip(built, pipeline.analyze_many(list(built.values()), (analyzer,))):
        if isinstance(root, (SpecError, NumericalError, np.linalg.LinAlgError)):
            out[i] = _rejected(root)
            continue
        if isinstance(root, Exception):
            raise root
        group = root.children[analyzer]
        lam, lam_units = key_eigenvalues(group, with_units=True)
        record = read_verdict(group)  # the analyzer's verdict record, as every analyzer writes it
        out[i] = {"verdict": record.verdict, "stable": record.stable, "margin": record.margin, "eigenvalues": lam,
                  "message": "", "eigen_units": lam_units, "deciding": str(group.attrs.get("deciding", "")),
                  "margin_name": record.margin_name, "margin_units": record.margin_units}
    return out


def _rejected(exc: Exception) -> dict:
    """The figures of a point that was not analyzed: "invalid" (SpecError) or "failed"."""
    out = {"verdict": "invalid", "stable": False, "margin": math.nan, "eigenvalues": None, "message": ""}
    if isinstance(exc, SpecError):
        return {**out, "message": f"{exc.path}: {exc.message}" if exc.path else exc.message}
    return {**out, "verdict": "failed", "message": str(exc)}


def key_eigenvalues(group: Group, with_units: bool = False):
    """The analyzer's key eigenvalues: the dataset its ``key_figure`` attr names, else the first
    dataset called ``eigenvalues`` (depth-first); with ``with_units`` also their units."""
    path = group.attrs.get("key_figure")
    node = group[path] if isinstance(path, str) and path in group else None
    if node is None:
        node = next((n for p, n in group.walk() if p.endswith("/eigenvalues") and not isinstance(n, Group)), None)
    lam = None if node is None else np.asarray(node.data)
    if not with_units:
        return lam
    units = "" if node is None else units_text(node.units)
    return lam, units


def _chunk_task(args):
    doc, name, text, analyzer, rows = args
    return _points_figures(doc, name, text, analyzer, rows)


def evaluate(spec: GraspSpec, doc: Document, analyzer: str, axes: list[Axis], points: np.ndarray,
             jobs: int = 1, executor=None) -> tuple[SweepFigures, bool]:
    """Figures of ``analyzer`` at ``points`` (P, n_axes); returns them and whether vectorized."""
    from graspcli.analyzers import ANALYZERS

    module = ANALYZERS[analyzer]
    options = dict(spec.analyses.get(analyzer, {}))
    hook = getattr(module, "sweep", None)
    if hook is not None:
        parts = []
        for start in range(0, len(points), CHUNK):
            chunk = points[start:start + CHUNK]
            overrides = _overrides(axes, chunk)
            got = hook(spec, options, overrides)
            if got is None:
                parts = None
                break
            parts.append(_with_schema_bounds(got, overrides, spec))
        if parts is not None:
            return _concat(parts), True
    rows = [{t: float(points[i, k]) for k, axis in enumerate(axes) for t in axis.targets}
            for i in range(len(points))]
    if executor is None and jobs > 1 and len(rows) > 1:
        from graspcli.batch import exit_with_parent

        # a worker ends itself once this process is gone (kill -9): no orphan computing for nobody
        with ProcessPoolExecutor(max_workers=jobs, initializer=exit_with_parent) as pool:
            results = _run_chunks(pool, spec, doc, analyzer, rows, jobs)
    elif executor is not None:
        results = _run_chunks(executor, spec, doc, analyzer, rows, jobs)
    else:
        results = _points_figures(doc, spec.source, spec.text, analyzer, rows)
    return _figures_from_points(results), False


_BOUNDS = {"exclusiveMinimum": ("gt", np.greater), "minimum": ("ge", np.greater_equal)}


def schema_bounds(overrides: dict[str, np.ndarray], spec: GraspSpec | None = None) -> Rejections:
    """The JSON Schema's bounds on each swept field at every point, worded as validation words
    them: the point-by-point path validates the document before building it, so a value the
    schema refuses is refused with the schema's message, whatever the section would say. Where
    a point breaks the bounds of several fields, the one named is the one validation names for
    that point's document (``spec``: the spec swept; without it, the one highest up)."""
    from graspcli.spec.schema import field_schema

    n = len(next(iter(overrides.values())))
    broken = {}  # path -> ((P,) bool broken, message)
    for path, values in overrides.items():
        schema = field_schema(parse_path(path))
        v = np.asarray(values, float)
        for key, (word, op) in _BOUNDS.items():
            if isinstance(schema.get(key), (int, float)):
                bad = ~op(v, schema[key])
                if bad.any() and path not in broken:
                    broken[path] = (bad, bound_message(v, **{word: schema[key]}))
    rej = Rejections(n)
    if spec is not None and len(broken) > 1:
        for path, where in _named_by_validation(spec, overrides, broken):
            rej.check(~where, path, broken[path][1])
    # validation reports the violation highest up in the document first
    for path in sorted(broken, key=lambda p: len(parse_path(p))):
        rej.check(~broken[path][0], path, broken[path][1])
    return rej


def _named_by_validation(spec: GraspSpec, overrides: dict, broken: dict) -> list[tuple[str, np.ndarray]]:
    """For each set of fields broken together at some points: the field validation names there,
    and those points. Which one it names depends on the fields and their schema rules alone, so
    one validated document per set decides for all its points."""
    from graspcli.spec.schema import validate_document

    paths = list(broken)
    matrix = np.stack([broken[p][0] for p in paths], axis=-1)  # (P, k)
    out = []
    for row in np.unique(matrix[matrix.sum(-1) > 1], axis=0):
        where = (matrix == row).all(-1)
        i = int(np.flatnonzero(where)[0])
        data = copy.deepcopy(dict(spec.data))
        for p, hit in zip(paths, row):
            if hit:
                set_value(data, p, float(overrides[p][i]))
        try:
            validate_document(Document(data=data, positions=dict(spec.positions)), spec.source)
        except SpecError as exc:
            if exc.path in broken:
                out.append((exc.path, where))
    return out


def _with_schema_bounds(figs: SweepFigures, overrides: dict[str, np.ndarray], spec: GraspSpec | None = None
                        ) -> SweepFigures:
    """A hook's figures with the points the schema refuses marked invalid, the schema's message first."""
    rej = schema_bounds(overrides, spec)
    bad = ~rej.valid
    if not bad.any():
        return figs
    verdict = figs.verdict.astype(object)
    verdict[bad] = "invalid"
    messages = np.where(bad, rej.text(), figs.messages if figs.messages is not None else "")
    eig = None
    if figs.eigenvalues is not None:
        eig = figs.eigenvalues.copy()
        eig[bad] = np.nan
    return dataclasses.replace(
        figs, verdict=verdict.astype(str), stable=figs.stable & ~bad, margin=np.where(bad, np.nan, figs.margin),
        eigenvalues=eig, messages=messages.astype(str),
        deciding=None if figs.deciding is None else np.where(bad, "", figs.deciding).astype(str))


def _run_chunks(pool, spec, doc, analyzer, rows, jobs):
    size = max(1, math.ceil(len(rows) / (4 * max(jobs, 1))))
    tasks = [(doc, spec.source, spec.text, analyzer, rows[i:i + size]) for i in range(0, len(rows), size)]
    out = []
    for part in pool.map(_chunk_task, tasks):
        out.extend(part)
    return out


def _figures_from_points(results: list[dict]) -> SweepFigures:
    verdict = np.array([r["verdict"] for r in results], dtype=str)
    stable = np.array([r["stable"] for r in results], dtype=bool)
    margin = np.array([r["margin"] for r in results], dtype=float)
    messages = np.array([r["message"] for r in results], dtype=str)
    sizes = {r["eigenvalues"].size for r in results if r["eigenvalues"] is not None}
    eig = None
    if len(sizes) == 1:
        k = sizes.pop()
        complex_ = any(np.iscomplexobj(r["eigenvalues"]) for r in results if r["eigenvalues"] is not None)
        eig = np.full((len(results), k), np.nan, dtype=complex if complex_ else float)
        for i, r in enumerate(results):
            if r["eigenvalues"] is not None:
                eig[i] = r["eigenvalues"].ravel()
    meta = next((r for r in results if "margin_name" in r), {})
    deciding = np.array([r.get("deciding", "") for r in results], dtype=str)
    return SweepFigures(verdict=verdict, stable=stable, margin=margin, eigenvalues=eig, messages=messages,
                        deciding=deciding if np.any(deciding != "") else None,
                        margin_name=meta.get("margin_name", "smallest eigenvalue"),
                        margin_units=meta.get("margin_units", ""), eigen_units=meta.get("eigen_units", ""))


def _concat(parts: list[SweepFigures]) -> SweepFigures:
    first = parts[0]
    widths = {p.eigenvalues.shape[-1] for p in parts if p.eigenvalues is not None}
    eig = None
    if len(widths) == 1:  # a chunk without any valid point may carry None: NaN rows
        k = widths.pop()
        dtype = np.result_type(*[p.eigenvalues for p in parts if p.eigenvalues is not None])
        eig = np.concatenate([p.eigenvalues if p.eigenvalues is not None
                              else np.full((len(p.verdict), k), np.nan, dtype=dtype) for p in parts])
    msgs = None if any(p.messages is None for p in parts) else np.concatenate([p.messages for p in parts])
    deciding = None if any(p.deciding is None for p in parts) else np.concatenate([p.deciding for p in parts])
    return SweepFigures(messages=msgs, deciding=deciding,
        verdict=np.concatenate([p.verdict for p in parts]), stable=np.concatenate([p.stable for p in parts]),
        margin=np.concatenate([p.margin for p in parts]), eigenvalues=eig, margin_name=first.margin_name,
        margin_units=first.margin_units, eigen_units=first.eigen_units)


# --- boundary ------------------------------------------------------------------------------

def boundaries(spec, doc, analyzer, axes, grid_stable: np.ndarray, jobs=1, executor=None,
               grid_valid: np.ndarray | None = None) -> list[np.ndarray]:
    """Per axis k: the points (M, n_axes) where stability changes along axis k, refined by
    bisection on axis k's value; other coordinates are those of the grid line."""
    mesh = np.meshgrid(*[a.values for a in axes], indexing="ij")
    out = []
    for k, axis in enumerate(axes):
        if len(axis.values) < 2:
            out.append(np.zeros((0, len(axes))))
            continue
        s = np.moveaxis(grid_stable, k, -1)
        ok = np.moveaxis(grid_valid, k, -1) if grid_valid is not None else np.ones_like(s)
        # an edge of the valid input (e.g. a force reaching 0) is not a stability boundary
        change = (s[..., 1:] != s[..., :-1]) & ok[..., 1:] & ok[..., :-1]
        idx = np.argwhere(change)
        if idx.size == 0:
            out.append(np.zeros((0, len(axes))))
            continue
        coords = np.stack([np.moveaxis(m, k, -1) for m in mesh], axis=-1)  # (..., n_k, n_axes)
        line, step = tuple(idx[:, :-1].T), idx[:, -1]
        lo, hi = coords[line + (step,)], coords[line + (step + 1,)]
        lo_stable = s[line + (step,)]
        a, b = lo[:, k].copy(), hi[:, k].copy()
        for _ in range(BISECTION_STEPS):
            mid = 0.5 * (a + b)
            pts = lo.copy()
            pts[:, k] = mid
            figs, _ = evaluate(spec, doc, analyzer, axes, pts, jobs=jobs, executor=executor)
            same = figs.stable == lo_stable
            a = np.where(same, mid, a)
            b = np.where(same, b, mid)
            if np.all(np.abs(b - a) <= 1e-12 * np.maximum(np.abs(a), np.abs(b)) + 1e-300):
                break
        result = lo.copy()
        result[:, k] = 0.5 * (a + b)
        out.append(result)
    return out


# --- the whole sweep -------------------------------------------------------------------------

def point_counts(figs: SweepFigures, shown: int = 3) -> dict:
    """How many points are stable, unstable, marginal (undecided), invalid (rejected input) and
    failed (numerical breakdown), and the first distinct messages of the invalid/failed ones.

    >>> f = SweepFigures(verdict=np.array(["stable", "unstable", "invalid", "not guaranteed"]),
    ...                  stable=np.array([True, False, False, False]), margin=np.zeros(4),
    ...                  messages=np.array(["", "", "kappa: must be > 0", ""]))
    >>> c = point_counts(f); (c["n_stable"], c["n_unstable"], c["n_marginal"], c["n_invalid"], c["invalid_messages"])
    (1, 1, 1, 1, 'kappa: must be > 0')
    """
    verdict = np.asarray(figs.verdict, dtype=str)
    invalid, failed = verdict == "invalid", verdict == "failed"
    stable = np.asarray(figs.stable, bool) & ~invalid & ~failed
    unstable = np.char.startswith(verdict, "unstable") & ~stable
    marginal = ~(stable | unstable | invalid | failed)
    msgs = np.asarray(figs.messages if figs.messages is not None else np.full(verdict.shape, ""), dtype=str)
    first = list(dict.fromkeys(m for m in msgs[invalid | failed] if m))[:shown]
    return {"n_stable": int(stable.sum()), "n_unstable": int(unstable.sum()), "n_marginal": int(marginal.sum()),
            "n_invalid": int(invalid.sum()), "n_failed": int(failed.sum()), "invalid_messages": " | ".join(first)}


def run_sweep(spec: GraspSpec, axes: list[Axis], analyzers: tuple[str, ...] = (), jobs: int = 1,
              executor=None, locate_boundary: bool = True) -> Group:
    """Evaluate the grid for each analyzer and return the result tree (root without provenance)."""
    from graspcli.pipeline import selected_analyses

    doc = parse_yaml(spec.text, spec.source)
    names = list(selected_analyses(spec, analyzers))
    grid_shape = tuple(len(a.values) for a in axes)
    mesh = np.meshgrid(*[a.values for a in axes], indexing="ij")
    points = np.stack([m.ravel() for m in mesh], axis=-1)
    root = Group(attrs={"graspcli_version": __version__, "format_version": FORMAT_VERSION,
                        "name": spec.name, "kind": "sweep", "spec_sha256": spec.sha256})
    root.group("spec", "the spec as read", sha256=spec.sha256).add("text", np.array(spec.text), "", "YAML text")
    sweep = root.group("sweep", f"grid of {points.shape[0]} points over {len(axes)} field(s)",
                       n_points=int(points.shape[0]), grid_shape=str(grid_shape))
    ax_group = sweep.group("axes", "the varied fields, in grid-axis order")
    for k, axis in enumerate(axes):
        ax_group.add(f"{k}", axis.values, axis.units, f"{axis.path} ({', '.join(axis.targets)})")
    for name in names:
        figs, vectorized = evaluate(spec, doc, name, axes, points, jobs=jobs, executor=executor)
        g = sweep.group(name, f"the {name} analyzer at every grid point", vectorized=vectorized,
                        stable_fraction=float(np.mean(figs.stable)), **point_counts(figs))
        g.add("verdict", figs.verdict.reshape(grid_shape), "", "verdict per point")
        g.add("stable", figs.stable.reshape(grid_shape), "", "stable per point")
        g.add("margin", figs.margin.reshape(grid_shape), figs.margin_units or "mixed",
              f"{figs.margin_name} per point (> 0 where stable)")
        if figs.messages is not None and np.any(figs.messages != ""):
            g.add("message", figs.messages.reshape(grid_shape), "", "why a point is invalid or failed")
        if figs.deciding is not None:
            g.add("deciding", figs.deciding.reshape(grid_shape), "", "the condition that decides the verdict per point")
        if figs.eigenvalues is not None:
            g.add("eigenvalues", figs.eigenvalues.reshape(grid_shape + figs.eigenvalues.shape[-1:]),
                  figs.eigen_units or "mixed", "eigenvalues per point (last axis)")
        if locate_boundary:
            valid = ~np.isin(figs.verdict, ("invalid", "failed")).reshape(grid_shape)
            found = boundaries(spec, doc, name, axes, figs.stable.reshape(grid_shape), jobs=jobs, executor=executor,
                               grid_valid=valid)
            bg = g.group("boundary", "points where stability changes, refined by bisection along each axis")
            texts = []
            for k, pts in enumerate(found):
                bg.add(f"axis_{k}", pts, np.array([a.units for a in axes] * len(pts)).reshape(pts.shape)
                       if len(pts) else "", f"along {axes[k].path}: rows are grid lines, columns the axes",
                       labels=(None, tuple(a.path for a in axes)))
                if len(pts):
                    vals = np.unique(np.array([float(f"{v:.6g}") for v in pts[:, k]]))
                    shown = ", ".join(f"{v:.6g}" for v in vals[:6]) + (" …" if len(vals) > 6 else "")
                    texts.append(f"{axes[k].path} = {shown} {axes[k].units}".strip())
            g.attrs["boundary"] = "; ".join(texts) if texts else "none within the grid"
    for name in names:
        add_coordinates(sweep[name], axes)
    return root


# --- files other tools open --------------------------------------------------------------------

def dimension_names(axes: list[Axis]) -> list[str]:
    """One name per axis for files: the varied field's own name (``kappa_object``), or the
    whole path made a word (``fingers_0_contact_kappa_object``) when two axes share it."""
    short = [re.sub(r"\[[^\]]*\]", "", a.path).rsplit(".", 1)[-1] for a in axes]
    if len(set(short)) == len(short):
        return short
    return [re.sub(r"\W+", "_", a.path.replace("[*]", "")).strip("_") for a in axes]


def add_coordinates(group: Group, axes: list[Axis]) -> None:
    """Give one analyzer's per-point arrays coordinates: the axis values (with units) as
    1-D arrays named by :func:`dimension_names`, first in the group, and ``eigenvalue``
    (1..k) for the last axis of ``eigenvalues``. In HDF5 they become dimension scales, so
    ``xarray.open_dataset(file, engine="h5netcdf", group="sweep/<analyzer>")`` has the
    varied fields as named dimensions."""
    from graspcli.results import Array

    grid_shape = tuple(len(a.values) for a in axes)
    names = [n if n not in group.children else f"{n}_field" for n in dimension_names(axes)]
    coords: dict = {n: Array(a.values, a.units, f"{a.path} ({', '.join(a.targets)})")
                    for n, a in zip(names, axes)}
    eig = group.children.get("eigenvalues")
    if isinstance(eig, Array) and eig.data.shape[:-1] == grid_shape:
        coords["eigenvalue"] = Array(np.arange(1, eig.data.shape[-1] + 1), "", "eigenvalue number (last axis)")
    for child in group.children.values():
        if isinstance(child, Array) and child.data.shape[:len(grid_shape)] == grid_shape:
            extra = child.data.ndim - len(grid_shape)
            if extra == 0:
                child.dims = tuple(names)
            elif child is eig and extra == 1:
                child.dims = tuple(names) + ("eigenvalue",)
    group.children = {**coords, **group.children}


def unit_kind(concrete: str) -> str | None:
    """"angle" or "length" when a field may carry that unit (its values then parse as such)."""
    return _unit_kind(concrete)


def hook_figures(spec: GraspSpec, analyzer: str, axes: list[Axis], points: np.ndarray) -> SweepFigures | None:
    """The analyzer's vectorized figures at ``points`` (schema bounds applied, as in
    :func:`evaluate`), or None when it has no hook or the hook does not take these fields."""
    from graspcli.analyzers import ANALYZERS

    hook = getattr(ANALYZERS[analyzer], "sweep", None)
    if hook is None:
        return None
    options = dict(spec.analyses.get(analyzer, {}))
    parts = []
    for start in range(0, len(points), CHUNK):
        overrides = _overrides(axes, points[start:start + CHUNK])
        got = hook(spec, options, overrides)
        if got is None:
            return None
        parts.append(_with_schema_bounds(got, overrides, spec))
    return _concat(parts)
