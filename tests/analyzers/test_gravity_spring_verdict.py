"""The gravity-spring verdict record against the independent referee, over random grasps.

Property (README "Verdicts and margins"): ``stable`` is true exactly when the grasp is in
equilibrium and ∇²U(0) ≻ 0 (Theorem 1). Both conditions are decided here by
``gravity_spring_referee`` alone — finite differences of the potential energy U(u) of eqs. (1)–(3),
which imports nothing from graspcli — and compared with what the analyzer writes for a spec built
from the same grasp. Beside it: ``(margin > 0) == stable``, and ``reason`` is non-empty and starts
with the verdict's first word. Each test asserts the mix of verdicts it saw, so that it could fail.
"""

from __future__ import annotations

import math
from collections import Counter

import numpy as np
import pytest
import yaml

import gravity_spring_referee as ref
from graspcli.pipeline import analyze
from graspcli.spec import load_spec

# The referee's FD Hessian is good to ~1e-12 relative (test_gravity_spring_hessian.py); a point
# whose smallest scaled eigenvalue lies within this band of zero decides nothing and is skipped.
BAND = 1e-7
N_EQUILIBRIA = 200
N_UNBALANCED = 40


def spec_of(G: dict, *, beta_g: float | None = None, allow_unbalanced: bool = False, solve_delta_z: bool = False):
    """A gravity-spring spec of the referee grasp ``G`` (the default g = 9.8 m/s², as the referee)."""
    fingers = [{"stiffness": [float(v) for v in G["k"][i]],
                "contact": {"r": float(G["r"][i]), "alpha": float(G["alpha"][i])},
                "displacement": [float(v) for v in G["delta"][i]]} for i in range(len(G["r"]))]
    data = {"format_version": 1, "name": "random-gravity-spring", "object": {"mass": float(G["m"])},
            "gravity_spring": {"cog": {"r": float(G["r_g"]), "alpha": float(G["alpha_g"]),
                                       "beta": float(G["beta_g"] if beta_g is None else beta_g)},
                               "solve_delta_z": solve_delta_z, "fingers": fingers},
            "analyses": {"gravity-spring": {"sweep_points": 2, "allow_unbalanced": allow_unbalanced}}}
    return load_spec("<random>", text=yaml.safe_dump(data, sort_keys=False))


def referee_definiteness(G: dict) -> tuple[float, bool]:
    """(smallest eigenvalue of the scaled FD Hessian relative to its largest |λ|, Cholesky
    succeeds). The scaling is a congruence by block scales (translations, rotations) so that the
    band does not depend on units; Sylvester's law keeps the signs."""
    H = ref.fd_hessian(G)
    s_p = np.trace(H[:3, :3]) / 3
    s_phi = np.max(np.abs(H[3:, 3:]))
    D = np.array([s_p ** -0.5] * 3 + [s_phi ** -0.5] * 3)
    Hs = D[:, None] * H * D[None, :]
    lam = np.linalg.eigvalsh(Hs)
    try:
        np.linalg.cholesky(Hs)
        chol = True
    except np.linalg.LinAlgError:
        chol = False
    return float(lam[0] / np.max(np.abs(lam))), chol


def referee_balanced(G: dict) -> bool:
    """∇U(0) = 0 (eqs. 4–6) by the referee's FD gradient, to its accuracy."""
    return bool(np.max(np.abs(ref.fd_gradient(G))) < 1e-9 * G["m"] * G["g"])


def check_record(a: dict) -> None:
    """The record's own rules: margin > 0 exactly where stable, a reason led by the verdict."""
    assert isinstance(a["stable"], bool) and a["stable"] == (a["verdict"] == "stable")
    assert (a["margin"] > 0) == a["stable"], a
    first = a["verdict"].split()[0].rstrip(":;,")
    assert a["reason"] and a["reason"].startswith(first), a
    assert a["margin_name"] and a["margin_units"]


