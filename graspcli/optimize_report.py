"""The terminal report of ``graspcli optimize``: the objective before and after, the variables,
every changed field, the constraints at the optimum, the KKT check and the iterates.

Reads the result tree of :func:`graspcli.optimize.result_tree` and nothing else.
"""

from __future__ import annotations

import math

import numpy as np
from rich.console import Console
from rich.table import Table
from rich.text import Text

from graspcli.report import eng, render_summary
from graspcli.results import Group


def render_optimization(root: Group, console: Console, analyses: bool = False) -> None:
    """Print the optimisation report; with ``analyses`` also the analyzer's summary before and after."""
    opt = root["optimize"]
    a = opt.attrs
    figure = f"{a['analyzer']}.{a['figure']}"
    units = a.get("objective_units", "")
    console.print(Text(f"{root.attrs.get('name', '')}: {opt.description}", style="bold"))
    direction = "higher" if a["sense"] == "max" else "lower"
    console.print(Text(f"{figure} ({direction} is better): {eng(a['objective_before'], 7)} → "
                       f"{eng(a['objective_after'], 7)} {units}  (change {eng(a['improvement'], 4)})".rstrip()))
    console.print(Text(f"verdict: {a['verdict_before']} → {a['verdict_after']};  margin "
                       f"{eng(a['margin_before'])} → {eng(a['margin_after'])} {a.get('margin_units', '')}".rstrip()))
    notes = [(k[5:], v) for k, v in a.items() if k.startswith("note_")]
    for key, value in notes:
        console.print(Text(f"{key.replace('_', ' ')}: {value}", style="dim"))
    console.print(Text(f"{a['method']}, {a['n_starts']} start(s), best start {a['best_start']}"
                       f" ({'converged' if a['converged'] else 'not converged'}: {a['optimiser_message']}); "
                       f"{a['evaluations']} stacked evaluations", style="dim"))
    var = opt["variables"]
    names = var["optimum"].labels[0]
    t = _table("variable", "lower", "start", "optimum", "upper", "units", "d figure / d x")
    for i, name in enumerate(names):
        t.add_row(name, eng(var["lower"].data[i]), eng(var["start"].data[i]), eng(var["optimum"].data[i], 7),
                  eng(var["upper"].data[i]), str(var["optimum"].units[i]), eng(var["gradient"].data[i]))
    console.print(t)
    fields = opt["changed_fields"]
    t = _table("changed field", "before", "after")
    for p, b, v in zip(fields["path"].data, fields["before"].data, fields["after"].data):
        t.add_row(str(p), "—" if math.isnan(b) else f"{float(b):.12g}", "—" if math.isnan(v) else f"{float(v):.12g}")
    console.print(t)
    if "constraints" in opt.children:
        c = opt["constraints/value"]
        t = _table("constraint at the optimum (≥ 0 holds; = 0 for a surface equation)", "value", "units")
        for name, value, unit in zip(c.labels[0], c.data, np.broadcast_to(c.units, c.data.shape)):
            t.add_row(name, eng(value), str(unit))
        console.print(t)
    console.print(Text(f"KKT: active {a['kkt_active']}; stationarity residual {a['kkt_residual']:.2e} "
                       "(relative to |∇f|)"))
    if analyses:
        for key in ("before", "after"):
            console.print(Text())
            console.print(Text(f"— {key} —", style="bold"))
            render_summary(Group(attrs={"name": root.attrs.get("name", "")},
                                 children={a["analyzer"]: root[key]}), console)


def _table(*columns: str) -> Table:
    t = Table(show_edge=False, pad_edge=False, box=None, header_style="bold")
    for i, c in enumerate(columns):
        # field paths are the point of the table: wrapped, never cut to "…"
        t.add_column(c, justify="left" if i == 0 else "right", overflow="fold", no_wrap=i != 0)
    return t
