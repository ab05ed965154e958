"""The human-readable report of a result tree, rendered with rich.

Generic over the tree, so a new analyzer needs no report code: a header (the root's name,
graspcli and format version, description, the first digits of the spec's sha256 and any
other root attrs), then one section per top-level group (``provenance`` and ``spec`` are
left out) with its attrs (``verdict`` first and coloured: green stable, red unstable,
yellow anything else), its arrays as tables or, when larger than 12 on a side or more
than 2-D, a one-line summary, and its sub-groups indented beneath it.

Numbers are in engineering notation (:func:`eng`): 4 significant digits, an exponent that
is a multiple of 3 written ``e3``, ``e-6`` and left out when 0; complex numbers as
``a+bj``; integers and booleans as they are. The same text comes out on a terminal (with
colour) and on a plain file or pipe (without).
"""

from __future__ import annotations

import math
from typing import Union

import numpy as np
from rich import box
from rich.console import Console, RenderableType
from rich.console import Group as Stack
from rich.padding import Padding
from rich.rule import Rule
from rich.table import Table
from rich.text import Text

from graspcli.results import Array, Group, units_text

__all__ = ["render_report", "eng"]

#: Arrays with a side longer than this (or more than 2 dimensions) are summarised.
MAX_SIDE = 12
#: Top-level children left out of the report (the spec shows as its sha256 only).
SKIPPED = ("provenance", "spec")
_INDENT = 2


def eng(x: Union[float, complex], digits: int = 4) -> str:
    """``x`` in engineering notation with ``digits`` significant digits.

    >>> eng(1550.0), eng(1.23e-4), eng(12.3456), eng(-2.5e-9), eng(0.0)
    ('1.550e3', '123.0e-6', '12.35', '-2.500e-9', '0')
    >>> eng(1e3 - 2.5e-3j), eng(float("nan")), eng(float("-inf"))
    ('1.000e3-2.500e-3j', 'nan', '-inf')
    """
    if digits < 1:
        raise ValueError(f"digits must be >= 1, got {digits}")
    if isinstance(x, (complex, np.complexfloating)):
        z = complex(x)
        sign = "-" if z.imag < 0 else "+"
        return f"{eng(z.real, digits)}{sign}{eng(abs(z.imag), digits)}j"
    x = float(x)
    if math.isnan(x):
        return "nan"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    if x == 0:
        return "0"
    # Let the %e formatting do the rounding, so 999.96 becomes 1.000e3 and not 1000.0.
    mantissa, exponent = f"{abs(x):.{digits - 1}e}".split("e")
    exp = int(exponent)
    exp3 = exp - exp % 3
    shift = exp - exp3
    figures = mantissa.replace(".", "").ljust(shift + 1, "0")
    whole, frac = figures[: shift + 1], figures[shift + 1 :]
    text = whole + ("." + frac if frac else "")
    return ("-" if x < 0 else "") + text + (f"e{exp3}" if exp3 else "")


def render_report(root: Group, console: Console) -> None:
    """Print the report of the result tree ``root`` on ``console``."""
    for renderable in _header(root):
        console.print(renderable)
    for renderable in _children(root, top=True):
        console.print(renderable)


def render_summary(root: Group, console: Console) -> None:
    """Print the short report: per analyzer its verdicts, the arrays it names in its
    ``summary`` attribute (comma-separated paths), and one row per member of each group it
    names in ``summary_tables`` (e.g. one row per finger with its condition verdicts)."""
    for renderable in _header(root):
        console.print(renderable)
    if root.attrs.get("kind") == "sweep" and isinstance(root.children.get("sweep"), Group):
        for renderable in _sweep_summary(root["sweep"]):
            console.print(renderable)
        return
    for name, child in root.children.items():
        if name in SKIPPED or not isinstance(child, Group):
            continue
        console.print(Text())
        console.print(Rule(_heading(name, child.description), style="bold"))
        for renderable in _summary_body(child):
            console.print(renderable)
    console.print(Text())
    console.print(Text("Every matrix with its units: -o OUT.h5 or --format json; all of them here: --detail.",
                       style="dim"))


