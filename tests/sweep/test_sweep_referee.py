"""Referee: the vectorized sweep (each analyzer's ``stacked_sweep`` hook over ``build_stack``)
and the point-by-point sweep (each point's spec built and analyzed) agree on every example spec,
over numeric fields drawn at random — a check a stacked builder states differently, or a swept
field a stacked core silently ignores, shows as a differing point.

For each spec in specs/*.yaml, a fixed-seed sample of its numeric leaves (at least one of each
top-level section, plus the numeric options of the analyzers it runs) is swept over four values
around the given value v — v, v/2, 3v/2 and −v (the sign flip usually breaks a check) — and a few
pairs of leaves over a 3 × 3 grid, for every analyzer the spec runs. Verdicts, stable flags and
messages must be equal exactly (nan margins where nan); margins to rtol 1e-9 (+ 1e-12); eigenvalues,
where both paths give them, to 1e-8 of each point's eigenvalue scale. The share of single-leaf cases the
hook vectorizes is pinned per analyzer. The disagreements this referee found (now fixed) stay as
their smallest cases at the end.
"""

from __future__ import annotations

import functools
import math
import random
import zlib
from dataclasses import dataclass

import numpy as np
import pytest

from graspcli import sweep as sw
from graspcli.analyzers import ANALYZERS
from graspcli.spec import load_spec
from graspcli.spec.expr import ExpressionError, parse_quantity
from graspcli.spec.load import join_path, parse_yaml
from graspcli.spec.paths import parse_path
from graspcli.spec.schema import field_schema
from tests.conftest import SPECS, analyze_message
from tests.sweep.test_sweep_gravity_spring import _axes, _grid  # axes with exact values, their grid

SPEC_FILES = sorted(p.name for p in SPECS.glob("*.yaml"))
SEED = 20261224
LEAVES = 20  # single leaves per spec (besides one per section and the analyzers' numeric options)
PAIRS = 4  # pairs of leaves swept together per spec
MARGIN_RTOL = 1e-9
MARGIN_ATOL = 1e-12  # margins ~0 at marginal points (round-off of the two paths' sums)
EIG_RTOL = 1e-8  # of each point's eigenvalue scale (the largest |eigenvalue| there)
#: today's measured share of the single-leaf cases the hook vectorizes, per analyzer, as floors
#: (the rest are swept frames, lengths of links, URDF joint values, tolerances: point by point by design)
VECTORIZED_FLOOR = {"sliding": 0.40, "rolling": 0.41, "closure": 0.32, "contact-dynamics": 0.41,
                    "gravity-spring": 0.95, "modal": 0.36}

# --- leaves -------------------------------------------------------------------------------

def _walk(node, prefix: str):
    if isinstance(node, dict):
        for key, value in node.items():
            yield from _walk(value, join_path(prefix, key) if prefix else key)
    elif isinstance(node, list):
        for i, value in enumerate(node):
            yield from _walk(value, join_path(prefix, i))
    else:
        yield prefix, node


def _number(path: str, raw) -> float | None:
    """The SI value of a numeric leaf, or None where the field is not a number a sweep varies."""
    if path == "format_version" or isinstance(raw, bool):
        return None
    types = field_schema(parse_path(path)).get("type")
    types = [types] if isinstance(types, str) else types
    if types is not None and ("number" not in types or "integer" in types):
        return None
    if types is None and not isinstance(raw, (int, float)):
        return None
    try:
        return parse_quantity(raw, sw.unit_kind(path))
    except ExpressionError:
        return None


def numeric_leaves(spec) -> dict[str, float]:
    """Concrete field path → SI value of every numeric leaf of the spec's data, and of the
    numeric options of the analyzers it runs (``analyses.closure.mu``, also where a default applies)."""
    out = {}
    for path, raw in _walk(spec.data, ""):
        v = _number(path, raw)
        if v is not None:
            out[path] = v
    for name, options in spec.analyses.items():
        for key, raw in options.items():
            path = join_path(join_path("analyses", name), key)
            if path not in out and isinstance(raw, (int, float)):
                v = _number(path, raw)
                if v is not None and math.isfinite(v):
                    out[path] = v
    return out


def sample(name: str, leaves: dict[str, float]) -> tuple[list[str], list[tuple[str, str]]]:
    """The leaves swept one at a time (one per top-level section, the analyzers' options, and
    LEAVES more at random) and PAIRS pairs swept together (one of them siblings), drawn with a
    seed fixed per spec."""
    rng = random.Random(SEED + zlib.crc32(name.encode()))
    paths = sorted(leaves)
    sections: dict[str, list[str]] = {}
    for p in paths:
        head = parse_path(p)[0]
        key = join_path(head, parse_path(p)[1]) if head == "analyses" else head
        sections.setdefault(key, []).append(p)
    chosen = []
    for key in sorted(sections):
        group = sections[key]
        chosen.extend(group if key.startswith("analyses") else [rng.choice(group)])
    rest = [p for p in paths if p not in chosen]
    chosen.extend(rng.sample(rest, min(LEAVES, len(rest))))
    # one pair of siblings (fields of one mapping or list: their checks meet at one point), the rest any two
    parent: dict[str, list[str]] = {}
    for p in paths:
        parent.setdefault(str(parse_path(p)[:-1]), []).append(p)
    siblings = [group for _, group in sorted(parent.items()) if len(group) >= 2]
    pairs = [tuple(rng.sample(rng.choice(siblings), 2))] if siblings else []
    pairs += [tuple(rng.sample(paths, 2)) for _ in range(PAIRS - len(pairs))] if len(paths) >= 2 else []
    return chosen, pairs


