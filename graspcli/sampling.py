"""Robustness by sampling: the spec's analyzers at N random points of uncertain fields.

``graspcli sweep SPEC --sample PATH=normal(MEAN,SD) --sample PATH=uniform(A,B) -n N --seed S``
draws N points (``normal``, ``uniform``, ``lognormal(MU,SIGMA)`` of the log, ``PATH`` as in
``--vary``), evaluates them through the same path as a grid sweep (:func:`graspcli.sweep.evaluate`:
an analyzer's vectorized hook, else point by point), and reports per analyzer

- the probability of a stable verdict with its 95 % Wilson score interval,
- the margin's quantiles (over the points where it is finite),
- each sampled field's Spearman rank correlation with the margin: which field moves the
  verdict most.

Kept apart from the grid sweep (:mod:`graspcli.sweep`), which it only calls.
"""

from __future__ import annotations

import math
import re

import numpy as np

from graspcli import FORMAT_VERSION, __version__
from graspcli.errors import SpecError
from graspcli.results import Group

#: z of the two-sided 95 % normal interval.
Z95 = 1.959963984540054
QUANTILES = (0.01, 0.05, 0.25, 0.5, 0.75, 0.95, 0.99)
MAX_SAMPLES = 10_000_000

_DIST = re.compile(r"^\s*(normal|uniform|lognormal)\s*\((.*)\)\s*$")


def parse_distribution(text: str, kind: str | None = None) -> tuple[str, tuple[float, float]]:
    """``normal(MEAN,SD)``, ``uniform(A,B)`` or ``lognormal(MU,SIGMA)`` (of ln x) → (name, params),
    SI (``kind`` "angle"/"length" lets MEAN, SD, A, B carry a unit; not the lognormal's)."""
    from graspcli.spec.expr import ExpressionError, parse_quantity

    m = _DIST.match(text)
    if m is None:
        raise SpecError(f"expected normal(MEAN,SD), uniform(A,B) or lognormal(MU,SIGMA), got {text!r}")
    name, args = m.group(1), [a for a in m.group(2).split(",")]
    if len(args) != 2:
        raise SpecError(f"{name}(...) takes two numbers, got {text!r}")
    try:
        a, b = (parse_quantity(v.strip(), None if name == "lognormal" else kind) for v in args)
    except ExpressionError as exc:
        raise SpecError(f"cannot read {text!r}: {exc}") from None
    if name in ("normal", "lognormal") and not b > 0:
        raise SpecError(f"{name}(...): the spread must be > 0, got {text!r}")
    if name == "uniform" and not b > a:
        raise SpecError(f"uniform(A,B) needs A < B, got {text!r}")
    return name, (a, b)


def make_sample_axes(spec, assignments: tuple[str, ...]):
    """The sampled fields as :class:`graspcli.sweep.Axis` (values empty) and their distributions."""
    from graspcli import sweep as sw
    from graspcli.spec.load import parse_yaml

    data = parse_yaml(spec.text, spec.source).data
    axes, dists, seen = [], [], {}
    try:
        for text in assignments:
            if "=" not in text:
                raise SpecError(f"expected PATH=normal(MEAN,SD) (or uniform, lognormal), got {text!r}")
            path, _, dist = text.partition("=")
            targets = sw.resolve(data, path.strip())
            kind = sw._unit_kind(targets[0])
            dists.append(parse_distribution(dist, kind))
            units = {"angle": "rad", "length": "m"}.get(kind or "") or sw.field_units(targets[0])
            axes.append(sw.Axis(path=path.strip(), targets=targets, values=np.zeros(0), units=units))
            for t in targets:
                if t in seen:
                    raise SpecError(f"{t} is sampled twice (by {seen[t]!r} and {path.strip()!r})")
                seen[t] = path.strip()
    except SpecError as exc:
        raise exc.with_file(spec.source) from None
    return axes, dists


def draw(dists, n: int, seed: int | None) -> np.ndarray:
    """(n, k) points: column j from distribution j, one generator (PCG64, ``seed``) for all."""
    rng = np.random.default_rng(seed)
    cols = []
    for name, (a, b) in dists:
        if name == "normal":
            cols.append(rng.normal(a, b, n))
        elif name == "uniform":
            cols.append(rng.uniform(a, b, n))
        else:
            cols.append(rng.lognormal(a, b, n))
    return np.stack(cols, axis=-1)


def wilson_interval(successes, n, z: float = Z95) -> tuple[float, float]:
    """The Wilson score interval of a binomial proportion: (low, high) for k successes of n."""
    if n <= 0:
        return math.nan, math.nan
    p = successes / n
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return max(0.0, centre - half), min(1.0, centre + half)


