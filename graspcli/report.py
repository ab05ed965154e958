"""The human-readable report of a result tree, laid out as rich lays it out (graspcli.layout).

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

Every analyzer section opens with one line (:func:`headline`): the verdict, the reason in
words and the stability margin with its units. Undecided verdicts ("not guaranteed",
"marginal", "borderline") are explained beside it: which eigenvalue lies within which
tolerance of zero. Tables are laid out for the console's width: units go into the header
when they are uniform per column or row, into each cell when that still fits, else into a
small legend of unit blocks beneath the table; short vectors print on one line; a section
title that does not fit the rule is written out on its own line, never cut.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Union

import numpy as np

from graspcli.layout import Padding, PlainConsole, Rule, Stack, Table, Text, cell_len
from graspcli.layout import Renderable as RenderableType
from graspcli.results import Array, Group, units_text

if TYPE_CHECKING:
    from rich.console import Console

# The report is built of graspcli.layout's records, rich's renderables in waiting: a rich console
# prints them as rich's own, and a PlainConsole (output that is not a terminal) writes the usual
# layouts as the same plain text without loading rich.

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


def render_report(root: Group, console: Console | PlainConsole) -> None:
    """Print the report of the result tree ``root`` on ``console`` (every array)."""
    width = console.width
    for renderable in _header(root):
        console.print(renderable)
    for renderable in _children(root, width, top=True):
        console.print(renderable)


def render_summary(root: Group, console: Console | PlainConsole) -> None:
    """Print the short report: per analyzer its headline (verdict, reason, margin), the attrs
    it names in ``summary_attrs``, the arrays it names in its ``summary`` attribute
    (comma-separated paths), and one row per member of each group it names in
    ``summary_tables`` (e.g. one row per finger with its condition verdicts)."""
    if root.attrs.get("kind") == "optimization" and isinstance(root.children.get("optimize"), Group):
        from graspcli.optimize_report import render_optimization

        render_optimization(root, console.rich() if isinstance(console, PlainConsole) else console, analyses=True)
        return
    width = console.width
    for renderable in _header(root):
        console.print(renderable)
    if root.attrs.get("kind") == "sweep" and isinstance(root.children.get("sweep"), Group):
        for renderable in _sweep_summary(root["sweep"]):
            console.print(renderable)
        return
    tables = root.attrs.get("kind") in ("batch", "batch-summary")  # a batch's index and summary: one table each
    for name, child in root.children.items():
        if name in SKIPPED or not isinstance(child, Group):
            continue
        console.print(Text())
        for renderable in _section_title(name, child.description, width):
            console.print(renderable)
        for renderable in [_column_table(child)] if tables else _summary_body(child, width):
            console.print(renderable)
    if tables:
        return
    console.print(Text())
    console.print(Text("More: --detail (every matrix); -o OUT.h5 or --format json (all, with units).",
                       style="dim"))


def render_brief(root: Group, console: Console | PlainConsole, source: str = "") -> None:
    """One line per analyzer, tab-separated, for scripts: source (the spec's name when not
    given), analyzer, verdict, margin (full precision, ``nan`` when absent), margin units,
    reason."""
    source = source or str(root.attrs.get("name", ""))
    for name, child in root.children.items():
        if name in SKIPPED or not isinstance(child, Group) or "verdict" not in child.attrs:
            continue
        margin, units = _margin(child)
        reason = _reason(child) or ""
        number = "nan" if margin is None else repr(float(margin))
        fields = [source, name, _fmt(child.attrs["verdict"]), number, units, reason]
        # straight to the file: rich would expand the tabs to spaces
        console.file.write("\t".join(f.replace("\t", " ").replace("\n", " ") for f in fields) + "\n")
    console.file.flush()


# --- the headline ------------------------------------------------------------------------

#: Coordinate labels that name rotations (the rest are translations).
_ROTATIONS = ("ζ", "roll", "pitch", "yaw", "φ", "θ", "phi", "theta")


def headline(group: Group) -> str:
    """The section's first line: ``verdict: V — reason; margin M units (name)``.

    The reason is the group's ``reason`` attr (or ``verdict_reason``); without either it is
    the smallest stored eigenvalue and the coordinate its eigenvector points along. The
    margin is appended unless the reason already quotes its number.
    """
    attrs = group.attrs
    verdict = _fmt(attrs.get("verdict", ""))
    parts = [f"verdict: {verdict}"]
    reason = _reason(group)
    margin, units = _margin(group)
    if reason:
        # a reason that starts with the verdict ("unstable: ...") need not repeat it
        for prefix in (verdict + ":", verdict + " —", verdict + ","):
            if reason.lower().startswith(prefix.lower()):
                reason = reason[len(prefix):].strip()
        parts.append(f" — {reason}")
    if margin is not None and not (reason and _quotes(reason, margin)):
        name = attrs.get("margin_name", "")
        parts.append(("; " if reason else " — ") + f"margin {eng(margin)}{' ' + units if units else ''}"
                     + (f" ({name})" if name else ""))
    return "".join(parts)


def undecided_note(group: Group) -> str:
    """Why an undecided verdict is undecided: which eigenvalues lie within which tolerance
    of zero, e.g. ``λ2 = 0, λ3 = 1.2e-10 lie within ±3.1e-6 (eigen_rtol · max |λ|) of zero``;
    empty when the verdict is decided or the group stores no such tolerance.

    Two records are read: ``eigen_tolerance`` with the ``eigenvalues`` it was applied to (the
    planar definiteness test), and ``stability_tolerance`` with ``max_real_part`` (the
    contact-dynamics spectrum). Other analyzers say why in their ``reason``.
    """
    attrs = group.attrs
    verdict = str(attrs.get("verdict", "")).strip().lower()
    if not verdict or verdict.startswith(("stable", "unstable", "asymptotically stable")):
        return ""
    if "stability_tolerance" in attrs and "max_real_part" in attrs:
        return (f"{verdict}: the largest real part of the remaining eigenvalues, max Re λ = "
                f"{eng(float(attrs['max_real_part']))} 1/s, lies within ±{eng(float(attrs['stability_tolerance']))} "
                "1/s (stability_tolerance = stability_rtol · max |λ|) of zero")
    if "eigen_tolerance" not in attrs:
        return ""
    tol = float(attrs["eigen_tolerance"])
    for path, array, _ in _eigenvalue_arrays(group):
        lam = np.asarray(array.data)
        if lam.ndim != 1 or lam.dtype.kind != "f":
            continue
        near = np.flatnonzero(np.abs(lam) <= tol)
        if near.size == 0:
            continue
        labels = _axis_labels(array, 0, lam.size)
        which = ", ".join(f"{labels[k]} = {eng(lam[k])}" for k in near)
        verb = "lies" if near.size == 1 else "lie"
        return (f"{verdict}: {which} ({path}) {verb} within ±{eng(tol)} (eigen_tolerance = eigen_rtol · max |λ|) "
                "of zero, too close to decide definiteness at this precision")
    return ""


def _reason(group: Group) -> str:
    for key in ("reason", "verdict_reason"):
        if group.attrs.get(key):
            return str(group.attrs[key])
    found = _eigen_direction(group)
    if found is None:
        return ""
    value, label, kind, units = found
    return f"stiffness {eng(value)}{' ' + units if units else ''} along {label}" + (f" ({kind})" if kind else "")


def _margin(group: Group) -> tuple[float | None, str]:
    """The margin and its units; mixed units resolved by the coordinate its eigenvector
    points along (translation N/m, rotation N·m/rad) when the eigenvalue is stored."""
    value = group.attrs.get("margin")
    if value is None:
        return None, ""
    units = str(group.attrs.get("margin_units", ""))
    if units.startswith("mixed"):
        found = _eigen_direction(group)
        if found is not None and found[3]:
            units = found[3]
    return float(value), units


def _quotes(reason: str, value: float) -> bool:
    """Whether ``reason`` already states ``value`` (to 3 or 4 digits, or 6 as %g writes it)."""
    candidates = {eng(value), eng(value, 3), f"{value:.6g}", f"{value:.4g}", f"{value:.3g}"}
    candidates |= {c.replace("-", "−") for c in candidates}
    return any(c in reason for c in candidates)


def _eigenvalue_arrays(group: Group) -> list[tuple[str, Array, Union[Array, None]]]:
    """Every ``eigenvalues`` array in ``group`` (depth first, shallowest first) with its
    sibling ``eigenvectors`` when there is one."""
    out = []
    for path, node in group.walk():
        if isinstance(node, Group):
            for name, child in node.children.items():
                if name == "eigenvalues" and isinstance(child, Array):
                    vectors = node.children.get("eigenvectors")
                    out.append(((path.strip("/") + "/" if path != "/" else "") + name, child,
                                vectors if isinstance(vectors, Array) else None, path.count("/")))
    out.sort(key=lambda item: item[3] if item[0] != "eigenvalues" else -1)
    return [item[:3] for item in out]


def _eigen_direction(group: Group) -> tuple[float, str, str, str] | None:
    """(value, coordinate, "translation"|"rotation"|"", units) of the stored eigenvalue equal
    to the group's margin (else the smallest), from its eigenvector's largest component.
    Display only: picks stored numbers, computes nothing new."""
    margin = group.attrs.get("margin")
    for _, values, vectors in _eigenvalue_arrays(group):
        lam = np.asarray(values.data)
        if vectors is None or lam.ndim != 1 or lam.dtype.kind != "f" or lam.size == 0:
            continue
        V = np.asarray(vectors.data)
        if V.ndim != 2 or V.shape[1] != lam.size or not np.all(np.isfinite(lam)):
            continue
        k = int(np.argmin(lam))
        if margin is not None:
            close = np.flatnonzero(np.isclose(lam, float(margin), rtol=1e-9, atol=0))
            if close.size == 0:
                continue
            k = int(close[0])
        i = int(np.argmax(np.abs(V[:, k])))
        label = _axis_labels(vectors, 0, V.shape[0])[i]
        return float(lam[k]), label, _coordinate_kind(label), _direction_units(group, vectors, label, i)
    return None


def _coordinate_kind(label: str) -> str:
    if label.startswith(_ROTATIONS):
        return "rotation"
    if label[:1] in ("x", "y", "z"):
        return "translation"
    return ""


def _direction_units(group: Group, vectors: Array, label: str, i: int) -> str:
    """Units of a stiffness along coordinate ``i``: the diagonal entry of a square matrix
    beside the eigenvectors over the same coordinates, else by the coordinate's kind."""
    for _, node in group.walk():
        if not isinstance(node, Group) or not any(c is vectors for c in node.children.values()):
            continue
        for child in node.children.values():
            if (isinstance(child, Array) and child is not vectors and child.data.ndim == 2
                    and child.data.shape == (vectors.data.shape[0],) * 2
                    and not isinstance(child.units, str) and child.labels is not None
                    and child.labels[0] == vectors.labels[0]):
                return str(child.units[i, i])
    kind = _coordinate_kind(label)
    return {"translation": "N/m", "rotation": "N·m/rad"}.get(kind, "")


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


