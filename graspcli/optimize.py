"""``graspcli optimize``: an analyzer's key figure made as good as the bounds allow.

Two kinds of problem share one solver:

- **design** (:func:`design_problem`): continuous spec fields within bounds (``--vary
  PATH=LO:HI``, the sweep's field paths, ``[*]`` making one variable of several fields);
- **contact planning** (:mod:`graspcli.contact_planning`, the modal paper's Sec. 11): the
  contact points moved over the object's surface, the fingers following by inverse
  kinematics, the contact forces kept in their friction cones.

A problem maps a stack of points X (P, n) of its variables to the spec fields they set and to
its own constraint values (≥ 0 where satisfied); :meth:`Problem.evaluate` analyzes all P
points together — the margin through the sweep's vectorized hooks (:func:`graspcli.sweep.evaluate`),
other figures (modal ``F``, closure ``epsilon_l1``, …) as the analyzer's group attribute,
point by point. A forward-difference gradient is therefore one stacked evaluation of n + 1
points per iterate.

The solver (:func:`solve`) runs scipy's SLSQP or trust-constr on the variables scaled to
[0, 1], from the spec's values and from ``multi_start − 1`` seeded random points within the
bounds. A point the spec builder or the analyzer rejects is given a penalty, so the line
search backs off it; the optimum must be valid, stable and satisfy every constraint, else the
request is infeasible (:class:`InfeasibleError`, exit 3). The optimum is written back into
the spec's text (:mod:`graspcli.spec.edit`) and the written text re-analyzed: the figure
reported is the re-analysis's.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from graspcli import FORMAT_VERSION, __version__
from graspcli.errors import NumericalError, SpecError
from graspcli.results import Group
from graspcli.spec.build import spec_from_document
from graspcli.spec.load import Document, parse_yaml
from graspcli.spec.model import GraspSpec
from graspcli.verdict import read as read_verdict

METHODS = ("SLSQP", "trust-constr")
#: Figures where smaller is better: modal F = −Σ ρ_p s_p (eq. 59) falls as the modes decay faster.
MINIMISED = {"F"}
#: Forward-difference step on the scaled variables (a fraction of each bound's width).
FD_STEP = 1e-6
#: Objective (scaled) given to a point the builder or analyzer rejects: far worse than any valid one.
PENALTY = 1e6
#: An equality constraint holds at the optimum when within this of zero (its units: m for eq. 60).
EQUALITY_TOLERANCE = 1e-9


class InfeasibleError(NumericalError):
    """No valid, stable point satisfying the constraints was found within the bounds (exit 3)."""


@dataclass
class Variable:
    """One optimisation variable: its name, bounds and start (SI units), the fields it sets."""

    name: str
    lo: float
    hi: float
    start: float
    units: str = ""
    targets: tuple[str, ...] = ()


@dataclass
class Evaluation:
    """The figures at P points."""

    objective: np.ndarray  # (P,) the figure, as the analyzer reports it (nan where invalid)
    margin: np.ndarray  # (P,) the verdict margin
    stable: np.ndarray  # (P,) bool
    valid: np.ndarray  # (P,) bool: built and analyzed
    verdict: np.ndarray  # (P,) str
    messages: np.ndarray  # (P,) str: why a point is invalid
    constraints: np.ndarray  # (P, m) ≥ 0 where satisfied (nan where invalid)


@dataclass
class Problem:
    """Variables → spec fields (and constraint values) → the analyzer's figure.

    ``fields(X)`` returns ``(overrides, constraints, ok, messages)``: concrete field path → (P,)
    values; (P, m) constraint values, ≥ 0 where satisfied; (P,) whether the map itself
    succeeded (e.g. inverse kinematics converged) and why not.
    """

    spec: GraspSpec
    doc: Document
    analyzer: str
    figure: str
    variables: list[Variable]
    fields: object
    constraint_names: tuple[str, ...] = ()
    constraint_units: tuple[str, ...] = ()
    kind: str = "design"
    sense: str = "max"
    notes: dict = field(default_factory=dict)
    #: fields the optimum writes besides the variables' own (e.g. a finger base made explicit)
    fixed_fields: dict = field(default_factory=dict)
    #: validate each point's document against the JSON Schema (False only where the varied
    #: fields are numbers it does not bound: :func:`unbounded_numbers`)
    validate: bool = True
    #: the first ``n_equality`` constraints are equalities (= 0), the others inequalities (≥ 0)
    n_equality: int = 0

    @property
    def lo(self) -> np.ndarray:
        return np.array([v.lo for v in self.variables])

    @property
    def hi(self) -> np.ndarray:
        return np.array([v.hi for v in self.variables])

    def evaluate(self, X: np.ndarray) -> Evaluation:
        """The figures at the points X (P, n), SI units."""
        X = np.atleast_2d(np.asarray(X, float))
        overrides, cons, ok, why = self.fields(X)
        figs = figure_values(self.spec, self.doc, self.analyzer, self.figure, overrides, ok, self.validate)
        valid = figs["valid"] & ok
        cons = np.where(valid[:, None], cons, np.nan) if cons.size else np.zeros((len(X), 0))
        messages = np.where(ok, figs["messages"], why).astype(str)
        return Evaluation(objective=np.where(valid, figs["objective"], np.nan),
                          margin=np.where(valid, figs["margin"], np.nan), stable=figs["stable"] & valid,
                          valid=valid, verdict=np.where(valid, figs["verdict"], "invalid").astype(str),
                          messages=messages, constraints=cons)


# --- figures at points ------------------------------------------------------------------------

def figure_values(spec: GraspSpec, doc: Document, analyzer: str, figure: str, overrides: dict,
                  ok: np.ndarray | None = None, validate: bool = True) -> dict:
    """``figure`` of ``analyzer`` (with its verdict) where the fields take the values in
    ``overrides`` (concrete path → (P,)). The margin goes through :func:`graspcli.sweep.evaluate`
    (stacked where the analyzer's hook takes the fields); other figures are the analyzer
    group's attribute of that name, analyzed point by point. Points where ``ok`` is False are
    not analyzed."""
    from graspcli import sweep as sw

    P = len(next(iter(overrides.values())))
    ok = np.ones(P, bool) if ok is None else np.asarray(ok, bool)
    out = {"objective": np.full(P, np.nan), "margin": np.full(P, np.nan), "stable": np.zeros(P, bool),
           "valid": np.zeros(P, bool), "verdict": np.full(P, "invalid", dtype=object),
           "messages": np.full(P, "", dtype=object)}
    if figure == "margin" or (analyzer, figure) in STACKED_FIGURES:
        axes = [sw.Axis(path=t, targets=[t], values=np.empty(0), units="") for t in overrides]
        idx = np.flatnonzero(ok)
        if not idx.size:
            return {k: (v.astype(str) if v.dtype == object else v) for k, v in out.items()}
        points = np.stack([np.asarray(v, float)[idx] for v in overrides.values()], axis=-1)
        if figure == "margin":
            figs, _ = sw.evaluate(spec, doc, analyzer, axes, points)
            value = figs.margin
        else:
            figs = sw.hook_figures(spec, analyzer, axes, points)
            value = None if figs is None else STACKED_FIGURES[analyzer, figure](spec, figs)
        if value is not None:
            valid = ~np.isin(figs.verdict, ("invalid", "failed")) & np.isfinite(value)
            out["objective"][idx] = value
            out["margin"][idx] = figs.margin
            out["stable"][idx] = figs.stable
            out["valid"][idx] = valid
            out["verdict"][idx] = figs.verdict
            out["messages"][idx] = figs.messages if figs.messages is not None else ""
            return {k: (v.astype(str) if v.dtype == object else v) for k, v in out.items()}
    variants = {}
    for i in np.flatnonzero(ok):
        try:
            variants[i] = build_variant(spec, doc, {path: float(v[i]) for path, v in overrides.items()}, validate)
        except (SpecError, NumericalError) as exc:
            out["messages"][i] = _point_message(exc)
    # the variants share the spec's structure: the analyzer takes them as stacks (pipeline.analyze_many)
    from graspcli import pipeline

    for i, root in zip(variants, pipeline.analyze_many(list(variants.values()), (analyzer,))):
        if isinstance(root, (SpecError, NumericalError)):
            out["messages"][i] = _point_message(root)
            continue
        if isinstance(root, Exception):
            raise root
        group = root.children[analyzer]
        record = read_verdict(group)
        value = group.attrs.get(figure)
        out["objective"][i] = float(value)
        out["margin"][i], out["stable"][i], out["verdict"][i] = record.margin, record.stable, record.verdict
        out["valid"][i] = math.isfinite(float(value))
    return {k: (v.astype(str) if v.dtype == object else v) for k, v in out.items()}


def _modal_F(spec: GraspSpec, figs) -> np.ndarray:
    """Modal F = −Σ ρ_p s_p (eq. 59) from the hook's roots, which come in the analyzer's pair
    order: s_p = −(λ_2p−1 + λ_2p)/2 (eq. 58), with the analyzer's own kernels."""
    from graspcli.analyzers.modal_kernels import objective, pair_parameters

    if figs.eigenvalues is None:
        return np.full(len(figs.verdict), np.nan)
    roots = np.asarray(figs.eigenvalues, complex)
    pairs = roots.reshape(roots.shape[0], -1, 2)
    return objective(pair_parameters(pairs)["s"], spec.sections["modal"].weights)


#: Figures other than the margin that are computed from a sweep hook's stacked figures; where
#: the hook does not take the varied fields they are read from the analyzer's group per point.
STACKED_FIGURES = {("modal", "F"): _modal_F}


def working_document(doc: Document, analyzer: str, targets) -> Document:
    """``doc`` for evaluating figures: the modal free response (``modal.response``, a time
    series that enters no figure of the analyzer group: tested) left out unless varied, as it
    costs most of a point's analysis. The optimum is re-analyzed from the full text."""
    if analyzer != "modal" or not isinstance(doc.data.get("modal"), dict) or "response" not in doc.data["modal"] \
            or any(str(t).startswith("modal.response") for t in targets):
        return doc
    data = copy.deepcopy(doc.data)
    del data["modal"]["response"]
    return Document(data=data, positions=doc.positions)


def unbounded_numbers(paths) -> bool:
    """Whether every field at these concrete paths is a number the JSON Schema does not bound:
    a variant differing from a validated document only there validates too."""
    from graspcli.spec.paths import parse_path
    from graspcli.spec.schema import field_schema

    bounds = ("minimum", "maximum", "exclusiveMinimum", "exclusiveMaximum")
    return all(field_schema(parse_path(p)) and not any(k in field_schema(parse_path(p)) for k in bounds)
               for p in paths)


def analyze_variant(spec: GraspSpec, doc: Document, analyzer: str, values: dict[str, float],
                    validate: bool = True) -> Group:
    """The analyzer's group for the spec with the fields at concrete paths set to ``values``
    (see :func:`build_variant`)."""
    from graspcli.analyzers import ANALYZERS

    variant = build_variant(spec, doc, values, validate)
    return ANALYZERS[analyzer].analyze(variant, dict(variant.analyses.get(analyzer, {})))


def build_variant(spec: GraspSpec, doc: Document, values: dict[str, float], validate: bool = True) -> GraspSpec:
    """The model of the spec with the fields at concrete paths set to ``values``;
    ``validate=False`` skips the JSON Schema (the section builder's checks still run) where
    :func:`unbounded_numbers` says it cannot refuse the variant."""
    from graspcli import sweep as sw
    from graspcli.spec.build import Builder

    data = copy.deepcopy(doc.data)
    for path, value in values.items():
        sw.set_value(data, path, value)
    variant_doc = Document(data=data, positions=doc.positions)
    return (spec_from_document(variant_doc, spec.source, spec.text) if validate
            else Builder(variant_doc, spec.source).spec(spec.text))


def _point_message(exc: Exception) -> str:
    """A rejected point's message as a sweep records it: ``<field path>: <message>``."""
    return f"{exc.path}: {exc.message}" if getattr(exc, "path", None) else str(exc)


def check_objective(spec: GraspSpec, objective: str) -> tuple[str, str]:
    """``ANALYZER.FIGURE`` → (analyzer, figure), checked against the spec: the analyzer must be
    one the spec can run and the figure a number its result group carries."""
    from graspcli import pipeline

    analyzer, dot, figure = objective.partition(".")
    if not dot or not figure:
        raise SpecError(f"--objective expects ANALYZER.FIGURE (e.g. rolling.margin, modal.F), got {objective!r}")
    pipeline.selected_analyses(spec, (analyzer,))  # names the analyzer's section when missing
    group = pipeline.analyze(spec, (analyzer,)).children[analyzer]
    numbers = sorted(k for k, v in group.attrs.items() if isinstance(v, (int, float)) and not isinstance(v, bool))
    if figure not in numbers:
        raise SpecError(f"the {analyzer} result has no number {figure!r} to optimise (it has: {', '.join(numbers)})")
    return analyzer, figure


# --- design problems ------------------------------------------------------------------------------

def design_problem(spec: GraspSpec, objective: str, assignments: tuple[str, ...], sense: str | None = None) -> Problem:
    """The problem of ``--objective ANALYZER.FIGURE --vary PATH=LO:HI ...``: each assignment one
    variable setting every field its path stands for; the start is the fields' mean value in
    the spec (expressions evaluated), clipped to the bounds, or the bounds' midpoint where the
    spec leaves the field to a default."""
    from graspcli import sweep as sw

    if not assignments:
        raise SpecError("give at least one --vary PATH=LO:HI (or --move contacts)")
    analyzer, figure = check_objective(spec, objective)
    doc = parse_yaml(spec.text, spec.source)
    variables, seen = [], {}
    for text in assignments:
        if "=" not in text:
            raise SpecError(f"expected PATH=LO:HI, got {text!r}")
        path, _, bounds = text.partition("=")
        if bounds.count(":") != 1:
            raise SpecError(f"expected PATH=LO:HI (two bounds), got {text!r}")
        try:
            axis = sw.make_axis(doc.data, f"{path.strip()}={bounds}:2", "range")
        except SpecError as exc:
            raise exc.with_file(spec.source) from None
        lo, hi = float(axis.values[0]), float(axis.values[-1])
        if not lo < hi:
            raise SpecError(f"{axis.path}: expected LO < HI, got {bounds!r}")
        for target in axis.targets:
            if target in seen:
                raise SpecError(f"{target} is varied twice (by {seen[target]!r} and {axis.path!r})")
            seen[target] = axis.path
        current = [current_value(doc, t, sw.unit_kind(t)) for t in axis.targets]
        known = [v for v in current if v is not None]
        start = float(np.clip(np.mean(known), lo, hi)) if known else 0.5 * (lo + hi)
        variables.append(Variable(axis.path, lo, hi, start, axis.units, tuple(axis.targets)))

    def fields(X):
        overrides = {t: X[:, k] for k, v in enumerate(variables) for t in v.targets}
        return overrides, np.zeros((len(X), 0)), np.ones(len(X), bool), np.full(len(X), "")

    doc = working_document(doc, analyzer, seen)
    return Problem(spec=spec, doc=doc, analyzer=analyzer, figure=figure, variables=variables, fields=fields,
                   sense=sense or ("min" if figure in MINIMISED else "max"))


def current_value(doc: Document, concrete: str, kind: str | None) -> float | None:
    """The number at a concrete path as written (an expression evaluated), None when absent."""
    from graspcli.spec.expr import ExpressionError, parse_quantity
    from graspcli.spec.paths import parse_path

    parts = parse_path(concrete)
    node = _at(doc.data, parts)
    if node is None and len(parts) >= 3 and parts[-3] == "joints":
        # a joint's field left to its finger's joint_defaults
        node = _at(doc.data, parts[:-3] + ["joint_defaults", parts[-1]])
    if node is None:
        return None
    if isinstance(node, bool):
        return None
    if isinstance(node, (int, float)):
        return float(node)
    try:
        return float(parse_quantity(str(node), kind))
    except ExpressionError:
        return None


def _at(data, parts: list):
    node = data
    for part in parts:
        try:
            node = node[part]
        except (KeyError, IndexError, TypeError):
            return None
    return node


# --- the solver --------------------------------------------------------------------------------

@dataclass
class Run:
    """One start of the optimiser: its iterates and where it ended."""

    start: np.ndarray
    x: np.ndarray
    history_x: list = field(default_factory=list)
    history_f: list = field(default_factory=list)
    history_c: list = field(default_factory=list)
    history_step: list = field(default_factory=list)
    evaluations: int = 0
    message: str = ""
    success: bool = False


@dataclass
class Outcome:
    """What :func:`solve` found."""

    problem: Problem
    runs: list[Run]
    best: int  # index of the run whose optimum is reported
    x: np.ndarray  # the optimum, SI
    start_eval: Evaluation
    best_eval: Evaluation
    gradient: np.ndarray  # d figure / d variable at the optimum (SI), forward differences
    multipliers: np.ndarray  # KKT multipliers of the active bounds and constraints (≥ 0)
    active: list[str]
    kkt_residual: float
    method: str


def _to_x(lo: np.ndarray, hi: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Scaled → SI; the bounds exactly at u = 0 and 1 (lo + 1·(hi − lo) may round off hi, and
    SLSQP may stop a rounding error inside an active bound)."""
    u = np.clip(np.asarray(u, float), 0.0, 1.0)
    u = np.where(u > 1.0 - 1e-12, 1.0, np.where(u < 1e-12, 0.0, u))
    return np.where(u >= 1.0, hi, np.where(u <= 0.0, lo, lo + u * (hi - lo)))


class _Cache:
    """Figure and gradient at the last point, from one stacked evaluation of n + 1 points."""

    def __init__(self, problem: Problem, sign: float, scale: float, run: Run):
        self.problem, self.sign, self.scale, self.run = problem, sign, scale, run
        self.lo, self.width = problem.lo, problem.hi - problem.lo
        self.u = None

    def _at(self, u):
        u = np.clip(np.asarray(u, float), 0.0, 1.0)
        if self.u is not None and np.array_equal(u, self.u):
            return
        n = len(u)
        steps = np.where(u + FD_STEP <= 1.0, FD_STEP, -FD_STEP)
        U = np.vstack([u, u + np.diag(steps)])
        ev = self.problem.evaluate(_to_x(self.lo, self.lo + self.width, U))
        self.run.evaluations += 1
        ok = ev.valid & np.all(np.isfinite(ev.constraints), axis=1) if ev.constraints.size else ev.valid
        f = -self.sign * ev.objective / self.scale  # scipy minimises
        c = ev.constraints / np.where(self.cscale > 0, self.cscale, 1.0) if ev.constraints.size else ev.constraints
        self.u = u
        if not ok[0]:
            self.f, self.g = PENALTY, np.zeros(n)
            self.c, self.cg = np.full(c.shape[1], -PENALTY), np.zeros((c.shape[1], n))
            return
        self.f = float(f[0])
        good = ok[1:]
        self.g = np.where(good, (f[1:] - f[0]) / steps, 0.0)
        self.c = c[0]
        self.cg = np.where(good[None, :], (c[1:] - c[0]).T / steps[None, :], 0.0) if c.size else np.zeros((0, n))

    def fun(self, u):
        self._at(u)
        return self.f

    def jac(self, u):
        self._at(u)
        return self.g

    def cfun(self, u):
        self._at(u)
        return self.c

    def cjac(self, u):
        self._at(u)
        return self.cg


def solve(problem: Problem, method: str = "SLSQP", multi_start: int = 1, seed: int = 0, max_iter: int = 200,
          tol: float = 1e-10) -> Outcome:
    """Optimise ``problem``; raise :class:`InfeasibleError` when no start ends at a valid,
    stable point satisfying every constraint."""
    from scipy import optimize as so

    if method not in METHODS:
        raise SpecError(f"unknown method {method!r} (expected one of {', '.join(METHODS)})")
    n = len(problem.variables)
    lo, hi = problem.lo, problem.hi
    width = hi - lo
    sign = 1.0 if problem.sense == "max" else -1.0
    u0 = (np.array([v.start for v in problem.variables]) - lo) / width
    rng = np.random.default_rng(seed)
    starts = [np.clip(u0, 0, 1)] + [rng.uniform(0, 1, n) for _ in range(max(0, multi_start - 1))]
    start_eval = problem.evaluate(_to_x(lo, hi, starts[0]))
    # scales: the objective by its size at the start (SLSQP's tolerance is absolute), the
    # constraints likewise; invalid starts fall back to 1
    f0 = start_eval.objective[0]
    scale = abs(f0) if np.isfinite(f0) and f0 != 0 else 1.0
    ne = problem.n_equality
    c0 = np.abs(start_eval.constraints[0]) if start_eval.constraints.size else np.zeros(0)
    c0 = np.where(np.isfinite(c0), c0, 0.0)
    typical = float(np.max(c0[ne:])) if c0[ne:].size and np.max(c0[ne:]) > 0 else 1.0
    # an inequality that starts (nearly) active is scaled like the others; an equality (zero
    # at a feasible start) by the variables' typical width
    cscale = np.where(c0 > 1e-6 * typical, c0, typical)
    cscale[:ne] = float(np.median(width))
    runs = []
    for u_start in starts:
        run = Run(start=_to_x(lo, hi, u_start), x=_to_x(lo, hi, u_start))
        cache = _Cache(problem, sign, scale, run)
        cache.cscale = cscale

        def record(u, *_, cache=cache, run=run):
            u = np.asarray(getattr(u, "x", u), float)
            cache._at(u)
            x = _to_x(lo, hi, u)
            step = float(np.linalg.norm(x - run.history_x[-1])) if run.history_x else 0.0
            run.history_x.append(x)
            run.history_f.append(-sign * cache.f * scale if cache.f != PENALTY else math.nan)
            run.history_c.append(cache.c * cscale if cache.c.size else np.zeros(0))
            run.history_step.append(step)

        record(u_start)
        bounds = so.Bounds(np.zeros(n), np.ones(n))
        m = len(problem.constraint_names)
        if method == "SLSQP":
            cons = []
            if ne:
                cons.append({"type": "eq", "fun": lambda u, c=cache: c.cfun(u)[:ne], "jac": lambda u, c=cache: c.cjac(u)[:ne]})
            if m > ne:
                cons.append({"type": "ineq", "fun": lambda u, c=cache: c.cfun(u)[ne:],
                             "jac": lambda u, c=cache: c.cjac(u)[ne:]})
            res = so.minimize(cache.fun, u_start, jac=cache.jac, bounds=bounds, constraints=cons, method="SLSQP",
                              callback=record, options={"maxiter": max_iter, "ftol": tol})
        else:
            upper = np.concatenate([np.zeros(ne), np.full(m - ne, np.inf)])
            cons = [so.NonlinearConstraint(cache.cfun, np.zeros(m), upper, jac=cache.cjac)] if m else []
            res = so.minimize(cache.fun, u_start, jac=cache.jac, bounds=bounds, constraints=cons,
                              method="trust-constr", callback=lambda xk, state, r=record: r(xk),
                              options={"maxiter": max_iter, "xtol": tol, "gtol": tol})
        u_end = np.clip(res.x, 0, 1)
        if not run.history_x or not np.array_equal(_to_x(lo, hi, u_end), run.history_x[-1]):
            record(u_end)
        run.x, run.message, run.success = _to_x(lo, hi, u_end), str(res.message), bool(res.success)
        runs.append(run)
    ends = problem.evaluate(np.array([r.x for r in runs]))
    feasible = ends.valid & ends.stable
    if ends.constraints.size:
        feasible &= np.all(ends.constraints[:, ne:] >= -1e-9 * np.maximum(1.0, cscale[ne:]), axis=1)
        feasible &= np.all(np.abs(ends.constraints[:, :ne]) <= EQUALITY_TOLERANCE, axis=1)
    if not feasible.any():
        raise InfeasibleError(_infeasible_message(problem, ends))
    score = np.where(feasible, sign * ends.objective, -np.inf)
    best = int(np.argmax(score))
    x = runs[best].x
    grad, mult, active, residual = kkt(problem, x, sign)
    best_eval = dataclasses.replace(ends, **{f.name: getattr(ends, f.name)[best:best + 1]
                                             for f in dataclasses.fields(ends)})
    return Outcome(problem=problem, runs=runs, best=best, x=x, start_eval=start_eval, best_eval=best_eval,
                   gradient=grad, multipliers=mult, active=active, kkt_residual=residual, method=method)


def _infeasible_message(problem: Problem, ends: Evaluation) -> str:
    names = ", ".join(v.name for v in problem.variables)
    if not ends.valid.any():
        why = next((m for m in ends.messages if m), "rejected")
        return f"no valid point found within the bounds of {names} (every optimiser run ended at one rejected: {why})"
    if not ends.stable.any():
        best = np.nanmax(ends.margin)
        return (f"no stable point found within the bounds of {names}: the best {problem.analyzer} margin "
                f"reached is {best:.6g} (not stable); widen the bounds or vary other fields")
    ne = problem.n_equality
    worst = [problem.constraint_names[j] for j in range(ends.constraints.shape[1])
             if (np.all(np.abs(ends.constraints[:, j]) > EQUALITY_TOLERANCE) if j < ne
                 else np.all(ends.constraints[:, j] < 0))]
    return f"no point within the bounds of {names} satisfies the constraints ({', '.join(worst) or 'all at once'})"


def kkt(problem: Problem, x: np.ndarray, sign: float, rel_active: float = 1e-6):
    """The first-order optimality conditions at ``x`` for max sign·f s.t. g(x) ≥ 0, lo ≤ x ≤ hi:
    ∇(sign·f) + Σ_i μ_i ∇g_i = 0 over the active set (bounds x − lo ≥ 0 and hi − x ≥ 0, and
    constraints, within ``rel_active``; equalities always, their multipliers of either sign),
    μ ≥ 0 by (bounded) non-negative least squares.
    Returns the gradient of f (SI, forward differences of 1e-6 of each width), the multipliers,
    the active set's names and the residual relative to |∇f|."""
    from scipy.optimize import nnls

    lo, hi = problem.lo, problem.hi
    width = hi - lo
    n = len(x)
    u = (x - lo) / width
    h = np.where(u + FD_STEP <= 1.0, FD_STEP, -FD_STEP) * width
    ev = problem.evaluate(np.vstack([x, x + np.diag(h)]))
    grad = (ev.objective[1:] - ev.objective[0]) / h
    columns, names = [], []
    for k in range(n):
        if u[k] <= rel_active:  # x_k − lo ≥ 0 active
            columns.append(np.eye(n)[k])
            names.append(f"{problem.variables[k].name} ≥ {problem.variables[k].lo:g}")
        elif u[k] >= 1 - rel_active:  # hi − x_k ≥ 0 active
            columns.append(-np.eye(n)[k])
            names.append(f"{problem.variables[k].name} ≤ {problem.variables[k].hi:g}")
    free = [False] * len(columns)
    if ev.constraints.size:
        c = ev.constraints
        cg = (c[1:] - c[0]).T / h[None, :]
        for j, name in enumerate(problem.constraint_names):
            size = np.linalg.norm(cg[j] * width) + 1e-300
            if j < problem.n_equality or abs(c[0, j]) <= rel_active * size * 10:
                columns.append(cg[j])
                names.append(name)
                free.append(j < problem.n_equality)  # an equality's multiplier has either sign
    target = -sign * grad  # stationarity: sign·∇f + Σ μ ∇g = 0
    if columns:
        A = np.array(columns).T * width[:, None]  # in scaled variables, as the optimiser saw them
        if any(free):
            from scipy.optimize import lsq_linear

            lower = np.where(free, -np.inf, 0.0)
            mult = lsq_linear(A, target * width, bounds=(lower, np.full(len(free), np.inf)), tol=1e-14).x
        else:
            mult, _ = nnls(A, target * width)
        residual = float(np.linalg.norm(A @ mult - target * width))
    else:
        mult = np.zeros(0)
        residual = float(np.linalg.norm(target * width))
    return grad, mult, names, residual / (float(np.linalg.norm(grad * width)) + 1e-300)


# --- the optimum written back --------------------------------------------------------------------

def optimum_fields(outcome: Outcome) -> dict[str, float]:
    """Every concrete field the optimum sets, with its value (SI)."""
    problem = outcome.problem
    overrides, _, _, _ = problem.fields(outcome.x[None, :])
    return {path: float(np.asarray(v)[0]) for path, v in overrides.items()}


def changed_fields(outcome: Outcome) -> dict[str, float]:
    """The fields the optimum changes: those of :func:`optimum_fields` whose value differs from
    the spec's (a field left where it was keeps its text, e.g. ``120 deg``)."""
    from graspcli import sweep as sw

    out = {}
    for path, value in optimum_fields(outcome).items():
        try:
            before = current_value(outcome.problem.doc, path, sw.unit_kind(path))
        except SpecError:
            before = None
        if before is None or before != value:
            out[path] = value
    return out


def optimised_text(outcome: Outcome) -> str:
    """The spec's text with the optimum written in (comments and layout kept)."""
    from graspcli.spec.edit import replace_numbers

    problem = outcome.problem
    text = problem.spec.text
    if problem.fixed_fields:
        text = replace_numbers(text, problem.fixed_fields, problem.spec.source)
    return replace_numbers(text, changed_fields(outcome), problem.spec.source)


def run_optimize(spec: GraspSpec, problem: Problem, method: str = "SLSQP", multi_start: int = 1, seed: int = 0,
                 max_iter: int = 200) -> tuple[Group, str]:
    """Solve, write the optimum into the spec text, re-analyze it; the result tree and the text."""
    from graspcli import pipeline
    from graspcli.spec import load_spec

    outcome = solve(problem, method, multi_start, seed, max_iter)
    text = optimised_text(outcome)
    optimised = load_spec(spec.source, text)
    group = pipeline.analyze(optimised, (problem.analyzer,)).children[problem.analyzer]
    after = float(group.attrs[problem.figure])
    before_group = pipeline.analyze(spec, (problem.analyzer,)).children[problem.analyzer]
    before = float(before_group.attrs[problem.figure])
    return result_tree(spec, outcome, text, before, after, group, before_group), text


def result_tree(spec: GraspSpec, outcome: Outcome, text: str, before: float, after: float, after_group: Group,
                before_group: Group) -> Group:
    """The optimisation's result file: problem, optimum, changed fields, iterate history,
    the KKT check, and the analyzer's result before and after."""
    problem = outcome.problem
    record_after, record_before = read_verdict(after_group), read_verdict(before_group)
    root = Group(attrs={"graspcli_version": __version__, "format_version": FORMAT_VERSION, "name": spec.name,
                        "kind": "optimization", "spec_sha256": spec.sha256})
    root.group("spec", "the spec as read", sha256=spec.sha256).add("text", np.array(spec.text), "", "YAML text")
    opt = root.group(
        "optimize", f"{problem.sense}imise {problem.analyzer}.{problem.figure} over {len(problem.variables)} variable(s)",
        kind=problem.kind, analyzer=problem.analyzer, figure=problem.figure, sense=problem.sense,
        method=outcome.method, n_starts=len(outcome.runs), best_start=outcome.best,
        objective_before=before, objective_after=after, objective_units=_figure_units(after_group, problem.figure),
        improvement=after - before, verdict_before=record_before.verdict, verdict_after=record_after.verdict,
        margin_before=record_before.margin, margin_after=record_after.margin,
        margin_units=record_after.margin_units, stable_after=record_after.stable,
        kkt_residual=outcome.kkt_residual, kkt_active=", ".join(outcome.active) or "none",
        converged=outcome.runs[outcome.best].success, optimiser_message=outcome.runs[outcome.best].message,
        evaluations=sum(r.evaluations for r in outcome.runs), **{f"note_{k}": v for k, v in problem.notes.items()})
    names = tuple(v.name for v in problem.variables)
    units = np.array([v.units for v in problem.variables])
    var = opt.group("variables", "the optimisation variables (SI)")
    var.add("lower", problem.lo, units, "lower bound", labels=(names,))
    var.add("upper", problem.hi, units, "upper bound", labels=(names,))
    var.add("start", np.array([v.start for v in problem.variables]), units, "start (the spec's values)", labels=(names,))
    var.add("optimum", outcome.x, units, "the optimum", labels=(names,))
    var.add("gradient", outcome.gradient, np.array([f"({u})⁻¹" if u else "" for u in units]),
            f"d {problem.figure} / d variable at the optimum (forward differences), {problem.figure} units per variable unit",
            labels=(names,))
    if len(outcome.multipliers):
        var.add("kkt_multipliers", outcome.multipliers, "", "multipliers of the active bounds and constraints "
                "(scaled variables), ≥ 0", labels=(tuple(outcome.active),))
    changed = {}
    for path, value in problem.fixed_fields.items():  # lists written whole: one entry per number
        changed.update({f"{path}[{i}]": float(v) for i, v in enumerate(value)})
    changed.update(changed_fields(outcome))
    paths = tuple(changed)
    fg = opt.group("changed_fields", "every spec field the optimised spec writes")
    fg.add("path", np.array(paths, dtype=str), "", "concrete field path")
    fg.add("before", np.array([_before_value(problem, p) for p in paths]), "", "the value in the spec, SI (nan: "
           "absent — a default applied, or the builder placed it)")
    fg.add("after", np.array([changed[p] for p in paths]), "", "the value written (SI)")
    if problem.constraint_names:
        cg = opt.group("constraints", "constraint values at the optimum (≥ 0 where satisfied)")
        cg.add("value", outcome.best_eval.constraints[0], np.array(problem.constraint_units), "g(x) ≥ 0",
               labels=(problem.constraint_names,))
    hist = opt.group("history", "the iterates of every start")
    for i, run in enumerate(outcome.runs):
        h = hist.group(f"start_{i}", f"start {i}: {run.message}", success=run.success, evaluations=run.evaluations)
        h.add("x", np.array(run.history_x), np.broadcast_to(units, (len(run.history_x), len(units))),
              "variables per iterate", labels=(None, names))
        h.add("objective", np.array(run.history_f), opt.attrs["objective_units"], f"{problem.figure} per iterate")
        h.add("step", np.array(run.history_step), "", "|Δx| per iterate (SI, mixed units)")
        if problem.constraint_names:
            h.add("constraints", np.array(run.history_c).reshape(len(run.history_c), -1), "",
                  "constraint values per iterate (≥ 0 satisfied)", labels=(None, problem.constraint_names))
    opt.add("optimised_text", np.array(text), "", "the optimised spec (YAML)")
    root.children["before"] = before_group
    root.children["after"] = after_group
    return root


def _figure_units(group: Group, figure: str) -> str:
    if figure == "margin":
        return str(group.attrs.get("margin_units", ""))
    if figure == "F":
        return "1/s"
    return str(group.attrs.get(f"{figure}_units", ""))


def _before_value(problem: Problem, path: str) -> float:
    from graspcli import sweep as sw

    if any(path.startswith(f"{fixed}[") for fixed in problem.fixed_fields):
        return math.nan  # absent from the spec: the builder placed it
    try:
        v = current_value(problem.doc, path, sw.unit_kind(path))
    except SpecError:
        v = None
    return math.nan if v is None else v