def _sweep_summary(sweep: Group) -> list[RenderableType]:
    """The axes, then per analyzer the stable fraction and the located boundaries."""
    out: list[RenderableType] = [Text(sweep.description, style="dim")]
    axes = sweep.children.get("axes")
    table = _table()
    for col in ("axis", "field", "from", "to", "points", "units"):
        table.add_column(Text(col))
    if isinstance(axes, Group):
        for k, axis in axes.children.items():
            v = np.asarray(axis.data)
            table.add_row(k, axis.description, eng(float(v.min())), eng(float(v.max())), str(v.size),
                          units_text(axis.units))
    out.append(table)
    for name, g in sweep.children.items():
        if name == "axes" or not isinstance(g, Group):
            continue
        out.append(Text())
        out.append(Rule(Text(name, style="bold"), style="bold"))
        out.append(_point_counts(g.attrs))
        if g.attrs.get("invalid_messages"):
            out.append(Text("first messages: " + str(g.attrs["invalid_messages"]), style="dim"))
        out.append(_attr_grid({k: g.attrs[k] for k in ("boundary", "vectorized") if k in g.attrs}))
    return out


def _point_counts(attrs: dict) -> Text:
    """"points: 12 stable, 3 unstable, 1 marginal, 2 invalid, 0 failed (of 18)" (older files: the
    stable fraction)."""
    kinds = ("stable", "unstable", "marginal", "invalid", "failed")
    if not all(f"n_{k}" in attrs for k in kinds):
        frac = float(attrs.get("stable_fraction", float("nan")))
        return Text.assemble(("stable fraction: ", "bold"), f"{100 * frac:.1f} %")
    counts = {k: int(attrs[f"n_{k}"]) for k in kinds}
    parts: list = [("points: ", "bold")]
    for k in kinds:
        parts += [(f"{counts[k]} {k}", _verdict_colour(k) if counts[k] else "dim"), ", "]
    total = sum(counts.values())
    parts[-1] = f" (of {total})\n"
    frac = float(attrs.get("stable_fraction", counts["stable"] / max(total, 1)))
    parts += [("stable fraction: ", "bold"), f"{100 * frac:.1f} %"]
    return Text.assemble(*parts)


def _summary_body(group: Group) -> list[RenderableType]:
    attrs = group.attrs
    if not any(key in attrs for key in ("summary", "summary_attrs", "summary_tables")):
        return _body(group)  # a group that names nothing to summarise is shown whole
    out: list[RenderableType] = []
    if "verdict" in attrs:
        verdict = _fmt(attrs["verdict"])
        line = Text.assemble(("verdict: ", "bold"), (verdict, f"bold {_verdict_colour(verdict)}"))
        reason = str(attrs.get("reason", ""))
        if reason.startswith(verdict + ":"):
            line.append(reason[len(verdict):])
        out.append(line)
    keys = [k.strip() for k in str(attrs.get("summary_attrs", "")).split(",") if k.strip()]
    shown = {k: attrs[k] for k in keys if k in attrs}
    if shown:
        out.append(_attr_grid(shown))
    for path in (p.strip() for p in str(attrs.get("summary", "")).split(",")):
        if path and path in group and isinstance(group[path], Array):
            out.append(Text())
            out.append(_array(path.split("/", 1)[-1], group[path]))
    for path in (p.strip() for p in str(attrs.get("summary_tables", "")).split(",")):
        if path and path in group and isinstance(group[path], Group):
            out.append(Text())
            out.append(_members_table(path, group[path]))
    return out


def _members_table(name: str, group: Group) -> RenderableType:
    """One row per child group, one column per attribute they carry."""
    members = [(n, g) for n, g in group.children.items() if isinstance(g, Group)]
    keys = list(dict.fromkeys(k for _, g in members for k in g.attrs))
    table = _table()
    table.add_column(Text(name), style="cyan")
    for k in keys:
        table.add_column(Text(k))
    for n, g in members:
        cells = [Text(n)]
        for k in keys:
            v = g.attrs.get(k, "")
            text = _fmt(v)
            style = _verdict_colour(text) if k.endswith("verdict") and isinstance(v, str) else ""
            cells.append(Text(text, style=style))
        table.add_row(*cells)
    return table


# --- layout ----------------------------------------------------------------------------


def _header(root: Group) -> list[RenderableType]:
    """``name (graspcli X, format N)``, the root description, other root attrs, spec sha256."""
    out: list[RenderableType] = []
    attrs = dict(root.attrs)
    title = Text(_fmt(attrs.pop("name", "")), style="bold")
    version = attrs.pop("version", attrs.pop("graspcli_version", None))
    details = [f"graspcli {_fmt(version)}"] if version is not None else []
    if "format_version" in attrs:
        details.append(f"format {_fmt(attrs.pop('format_version'))}")
    if details:
        title.append(f"{' ' if title else ''}({', '.join(details)})")
    if title:
        out.append(title)
    if root.description:
        out.append(Text(root.description, style="dim"))
    sha = _spec_sha256(root, attrs)
    if sha:
        out.append(Text(f"spec sha256 {sha[:12]}…" if len(sha) > 12 else f"spec sha256 {sha}"))
    if attrs:
        out.append(_attr_grid(attrs))
    return out