def _summary_body(group: Group, width: int) -> list[RenderableType]:
    attrs = group.attrs
    if not any(key in attrs for key in ("summary", "summary_attrs", "summary_tables")):
        return _body(group, width)  # a group that names nothing to summarise is shown whole
    out: list[RenderableType] = _verdict_lines(group)
    keys = [k.strip() for k in str(attrs.get("summary_attrs", "")).split(",") if k.strip()]
    shown = {k: attrs[k] for k in keys if k in attrs and not (k == "verdict_reason" and "reason" not in attrs)}
    if shown:
        out.extend(_attr_lines(shown, width))
    paths = [p.strip() for p in str(attrs.get("summary", "")).split(",") if p.strip()]
    blocks: list[RenderableType] = []
    for path in paths:
        if path not in group or not isinstance(group[path], Array):
            continue
        array = group[path]
        label = path.split("/", 1)[-1]
        parent = path.rsplit("/", 1)[0] if "/" in path else ""
        vectors_path = (parent + "/" if parent else "") + "eigenvectors"
        values_path = path[:-len("eigenvectors")] + "eigenvalues"
        if path.endswith("eigenvectors") and values_path in paths and _mergeable(group[values_path], array) \
                and _eigen_table("", group[values_path], array, group, width) is not None:
            continue  # shown with its eigenvalues
        merged = None
        if path.endswith("eigenvalues") and vectors_path in paths and _mergeable(array, group[vectors_path]):
            merged = _eigen_table(label, array, group[vectors_path], group, width)
        if merged is not None:
            blocks.append(merged)
        else:
            blocks.append(_array(label, array, width, fit=True))
    # one-line vectors are kept together; tables get a blank line before them
    for block in blocks:
        if not isinstance(block, Text):
            out.append(Text())
        out.append(block)
    for path in (p.strip() for p in str(attrs.get("summary_tables", "")).split(",")):
        if path and path in group and isinstance(group[path], Group):
            out.append(Text())
            out.append(_members_table(path, group[path]))
    return out