def around(v: float) -> list[float]:
    """Four values around v: v, v/2, 3v/2, −v (0, 0.1, 0.15, −0.1 at v = 0)."""
    if v == 0:
        return [0.0, 0.1, 0.15, -0.1]
    return [v, 0.5 * v, 1.5 * v, -v]


# --- evaluation ---------------------------------------------------------------------------

@dataclass
class Case:
    analyzer: str
    fields: dict  # concrete path → values along its axis
    points: np.ndarray  # (P, n_axes)
    hooked: sw.SweepFigures | None  # None where the vectorized path raised
    single: sw.SweepFigures
    vectorized: bool
    error: str = ""  # what the vectorized path raised
    spec: str = ""


    def __str__(self):
        fields = ", ".join(f"{p}={list(v)}" for p, v in self.fields.items())
        return f"{self.analyzer} over {fields}"


@functools.lru_cache(maxsize=None)
def cases(name: str) -> tuple[Case, ...]:
    """Every case of one spec, evaluated both ways (computed once, shared by the tests)."""
    spec = load_spec(str(SPECS / name))
    doc = parse_yaml(spec.text, spec.source)
    leaves = numeric_leaves(spec)
    singles, pairs = sample(name, leaves)
    sweeps = [{p: around(leaves[p])} for p in singles]
    sweeps += [{p: around(leaves[p])[:2] + around(leaves[p])[3:] for p in pair} for pair in pairs]
    out = []
    for fields in sweeps:
        axes = _axes(spec, fields)
        points = _grid(axes)
        for analyzer in spec.analyses:
            try:
                hooked, vectorized, error = *sw.evaluate(spec, doc, analyzer, axes, points), ""
            except Exception as exc:  # a sweep records a point's failure, it does not raise
                hooked, vectorized, error = None, True, f"{type(exc).__name__}: {exc}"
            with pytest.MonkeyPatch.context() as m:
                if hasattr(ANALYZERS[analyzer], "sweep"):
                    m.delattr(ANALYZERS[analyzer], "sweep")
                single, by_point = sw.evaluate(spec, doc, analyzer, axes, points)
            assert not by_point
            out.append(Case(analyzer, fields, points, hooked, single, vectorized, error, name))
    return tuple(out)


def differences(case: Case) -> list[str]:
    """Where the two paths differ, point by point, in words (empty: they agree)."""
    h, s = case.hooked, case.single
    if h is None:
        return [f"the vectorized path raised {case.error}"]
    out = []
    n = len(s.verdict)
    if len(h.verdict) != n:
        return [f"{len(h.verdict)} points vectorized, {n} point by point"]
    hm = h.messages if h.messages is not None else np.full(n, "")
    sm = s.messages if s.messages is not None else np.full(n, "")
    scale = np.zeros(n)
    if s.eigenvalues is not None:
        finite = np.where(np.isfinite(s.eigenvalues), np.abs(s.eigenvalues), 0.0)
        scale = finite.max(axis=-1, initial=0.0)
    for i in range(n):
        at = f"point {i} {dict(zip(case.fields, case.points[i]))}"
        if h.verdict[i] != s.verdict[i]:
            out.append(f"{at}: verdict {h.verdict[i]!r} vectorized, {s.verdict[i]!r} point by point"
                       f" (messages {hm[i]!r} / {sm[i]!r})")
        if bool(h.stable[i]) != bool(s.stable[i]):
            out.append(f"{at}: stable {h.stable[i]} vectorized, {s.stable[i]} point by point")
        if hm[i] != sm[i]:
            out.append(f"{at}: message {hm[i]!r} vectorized, {sm[i]!r} point by point")
        a, b = h.margin[i], s.margin[i]
        if np.isnan(a) != np.isnan(b) or (
                not np.isnan(b) and not abs(a - b) <= MARGIN_RTOL * abs(b) + MARGIN_ATOL):
            out.append(f"{at}: margin {a!r} vectorized, {b!r} point by point")
    if h.eigenvalues is not None and s.eigenvalues is not None:
        lam, ref = h.eigenvalues, s.eigenvalues
        if lam.shape != ref.shape:
            out.append(f"eigenvalues of shape {lam.shape} vectorized, {ref.shape} point by point")
        else:
            for i in range(n):
                both = ~np.isnan(lam[i]) & ~np.isnan(ref[i])
                if s.verdict[i] in ("invalid", "failed"):
                    continue
                if not np.array_equal(np.isnan(lam[i]), np.isnan(ref[i])) or np.any(
                        np.abs(lam[i][both] - ref[i][both]) > EIG_RTOL * scale[i]):
                    out.append(f"point {i} {dict(zip(case.fields, case.points[i]))}: eigenvalues "
                               f"{lam[i]} vectorized, {ref[i]} point by point")
    return out


