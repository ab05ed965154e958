"""Result trees that are tables, as tidy CSV: one row per point, for pandas and spreadsheets.

Two kinds of result are tables:

* a **sweep** (``graspcli sweep``): one row per grid point and analyzer. Columns: one per
  varied field (named as the file's dimensions, :func:`graspcli.sweep.dimension_names`) and
  ``<field>_units``; ``analyzer``, ``verdict``, ``stable``, ``margin``, ``margin_units``,
  ``message`` (why a point is invalid or failed; empty otherwise); ``eigenvalue_1`` …
  ``eigenvalue_K`` (``_re``/``_im`` pairs for complex ones; empty where an analyzer has
  fewer) and ``eigenvalue_units``;
* a **batch summary** (``summary.h5``): its rows as in ``summary.csv``; a column with units
  is followed by ``<column>_units``.

Numbers are written with ``repr`` precision, non-finite ones as ``nan``, ``inf``, ``-inf``
(pandas reads all three as floats), booleans as ``true``/``false``. Other results (an
analysis) are trees, not tables: :class:`NotATable`.
"""

from __future__ import annotations

import csv
import io
import math

import numpy as np

from graspcli.results import Array, Group, units_text

__all__ = ["result_to_csv", "NotATable"]


class NotATable(ValueError):
    """The result is a tree (an analysis), not a table (a sweep or a batch summary)."""


def result_to_csv(root: Group) -> str:
    """The table ``root`` holds as CSV text (header first, ``\\n`` line ends)."""
    kind = root.attrs.get("kind")
    if kind == "sweep" and isinstance(root.children.get("sweep"), Group):
        header, rows = _sweep_rows(root["sweep"])
    elif kind == "batch-summary" and isinstance(root.children.get("summary"), Group):
        header, rows = _summary_rows(root)
    else:
        raise NotATable("CSV holds tables: sweep results and batch summaries; an analysis is a tree "
                        "(use -o OUT.h5 or --format json)")
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(header)
    writer.writerows(rows)
    return buf.getvalue()


def _sweep_rows(sweep: Group) -> tuple[list[str], list[list[str]]]:
    axes = [a for a in sweep["axes"].children.values() if isinstance(a, Array)]
    groups = {n: g for n, g in sweep.children.items() if n != "axes" and isinstance(g, Group)}
    names = _axis_names(groups, axes)
    grid_shape = tuple(a.data.size for a in axes)
    mesh = [m.ravel() for m in np.meshgrid(*[a.data for a in axes], indexing="ij")]
    n_points = int(np.prod(grid_shape)) if grid_shape else 1

    def eig_of(g: Group):
        e = g.children.get("eigenvalues")
        return np.asarray(e.data).reshape(n_points, -1) if isinstance(e, Array) else None

    eigs = {n: eig_of(g) for n, g in groups.items()}
    k_max = max((e.shape[1] for e in eigs.values() if e is not None), default=0)
    complex_eig = any(e is not None and e.dtype.kind == "c" for e in eigs.values())
    eig_cols = ([f"eigenvalue_{k + 1}_{p}" for k in range(k_max) for p in ("re", "im")] if complex_eig
                else [f"eigenvalue_{k + 1}" for k in range(k_max)])
    header = [c for n in names for c in (n, f"{n}_units")]
    header += ["analyzer", "verdict", "stable", "margin", "margin_units", "message"] + eig_cols
    header += ["eigenvalue_units"] if k_max else []
    rows = []
    for analyzer, g in groups.items():
        def column(name: str, default=""):
            a = g.children.get(name)
            return np.asarray(a.data).reshape(n_points) if isinstance(a, Array) else np.full(n_points, default)

        verdict, stable, margin, message = column("verdict"), column("stable"), column("margin", math.nan), \
            column("message")
        margin_units = units_text(g["margin"].units) if "margin" in g else ""
        eig = eigs[analyzer]
        eig_units = units_text(g["eigenvalues"].units) if eig is not None else ""
        for i in range(n_points):
            row = [c for m, a in zip(mesh, axes) for c in (_value(m[i]), units_text(a.units))]
            row += [analyzer, str(verdict[i]), _value(stable[i]), _value(margin[i]), margin_units, str(message[i])]
            values = list(eig[i]) if eig is not None else []
            cells = []
            for k in range(k_max):
                v = values[k] if k < len(values) else None
                if complex_eig:
                    cells += ["", ""] if v is None else [_value(complex(v).real), _value(complex(v).imag)]
                else:
                    cells.append("" if v is None else _value(v))
            row += cells + ([eig_units] if k_max else [])
            rows.append(row)
    return header, rows


def _axis_names(groups: dict, axes: list[Array]) -> list[str]:
    """The axes' dimension names as the analyzer groups' coordinates carry them; the axis
    numbers when no group has them (a sweep written by an earlier version)."""
    for g in groups.values():
        for child in g.children.values():
            if isinstance(child, Array) and child.dims is not None and len(child.dims) >= len(axes):
                return [str(d) for d in child.dims[:len(axes)]]
    return [f"axis_{k}" for k in range(len(axes))]


def _summary_rows(root: Group) -> tuple[list[str], list[list[str]]]:
    summary = root["summary"]
    prov = root.children.get("provenance")
    columns: list[tuple[str, np.ndarray]] = []

    def take(name: str, array: Array) -> None:
        columns.append((name, np.asarray(array.data)))
        if not isinstance(array.units, str) or array.units:
            units = np.broadcast_to(np.asarray(array.units, dtype=str), array.data.shape)
            columns.append((f"{name}_units", units))

    arrays = {n: a for n, a in summary.children.items() if isinstance(a, Array) and a.data.ndim == 1}
    n_rows = len(next(iter(arrays.values())).data) if arrays else 0
    extra = {n: a for n, a in (prov.children.items() if isinstance(prov, Group) else ())
             if isinstance(a, Array) and a.data.shape == (n_rows,)}
    if "spec" in extra:
        take("spec", extra.pop("spec"))
    for name, array in arrays.items():
        take(name, array)
    for name, array in extra.items():
        take(name, array)
    header = [n for n, _ in columns]
    rows = [[_value(col[i]) for _, col in columns] for i in range(n_rows)]
    return header, rows


def _value(v: object) -> str:
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else ("nan" if math.isnan(v) else ("inf" if v > 0 else "-inf"))
    return str(v)