def _spec_sha256(root: Group, attrs: dict) -> str:
    """The spec's digest, from the root attr ``spec_sha256`` (taken out of ``attrs``) or the
    attrs of a ``spec`` group."""
    sha = attrs.pop("spec_sha256", "")
    spec = root.children.get("spec")
    if not sha and isinstance(spec, Group):
        sha = next((v for k, v in spec.attrs.items() if "sha256" in k and isinstance(v, str)), "")
    return str(sha)


def _children(group: Group, top: bool = False) -> list[RenderableType]:
    """The children of ``group`` in order; consecutive 0-d arrays share one table."""
    out: list[RenderableType] = []
    scalars: list[tuple[str, Array]] = []

    def flush() -> None:
        if scalars:
            out.append(Text())
            out.append(_scalar_table(scalars))
            scalars.clear()

    items = list(group.children.items())
    if top:
        # Root-level arrays first: after a section they would read as part of it.
        items = sorted(items, key=lambda item: isinstance(item[1], Group))
    for name, child in items:
        if top and name in SKIPPED:
            continue
        if isinstance(child, Array) and np.ndim(child.data) == 0:
            scalars.append((name, child))
            continue
        flush()
        out.append(Text())  # a blank line between blocks keeps tables apart
        if isinstance(child, Array):
            out.append(_array(name, child))
        elif top:
            out.append(Rule(_heading(name, child.description), style="bold"))
            out.extend(_body(child))
        else:
            out.append(_heading(name, child.description))
            out.append(Padding(Stack(*_body(child)), (0, 0, 0, _INDENT), expand=False))
    flush()
    return out


def _body(group: Group) -> list[RenderableType]:
    out: list[RenderableType] = []
    if "verdict" in group.attrs:
        verdict = _fmt(group.attrs["verdict"])
        out.append(Text.assemble(("verdict: ", "bold"), (verdict, f"bold {_verdict_colour(verdict)}")))
    attrs = {k: v for k, v in group.attrs.items() if k != "verdict"}
    if attrs:
        out.append(_attr_grid(attrs))
    out.extend(_children(group))
    return out or [Text("(empty)", style="dim")]


def _verdict_colour(verdict: str) -> str:
    text = verdict.strip().lower()
    if text.startswith(("stable", "asymptotically stable")):
        return "green"
    if text.startswith("unstable"):
        return "red"
    return "yellow"


def _heading(name: str, description: str) -> Text:
    text = Text(name, style="bold")
    if description:
        text.append(f" — {description}", style="dim")
    return text


def _attr_grid(attrs: dict) -> Table:
    grid = Table.grid(padding=(0, 2))
    grid.add_column(style="cyan")
    grid.add_column()
    for key, value in attrs.items():
        text = _fmt(value)
        # Per-part verdicts (``U_aa_verdict``) get the verdict colours too, without the emphasis.
        style = _verdict_colour(text) if key.endswith("_verdict") and isinstance(value, str) else ""
        grid.add_row(Text(key), Text(text, style=style))
    return grid


# --- arrays ----------------------------------------------------------------------------


def _table() -> Table:
    return Table(box=box.SIMPLE_HEAD, show_edge=False, pad_edge=False)


def _scalar_table(scalars: list[tuple[str, Array]]) -> Table:
    with_units = any(units_text(a.units) for _, a in scalars)
    with_description = any(a.description for _, a in scalars)
    table = _table()
    table.add_column(Text("name"), style="cyan")
    table.add_column(Text("value"), justify="right")
    if with_units:
        table.add_column(Text("units"))
    if with_description:
        table.add_column(Text("description"), style="dim")
    for name, array in scalars:
        row = [Text(name), Text(_fmt(array.data[()]))]
        if with_units:
            row.append(Text(units_text(array.units)))
        if with_description:
            row.append(Text(array.description))
        table.add_row(*row)
    return table