def _column_table(group: Group) -> RenderableType:
    """A group of equal-length 1-D arrays (a batch's index or summary) as one table, a column
    per array (sha256 columns left out: they are for scripts), a row per entry."""
    columns = [(n, a) for n, a in group.children.items()
               if isinstance(a, Array) and a.data.ndim == 1 and "sha256" not in n]
    if not columns or len({len(a.data) for _, a in columns}) != 1:
        return Stack(*_body(group, 80))
    table = _table()
    for n, a in columns:
        units = units_text(a.units)
        table.add_column(Text(f"{n} ({units})" if units and units != "mixed" else n),
                         justify="right" if a.data.dtype.kind in "iufc" else "left")
    for i in range(len(columns[0][1].data)):
        cells = []
        for n, a in columns:
            v = a.data[i]
            text = _fmt(v.item() if isinstance(v, np.generic) else v)
            cells.append(Text(text, style=_verdict_colour(text) if n.endswith("verdict") else ""))
        table.add_row(*cells)
    return table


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


def _section_title(name: str, description: str, width: int) -> list[RenderableType]:
    """A rule with ``name — description``; when that does not fit, the rule carries the name
    and the description follows on its own (wrapped) line."""
    heading = _heading(name, description)
    if cell_len(heading.plain) + 6 <= width or not description:
        return [Rule(heading, style="bold")]
    return [Rule(Text(name, style="bold"), style="bold"), Text(description, style="dim")]