# --- tests --------------------------------------------------------------------------------

@pytest.mark.parametrize("name", SPEC_FILES)
def test_every_example_has_numeric_leaves_in_each_section_it_has(name):
    spec = load_spec(str(SPECS / name))
    leaves = numeric_leaves(spec)
    sections = {k for k, v in spec.data.items() if isinstance(v, (dict, list)) and k != "analyses"}
    assert sections <= {parse_path(p)[0] for p in leaves}, f"{name}: sections without a numeric leaf"


@pytest.mark.parametrize("name", SPEC_FILES)
def test_vectorized_and_point_by_point_sweeps_agree_on_randomly_chosen_leaves(name):
    found = []
    for case in cases(name):
        found.extend(f"{name}: {case}: {d}" for d in differences(case))
    assert not found, "\n".join(found)


@pytest.mark.parametrize("name", SPEC_FILES)
def test_the_sample_sweeps_every_section_and_every_analyzer_of_the_spec(name):
    spec = load_spec(str(SPECS / name))
    swept = {parse_path(p)[0] for c in cases(name) for p in c.fields}
    sections = {k for k, v in spec.data.items() if isinstance(v, (dict, list)) and k != "analyses"}
    assert sections <= swept, f"{name}: sections not swept: {sorted(sections - swept)}"
    assert {c.analyzer for c in cases(name)} == set(spec.analyses)


def test_the_hook_vectorizes_at_least_todays_share_of_single_leaf_sweeps_per_analyzer():
    total: dict[str, int] = {}
    fast: dict[str, int] = {}
    for name in SPEC_FILES:
        for c in cases(name):
            if len(c.fields) == 1:
                total[c.analyzer] = total.get(c.analyzer, 0) + 1
                fast[c.analyzer] = fast.get(c.analyzer, 0) + c.vectorized
    share = {a: fast[a] / total[a] for a in total}
    assert set(share) == set(VECTORIZED_FLOOR)
    low = {a: f"{fast[a]}/{total[a]}" for a in share if share[a] < VECTORIZED_FLOOR[a]}
    assert not low, f"fewer cases vectorized than the floor {VECTORIZED_FLOOR}: {low}"


# --- disagreements this referee found (fixed), each as its smallest case ----------------------

def _both(name: str, analyzer: str, fields: dict):
    """(vectorized figures and flag, point-by-point figures) of ``analyzer`` over the grid of ``fields``."""
    spec = load_spec(str(SPECS / name))
    doc = parse_yaml(spec.text, spec.source)
    axes = _axes(spec, fields)
    points = _grid(axes)
    hooked, vectorized = sw.evaluate(spec, doc, analyzer, axes, points)
    with pytest.MonkeyPatch.context() as m:
        m.delattr(ANALYZERS[analyzer], "sweep")
        single, _ = sw.evaluate(spec, doc, analyzer, axes, points)
    return Case(analyzer, fields, points, hooked, single, vectorized, "", name)


def test_closure_sweep_of_a_contact_dynamics_force_evaluates_instead_of_raising():
    # the contact set of a stacked contact_dynamics force was built with frame @ force of (P, 3)
    case = _both("contact_dynamics_example6_cube.yaml", "closure",
                 {"contact_dynamics.contacts[0].normal_force": [4.0, 2.0]})
    assert not differences(case)


def test_closure_verdict_with_the_origin_on_a_hull_facet_is_the_same_vectorized_and_point_by_point():
    # contacts 0 and 2 at one point: the origin on a facet of a solid hull, ε_L1 = ±0 by round-off
    # (Qhull 0.0, the closed-form hull −1.1e-16): marginal both ways (a flat hull alone is unstable)
    x = parse_quantity("15*sqrt(3) mm", "length")
    case = _both("closure_three_finger_frictional.yaml", "closure",
                 {"contacts.points[1].position[0]": [0.1], "contacts.points[0].position[0]": [x]})
    assert case.vectorized
    assert not differences(case), differences(case)


def test_the_schema_bound_a_point_breaks_first_is_named_as_analyze_names_it_whatever_the_axis_order():
    name = "gravity_spring_always_stable.yaml"
    fields = {"gravity_spring.fingers[2].stiffness[2]": [-500.0], "gravity_spring.fingers[2].stiffness[1]": [-500.0]}
    case = _both(name, "gravity-spring", fields)
    expected = analyze_message((SPECS / name).read_text(), {p: v[0] for p, v in fields.items()}, "gravity-spring",
                               str(SPECS / name))
    assert case.vectorized
    assert case.single.messages[0] == expected
    assert case.hooked.messages[0] == expected