def spearman(x, y) -> float:
    """Spearman's rank correlation of x and y over the pairs where both are finite (NaN when
    fewer than 3 or either is constant)."""
    from scipy.stats import rankdata

    x, y = np.asarray(x, float), np.asarray(y, float)
    ok = np.isfinite(x) & np.isfinite(y)
    if ok.sum() < 3:
        return math.nan
    rx, ry = rankdata(x[ok]), rankdata(y[ok])
    sx, sy = rx.std(), ry.std()
    if sx == 0 or sy == 0:
        return math.nan
    return float(np.mean((rx - rx.mean()) * (ry - ry.mean())) / (sx * sy))


def run_sampled(spec, assignments: tuple[str, ...], n: int, seed: int | None = None,
                analyzers: tuple[str, ...] = (), jobs: int = 1, executor=None) -> Group:
    """Evaluate the analyzers at ``n`` sampled points and return the result tree (no provenance)."""
    from graspcli import sweep as sw
    from graspcli.pipeline import selected_analyses
    from graspcli.spec.load import parse_yaml

    if not 1 <= n <= MAX_SAMPLES:
        raise SpecError(f"-n must be between 1 and {MAX_SAMPLES}, got {n}")
    axes, dists = make_sample_axes(spec, assignments)
    points = draw(dists, n, seed)
    doc = parse_yaml(spec.text, spec.source)
    root = Group(attrs={"graspcli_version": __version__, "format_version": FORMAT_VERSION, "name": spec.name,
                        "kind": "sample", "spec_sha256": spec.sha256})
    root.group("spec", "the spec as read", sha256=spec.sha256).add("text", np.array(spec.text), "", "YAML text")
    sample = root.group("sample", f"{n} random points of {len(axes)} field(s)", n_points=int(n),
                        seed=-1 if seed is None else int(seed),
                        summary_attrs="n_points, seed, distributions",
                        distributions="; ".join(f"{a.path} ~ {d[0]}({d[1][0]:.6g}, {d[1][1]:.6g})"
                                                for a, d in zip(axes, dists)))
    fields = sample.group("fields", "the sampled values, one column per field")
    for k, axis in enumerate(axes):
        fields.add(f"{k}", points[:, k], axis.units, f"{axis.path} ({', '.join(axis.targets)})")
    for name in selected_analyses(spec, analyzers):
        figs, vectorized = sw.evaluate(spec, doc, name, axes, points, jobs=jobs, executor=executor)
        decided = ~np.isin(figs.verdict, ("invalid", "failed"))
        k_stable, n_ok = int(np.sum(figs.stable & decided)), int(np.sum(decided))
        low, high = wilson_interval(k_stable, n_ok)
        margin = figs.margin[decided]
        finite = margin[np.isfinite(margin)]
        q = np.quantile(finite, QUANTILES) if finite.size else np.full(len(QUANTILES), np.nan)
        rho = np.array([spearman(points[decided, k], margin) for k in range(len(axes))])
        most = int(np.nanargmax(np.abs(rho))) if np.any(np.isfinite(rho)) else -1
        g = root.group(name, f"the {name} analyzer at {n} sampled points", vectorized=vectorized)
        g.attrs.update({
            "probability_stable": k_stable / n_ok if n_ok else math.nan,
            "wilson_95": f"[{low:.4g}, {high:.4g}]", "wilson_low": low, "wilson_high": high,
            "stable_points": k_stable, "decided_points": n_ok, "invalid_or_failed": int(n - n_ok),
            "margin_name": figs.margin_name, "margin_units": figs.margin_units,
            "most_influential": axes[most].path if most >= 0 else "",
            "summary": "margin_quantiles, spearman",
            "summary_attrs": "probability_stable, wilson_95, stable_points, decided_points, invalid_or_failed, "
                             "most_influential, margin_name, vectorized",
        })
        g.add("verdict", figs.verdict, "", "verdict per point")
        g.add("stable", figs.stable, "", "stable per point")
        g.add("margin", figs.margin, figs.margin_units or "mixed", f"{figs.margin_name} per point")
        g.add("margin_quantiles", q, figs.margin_units or "mixed", "quantiles of the margin over the decided points",
              labels=(tuple(f"q{p:g}" for p in QUANTILES),))
        g.add("spearman", rho, "1", "Spearman rank correlation of each sampled field with the margin",
              labels=(tuple(a.path for a in axes),))
    return root
