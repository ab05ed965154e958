"""Robustness by sampling: distributions, the Wilson interval's coverage on a case with a known
probability, rank correlations, and sampled sweeps through every kind of analyzer path."""

from __future__ import annotations

import io
import math

import numpy as np
import pytest
from rich.console import Console
from scipy.stats import norm

from graspcli import sampling
from graspcli.cli import Environment, run
from graspcli.errors import SpecError
from graspcli.spec import load_spec
from conftest import SPECS

THREE = SPECS / "closure_three_finger_frictional.yaml"


def _spec(path):
    return load_spec(str(path))


def test_wilson_interval_matches_its_closed_form_values():
    low, high = sampling.wilson_interval(0, 10)
    assert low == 0.0 and high == pytest.approx(0.27753, abs=1e-5)
    low, high = sampling.wilson_interval(5, 10)
    assert (low, high) == pytest.approx((0.23659, 0.76341), abs=1e-5)


def test_the_wilson_interval_covers_the_true_probability_of_closure_about_95_percent_of_the_time():
    # ε > 0 exactly for μ > tan 30° (docs/closure.md): with μ ~ normal(0.6, 0.1) the probability
    # of a stable verdict is Φ((0.6 − tan 30°)/0.1)
    p_true = norm.cdf((0.6 - math.tan(math.pi / 6)) / 0.1)
    spec = _spec(THREE)
    covered = 0
    for seed in range(40):
        g = sampling.run_sampled(spec, ("contacts.mu=normal(0.6,0.1)",), 400, seed)["closure"]
        covered += g.attrs["wilson_low"] <= p_true <= g.attrs["wilson_high"]
    assert covered >= 34  # binomial(40, 0.95): P(covered < 34) ≈ 0.3 %


def test_sampling_is_reproducible_by_seed_and_the_margin_is_monotone_in_mu():
    spec = _spec(THREE)
    a = sampling.run_sampled(spec, ("contacts.mu=uniform(0.2,1.2)",), 300, 7)
    b = sampling.run_sampled(spec, ("contacts.mu=uniform(0.2,1.2)",), 300, 7)
    np.testing.assert_array_equal(a["closure/margin"].data, b["closure/margin"].data)
    g = a["closure"]
    assert g["spearman"].data[0] == pytest.approx(1.0)  # ε_L1 increases with μ
    assert g.attrs["most_influential"] == "contacts.mu"
    q = g["margin_quantiles"].data
    assert np.all(np.diff(q) >= 0)
    mu = a["sample/fields/0"].data
    assert g.attrs["probability_stable"] == pytest.approx(np.mean(mu > math.tan(math.pi / 6)), abs=1 / 300)


def test_invalid_points_are_counted_apart_from_the_probability():
    g = sampling.run_sampled(_spec(THREE), ("contacts.mu=normal(0.1,0.2)",), 500, 3)["closure"]
    bad = g.attrs["invalid_or_failed"]
    assert 50 < bad < 450  # μ < 0 is not a friction coefficient
    assert g.attrs["decided_points"] == 500 - bad


def test_a_field_the_analyzer_does_not_stack_is_sampled_point_by_point():
    g = sampling.run_sampled(_spec(SPECS / "example1.yaml"), ("fingers[0].contact.kappa_object=normal(100,30)",),
                             20, 1, analyzers=("sliding",))["sliding"]
    assert g.attrs["decided_points"] == 20
    assert np.isfinite(g["margin"].data).all()


@pytest.mark.parametrize("text, fragment", [("normal(1)", "two numbers"), ("normal(1,-2)", "spread must be > 0"),
                                            ("uniform(2,1)", "A < B"), ("beta(1,2)", "expected normal")])
def test_bad_distributions_are_usage_errors(text, fragment):
    with pytest.raises(SpecError, match=fragment):
        sampling.parse_distribution(text)


def _cli(args):
    out, err = io.StringIO(), io.StringIO()
    env = Environment(stdout=Console(file=out, width=120), stderr=Console(file=err, width=200))
    return run(args, env), out.getvalue(), err.getvalue()


def test_cli_sampled_sweep_reports_probability_and_writes_hdf5(tmp_path):
    import h5py

    out = tmp_path / "s.h5"
    code, text, err = _cli(["sweep", str(THREE), "--sample", "contacts.mu=lognormal(-0.5,0.3)", "-n", "200",
                            "--seed", "2", "-o", str(out)])
    assert code == 0, err
    assert "probability_stable" in text and "wilson_95" in text
    with h5py.File(out) as h5:
        assert h5.attrs["kind"] == "sample" and h5["closure/margin"].shape == (200,)
    code, _, err = _cli(["sweep", str(THREE), "--sample", "contacts.mu=normal(0.6,0.1)", "--vary",
                         "contacts.mu=0:1:3"])
    assert code == 2 and "not with --vary" in err
    code, _, err = _cli(["sweep", str(THREE), "--sample", "contacts.nu=normal(0.6,0.1)"])
    assert code == 2 and "contacts.nu" in err