def _verdict_lines(group: Group) -> list[RenderableType]:
    """The headline (verdict coloured), and the note explaining an undecided verdict."""
    if "verdict" not in group.attrs:
        return []
    verdict = _fmt(group.attrs["verdict"])
    rest = headline(group)[len(f"verdict: {verdict}"):]
    out: list[RenderableType] = [Text.assemble(("verdict: ", "bold"), (verdict, f"bold {_verdict_colour(verdict)}"),
                                               rest)]
    note = undecided_note(group)
    if note:
        out.append(Text(note, style="yellow"))
    return out


def _attr_lines(attrs: dict, width: int) -> list[RenderableType]:
    """Short attrs packed ``key=value`` side by side, long ones in a two-column grid."""
    short, long = [], {}
    for key, value in attrs.items():
        text = _fmt(value)
        (short.append((key, value, text)) if len(key) + len(text) + 2 <= 40 else long.__setitem__(key, value))
    out: list[RenderableType] = []
    line = Text()
    for key, value, text in short:
        piece_len = len(key) + 1 + len(text)
        if line.plain and cell_len(line.plain) + 2 + piece_len > width:
            out.append(line)
            line = Text()
        if line.plain:
            line.append("  ")
        style = _verdict_colour(text) if key.endswith("verdict") and isinstance(value, str) else ""
        line.append(key, style="cyan")
        line.append("=")
        line.append(text, style=style)
    if line.plain:
        out.append(line)
    if long:
        out.append(_attr_grid(long))
    return out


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


def _children(group: Group, width: int, top: bool = False) -> list[RenderableType]:
    """The children of ``group`` in order; consecutive 0-d arrays share one table, and
    eigenvalues are shown with their eigenvectors."""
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
    values, vectors = group.children.get("eigenvalues"), group.children.get("eigenvectors")
    merged = (_eigen_table("eigenvalues", values, vectors, group, width)
              if isinstance(values, Array) and isinstance(vectors, Array) and _mergeable(values, vectors) else None)
    for name, child in items:
        if top and name in SKIPPED:
            continue
        if merged is not None and name == "eigenvectors":
            continue
        if isinstance(child, Array) and np.ndim(child.data) == 0:
            scalars.append((name, child))
            continue
        flush()
        out.append(Text())  # a blank line between blocks keeps tables apart
        if merged is not None and name == "eigenvalues":
            out.append(merged)
        elif isinstance(child, Array):
            out.append(_array(name, child, width))
        elif top:
            out.extend(_section_title(name, child.description, width))
            out.extend(_body(child, width))
        else:
            out.append(_heading(name, child.description))
            out.append(Padding(Stack(*_body(child, width - _INDENT)), (0, 0, 0, _INDENT), expand=False))
    flush()
    return out