@pytest.fixture(scope="module")
def equilibria():
    """Random equilibrium grasps of 3–6 fingers, COG anywhere on its sphere; every third with a
    large internal force, which makes c̃ ≤ 0 (never stable) likely."""
    rng = np.random.default_rng(20261216)
    out = []
    for i in range(N_EQUILIBRIA):
        internal = None if i % 3 else float(rng.uniform(20, 200))
        out.append(ref.random_equilibrium_grasp(rng, 3 + i % 4, internal=internal))
    return out


def test_stable_is_exactly_equilibrium_and_a_positive_definite_fd_hessian(equilibria):
    seen, skipped = Counter(), 0
    for G in equilibria:
        assert referee_balanced(G)
        rel, chol = referee_definiteness(G)
        a = analyze(spec_of(G))["gravity-spring"].attrs
        check_record(a)
        assert a["equilibrium"] is True
        seen[a["verdict"]] += 1
        if abs(rel) <= BAND:
            skipped += 1
            continue
        assert chol == (rel > 0)
        assert a["stable"] == (rel > 0), (a["reason"], rel)
        assert a["verdict"] == ("stable" if rel > 0 else "unstable"), (a["reason"], rel)
    assert skipped <= 2
    # both verdicts, in numbers that make the comparison mean something
    assert seen["stable"] >= 40 and seen["unstable"] >= 40, seen


def test_cog_on_the_cone_is_marginal_and_the_fd_hessian_is_singular_there(equilibria):
    """The undecided verdict: the COG put at the analyzer's β_g* of a cone-shaped region. The
    referee confirms that its Hessian is singular there (to its accuracy) and definite just
    outside the cone, indefinite just inside."""
    cones = 0
    for G in equilibria:
        first = analyze(spec_of(G))["gravity-spring"].attrs
        if first["region"] != "cone":
            continue
        star = float(first["beta_g_star"])
        # moving the COG moves the moment of its weight (M_x, M_y only): δ_z re-balances it
        a = analyze(spec_of(G, beta_g=star, solve_delta_z=True))["gravity-spring"].attrs
        check_record(a)
        assert a["verdict"] == "marginal" and a["stable"] is False and a["margin"] <= 0
        assert a["equilibrium"] is True
        # δ_z does not enter ∇²U(0) (test_gravity_spring_hessian.py): the referee needs only the new COG
        rel_on, _ = referee_definiteness(dict(G, p_g=ref.cog(G["r_g"], G["alpha_g"], star)))
        assert abs(rel_on) < 1e-6, rel_on
        for step, sign in ((+1e-3, +1), (-1e-3, -1)):
            rel, _ = referee_definiteness(dict(G, p_g=ref.cog(G["r_g"], G["alpha_g"], star + step)))
            assert np.sign(rel) == sign, (step, rel)
        cones += 1
        if cones == 12:
            break
    assert cones == 12


def test_unbalanced_state_is_never_stable_and_its_margin_is_not_positive():
    """allow_unbalanced: u = 0 is no equilibrium, so whatever the Hessian says the grasp is not
    stable; the sample holds states whose FD Hessian is positive definite (equilibrium is the
    only condition that fails) and states where it is not."""
    rng = np.random.default_rng(4242)
    hessian_pd = Counter()
    for i in range(N_UNBALANCED):
        G = ref.random_equilibrium_grasp(rng, 3 + i % 4, internal=None if i % 3 else float(rng.uniform(20, 200)))
        G["delta"] = G["delta"] + rng.normal(0, 2e-3, G["delta"].shape)  # in-plane and vertical imbalance
        assert not referee_balanced(G)
        rel, _ = referee_definiteness(G)
        a = analyze(spec_of(G, allow_unbalanced=True))["gravity-spring"].attrs
        check_record(a)
        assert a["equilibrium"] is False and a["stable"] is False and a["margin"] <= 0
        assert a["verdict"] == "not an equilibrium"
        if abs(rel) > BAND:
            hessian_pd[rel > 0] += 1
            # the reason still says what Theorem 1 alone gives, and it matches the referee
            assert f"alone says {'stable' if rel > 0 else 'unstable'}" in a["reason"], a["reason"]
    assert hessian_pd[True] >= 10 and hessian_pd[False] >= 5, hessian_pd