def _array(name: str, array: Array) -> RenderableType:
    data = array.data
    if data.size == 0:
        return _line(name, array, f": empty, shape {data.shape}")
    if data.ndim > 2 or max(data.shape) > MAX_SIDE:
        return _line(name, array, f": {_summary(data)}")
    layout, units = _units_layout(array.units, data.shape)
    justify = "left" if data.dtype.kind == "U" else "right"
    table = _table()
    if data.ndim == 1:
        table.add_column(Text("#"), style="dim", justify="right")
        table.add_column(Text("value"), justify=justify)
        if layout != "all":
            table.add_column(Text("units"))
        row_names = _axis_labels(array, 0, data.shape[0])
        shown = _chopped(data)
        for i, value in enumerate(shown):
            row = [Text(row_names[i]), Text(_fmt(value))]
            if layout != "all":
                row.append(Text(str(units[i])))
            table.add_row(*row)
    else:
        rows, cols = data.shape
        row_names = _axis_labels(array, 0, rows)
        col_names = _axis_labels(array, 1, cols)
        shown = _chopped(data)
        table.add_column(Text(""), style="dim", justify="right")
        for j in range(cols):
            header = f"{col_names[j]} [{units[j]}]" if layout == "col" and units[j] else col_names[j]
            table.add_column(Text(header), justify=justify)
        if layout == "row":
            table.add_column(Text("units"))
        for i in range(rows):
            cells = [Text(row_names[i])]
            for j in range(cols):
                cell = _fmt(shown[i, j])
                if layout == "entry" and units[i][j]:
                    cell += f" {units[i][j]}"
                cells.append(Text(cell))
            if layout == "row":
                cells.append(Text(str(units[i])))
            table.add_row(*cells)
    # Title above rather than as the table's title: rich wraps a title to the table width.
    return Stack(_line(name, array, units=units if layout == "all" else ""), table)


def _axis_labels(array: Array, axis: int, n: int) -> list[str]:
    names = array.labels[axis] if array.labels is not None else None
    return list(names) if names is not None else [str(i) for i in range(n)]


#: Entries smaller than this fraction of an array's largest entry are shown as 0: they are
#: round-off (1e-15 relative), and printing them as numbers hides the structure of a matrix.
CHOP_RTOL = 1e-12


def _chopped(data: np.ndarray) -> np.ndarray:
    """For display only: round-off entries of a float array set to zero."""
    if data.dtype.kind not in "fc" or data.size == 0:
        return data
    finite = np.abs(data[np.isfinite(data)])
    if finite.size == 0:
        return data
    small = np.abs(data) <= CHOP_RTOL * finite.max()
    return np.where(small, 0, data)


def _units_layout(units: Union[str, np.ndarray], shape: tuple) -> tuple[str, object]:
    """Where to show units: ``("all", str)``, ``("col"|"row", list)`` or ``("entry", array)``."""
    if isinstance(units, str):
        return "all", units
    units = np.asarray(units, dtype=str)
    if units.size == 0 or np.all(units == units.flat[0]):
        return "all", str(units.flat[0]) if units.size else ""
    if len(shape) == 2:
        if np.all(units == units[0:1, :]):
            return "col", [str(u) for u in units[0]]
        if np.all(units == units[:, 0:1]):
            return "row", [str(u) for u in units[:, 0]]
    return "entry", units.tolist()


def _summary(data: np.ndarray) -> str:
    parts = [f"shape {data.shape}", str(data.dtype) if data.dtype.kind != "U" else "str"]
    kind = data.dtype.kind
    if kind == "b":
        parts.append(f"{int(np.count_nonzero(data))} true")
    elif kind in "iu":
        parts += [f"min {int(data.min())}", f"max {int(data.max())}"]
    elif kind in "fc":
        values = np.abs(data) if kind == "c" else data
        label = "|z|" if kind == "c" else ""
        nan = np.isnan(values)
        if nan.all():
            parts.append("all nan")
        else:
            finite = values[~nan]
            parts += [f"min{label} {eng(finite.min())}", f"max{label} {eng(finite.max())}"]
            if nan.any():
                parts.append(f"{int(nan.sum())} nan")
    return ", ".join(parts)


def _line(name: str, array: Array, what: str = "", units: Union[str, None] = None) -> Text:
    """``name [units]<what> — description``; ``units`` defaults to a digest of the array's."""
    text = Text(name, style="bold")
    units = units_text(array.units, limit=4) if units is None else units
    if units:
        text.append(f" [{units}]")
    text.append(what)
    if array.description:
        text.append(f" — {array.description}", style="dim")
    return text


def _fmt(value: object) -> str:
    """One value as report text: bools and ints as such, floats and complex via :func:`eng`."""
    if isinstance(value, np.ndarray):
        value = value.item() if value.ndim == 0 else value
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, (float, complex)):
        return eng(value)
    return str(value)