def _body(group: Group, width: int) -> list[RenderableType]:
    out: list[RenderableType] = _verdict_lines(group)
    attrs = {k: v for k, v in group.attrs.items() if k != "verdict"}
    if attrs:
        out.append(_attr_grid(attrs))
    out.extend(_children(group, width))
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


class _Table(Table):
    """A table whose cells fold rather than lose digits to an ellipsis when space is short."""

    def add_column(self, *args, **kwargs) -> None:
        kwargs.setdefault("overflow", "fold")
        super().add_column(*args, **kwargs)


def _table() -> Table:
    # no rule under the header: a line saved per table, and the header is bold on a terminal
    return _Table(box=None, show_edge=False, pad_edge=False, header_style="bold")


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


#: 1-D arrays up to this length print on one line (``x=0 N, y=1.2 N, ζ=0 N·m``).
INLINE_MAX = 6


def _array(name: str, array: Array, width: int = 80, fit: bool = False) -> RenderableType:
    """An array as a table, one line (short vectors) or a summary line (large ones). ``fit``
    (the short report): a one-line vector drops its description rather than wrap."""
    data = array.data
    if data.size == 0:
        return _line(name, array, f": empty, shape {data.shape}")
    if data.ndim > 2 or max(data.shape) > MAX_SIDE:
        return _line(name, array, f": {_summary(data)}")
    layout, units = _units_layout(array.units, data.shape)
    if data.ndim == 1 and data.size <= INLINE_MAX and data.dtype.kind != "U":
        line = _inline(name, array, layout, units)
        if fit and cell_len(line.plain) > width and array.description:
            line = _inline(name, Array(array.data, array.units, "", array.labels), layout, units)
        return line
    justify = "left" if data.dtype.kind == "U" else "right"
    table = _table()
    shown = _chopped(data)
    legend = None
    if data.ndim == 1:
        table.add_column(Text("#"), style="dim", justify="right")
        table.add_column(Text("value"), justify=justify)
        if layout != "all":
            table.add_column(Text("units"))
        row_names = _axis_labels(array, 0, data.shape[0])
        for i, value in enumerate(shown):
            row = [Text(row_names[i]), Text(_cell(value, units if layout == "all" else units[i]))]
            if layout != "all":
                row.append(Text(str(units[i])))
            table.add_row(*row)
    else:
        rows, cols = data.shape
        row_names = _axis_labels(array, 0, rows)
        col_names = _axis_labels(array, 1, cols)

        def unit(i: int, j: int) -> str:
            if layout == "all":
                return str(units)
            return str(units[j] if layout == "col" else units[i] if layout == "row" else units[i][j])

        cells = [[_cell(shown[i, j], unit(i, j)) for j in range(cols)] for i in range(rows)]
        in_cells = layout == "entry"
        if in_cells:
            with_units = [[c + (f" {units[i][j]}" if units[i][j] else "") for j, c in enumerate(r)]
                          for i, r in enumerate(cells)]
            if _table_width([row_names] + [[col_names[j]] + [r[j] for r in with_units] for j in range(cols)]) <= width:
                cells = with_units
            else:
                in_cells, legend = False, _units_legend(np.asarray(units), row_names, col_names)
        title_units = units if layout == "all" else ("by block, below" if legend is not None else "")
        # a title that would say only the name goes into the table's corner instead
        corner = name if not (title_units or array.description) else ""
        table.add_column(Text(corner, style="bold"), style="dim", justify="left" if corner else "right")
        for j in range(cols):
            header = (f"{col_names[j]} [{units[j]}]" if layout == "col" and units[j] and units[j] != "bool"
                      else col_names[j])
            table.add_column(Text(header), justify=justify)
        if layout == "row":
            table.add_column(Text("units"))
        for i in range(rows):
            row = [Text(row_names[i])] + [Text(c) for c in cells[i]]
            if layout == "row":
                row.append(Text(str(units[i])))
            table.add_row(*row)
        if corner:
            return table
    # Title above rather than as the table's title: rich wraps a title to the table width.
    title = _line(name, array, units=units if layout == "all" else ("by block, below" if legend is not None else ""))
    return Stack(title, table, legend) if legend is not None else Stack(title, table)


def _inline(name: str, array: Array, layout: str, units) -> Text:
    """``name [units]: a=1, b=2 — description`` for a short vector."""
    labels = _axis_labels(array, 0, array.data.size)
    shown = _chopped(array.data)
    text = Text(name, style="bold")
    if layout == "all" and units:
        text.append(f" [{units}]")
    text.append(": ")
    for i, value in enumerate(shown):
        entry_unit = "" if layout == "all" else str(units[i])
        text.append(", " if i else "")
        text.append(labels[i], style="cyan")
        text.append(f"={_cell(value, units if layout == 'all' else entry_unit)}"
                    + (f" {entry_unit}" if entry_unit and entry_unit != "bool" else ""))
    if array.description:
        text.append(f" — {array.description}", style="dim")
    return text


def _mergeable(values: Array, vectors: Array) -> bool:
    """Eigenvalues (real, 1-D) and eigenvectors (columns) that can share one table."""
    lam, V = np.asarray(values.data), np.asarray(vectors.data)
    return (lam.ndim == 1 and lam.dtype.kind == "f" and V.ndim == 2 and V.shape == (lam.size, lam.size)
            and 0 < lam.size <= MAX_SIDE)


def _eigen_table(name: str, values: Array, vectors: Array, group: Group, width: int) -> RenderableType | None:
    """One row per eigenvalue: its value, the coordinate its eigenvector's largest component
    is along (with that coordinate's units, for a matrix of mixed units), and the
    eigenvector's components. None when that does not fit ``width``."""
    lam, V = np.asarray(values.data), _chopped(np.asarray(vectors.data))
    labels = _axis_labels(values, 0, lam.size)
    coords = _axis_labels(vectors, 0, V.shape[0])
    mixed = isinstance(values.units, str) and values.units.startswith("mixed")
    columns = [[""] + labels, ["value"] + [_fmt(x) for x in lam]]
    if mixed:
        along = []
        for k in range(lam.size):
            i = int(np.argmax(np.abs(V[:, k])))
            u = _direction_units(group, vectors, coords[i], i)
            along.append((coords[i], u))
        with_units = ["along"] + [f"{c} ({u})" if u else c for c, u in along]
        bare = ["along"] + [c for c, _ in along]
        columns.append(with_units)
    columns += [[c] + [_fmt(v) for v in V[j]] for j, c in enumerate(coords)]
    if _table_width(columns) > width and mixed:
        columns[2] = bare
    if _table_width(columns) > width:
        return None
    table = _table()
    for j, col in enumerate(columns):
        table.add_column(Text(col[0]), style="dim" if j == 0 else "",
                         justify="left" if mixed and j == 2 else "right")
    for k in range(lam.size):
        table.add_row(*[Text(col[k + 1]) for col in columns])
    title = Text(name, style="bold")
    units = "" if mixed else units_text(values.units)
    if units:
        title.append(f" [{units}]")
    described = [d for d in (values.description, "eigenvector components by row") if d]
    title.append(" — " + "; ".join(described), style="dim")
    return Stack(title, table)


def _table_width(columns: list[list[str]]) -> int:
    """Width of a table of these columns (each a list of cell texts), 2 spaces between."""
    return sum(max(cell_len(c) for c in col) for col in columns) + 2 * (len(columns) - 1)


def _units_legend(units: np.ndarray, row_names: list[str], col_names: list[str]) -> Table:
    """The units of a matrix as blocks: rows with the same units × columns with the same units."""
    def classes(keys: list[tuple], names: list[str]) -> list[tuple[str, int]]:
        seen: dict[tuple, list[int]] = {}
        for i, key in enumerate(keys):
            seen.setdefault(key, []).append(i)
        return [(_span(names, idx), idx[0]) for idx in seen.values()]

    rows = classes([tuple(r) for r in units.tolist()], row_names)
    cols = classes([tuple(c) for c in units.T.tolist()], col_names)
    legend = _table()
    legend.add_column(Text("units"), style="dim")
    for label, _ in cols:
        legend.add_column(Text(label))
    for label, i in rows:
        legend.add_row(Text(label), *[Text(str(units[i, j])) for _, j in cols])
    return legend


def _span(names: list[str], idx: list[int]) -> str:
    if len(idx) > 2 and idx == list(range(idx[0], idx[-1] + 1)):
        return f"{names[idx[0]]}…{names[idx[-1]]}"
    return ",".join(names[i] for i in idx)


def _cell(value: object, unit: str = "") -> str:
    """One entry; a 0/1 entry whose unit is ``bool`` as false/true."""
    if unit == "bool" and isinstance(value, (float, int, np.number)) and float(value) in (0.0, 1.0):
        return "true" if float(value) else "false"
    return _fmt(value)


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

