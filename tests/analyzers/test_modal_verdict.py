"""The modal verdict record over random spatial systems I q̈ + C q̇ + K q = 0, against an
independent root computation.

Property (README "Verdicts and margins"): ``stable`` is asymptotic stability — true exactly
when every root of det(I s² + C s + K) = 0 has Re s < 0. Decided here by
``scipy.linalg.eigvals`` of the 2n × 2n companion matrix [[0, E], [−I⁻¹K, −I⁻¹C]] built from the
physical I, C, K this module generated (not from anything the analyzer stores). Systems whose
roots do not grow but do not all decay — undamped modes, zero roots damped by C — must read
"marginally stable" and not ``stable``; a drift (a zero root neither K nor C restrains) or a
direction of negative stiffness reads "unstable". Beside it: ``(margin > 0) == stable`` and a
non-empty ``reason`` starting with the verdict's first word.

The systems enter through the whole-hand matrices of ``source: contacts`` (docs/modal.md): the
grasp matrix W (given, or from contact positions), K_c = W⁺ K W⁺ᵀ and C_c = W⁺ C W⁺ᵀ, so that
W K_c Wᵀ = K for W of full row rank; I = blockdiag(J_o, m E) plus, for some, the links' inertia
G M_θ Gᵀ through a hand Jacobian (G = W J⁻ᵀ).
"""

from __future__ import annotations

import json
from collections import Counter

import numpy as np
import pytest
import scipy.linalg

from graspcli.pipeline import analyze
from graspcli.spec import load_spec

N_CASES = 100  # ten of each kind
DECIDES = 1e-5  # |Re s| / |s| beyond this decides a root; below 1e-9 it is on the imaginary axis

# (stiffness, damping) kinds and the verdict's first words they must give
KINDS = {
    ("definite", "definite"): "asymptotically stable",
    ("definite", "singular"): None,  # generic: decided by the roots (asymptotically stable as a rule)
    ("definite", "zero"): "marginally stable",  # undamped modes
    ("definite", "blind"): "marginally stable",  # C ⪰ 0 blind to one mode: it rings for ever
    ("semidefinite", "definite"): "marginally stable",  # zero roots damped by C: settles displaced
    ("semidefinite", "zero"): "unstable",  # drift: a double zero root with one mode shape
    ("semidefinite", "blind"): "unstable",  # C blind to a direction K does not restrain: drift
    ("indefinite", "definite"): "unstable",
    ("indefinite", "singular"): "unstable",
    ("indefinite", "zero"): "unstable",
}


def skew(p: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -p[2], p[1]], [p[2], 0.0, -p[0]], [-p[1], p[0], 0.0]])


def rows(M) -> list:
    return [[float(v) for v in r] for r in np.asarray(M)]


def random_rotation(rng, n: int) -> np.ndarray:
    Q, R = np.linalg.qr(rng.normal(size=(n, n)))
    return Q * np.sign(np.diag(R))


def system(rng: np.random.Generator, k_kind: str, c_kind: str, positions: bool, fingers: bool):
    """A random spec and its physical (I, C, K), kg·m² / kg, N·m·s/rad … / N·m/rad …, on q = (φ, x)."""
    P = rng.normal(size=(3, 3)) * 0.04  # three contacts, object frame, m
    W = np.block([[skew(p) for p in P], [np.eye(3)] * 3])  # 6 × 9: rows (M; F)
    mass = float(10 ** rng.uniform(-1, 0.3))
    X = rng.normal(size=(3, 3))
    J_o = (X @ X.T + 0.2 * np.eye(3)) * mass * 1e-3
    I = scipy.linalg.block_diag(J_o, mass * np.eye(3))
    hand = {}
    if fingers:  # the links' inertia moving with the object: full 6 × 6 I
        Jac = rng.normal(size=(9, 9)) * 0.05 + 0.1 * np.eye(9)
        Y = rng.normal(size=(9, 9))
        M_theta = (Y @ Y.T + np.eye(9)) * 1e-5
        G = W @ np.linalg.inv(Jac).T
        I = I + G @ M_theta @ G.T
        hand = {"jacobian": rows(Jac), "joint_inertia": rows(M_theta), "finger_inertia": True}
    # K and C in mass-normalised coordinates y = Lᵀq (I = L Lᵀ), then back: the spectrum is controlled
    L = np.linalg.cholesky(I)
    V = random_rotation(rng, 6)
    omega2 = 10 ** rng.uniform(2, 6, 6)  # 1/s²
    if k_kind == "semidefinite":
        omega2[: rng.integers(1, 4)] = 0.0
    elif k_kind == "indefinite":
        omega2[: rng.integers(1, 3)] *= -1
    K = L @ V @ np.diag(omega2) @ V.T @ L.T
    U = random_rotation(rng, 6)
    rates = 10 ** rng.uniform(-0.5, 2.5, 6)  # 1/s
    if c_kind == "singular":
        rates[: rng.integers(1, 5)] = 0.0
    Ct = U @ np.diag(rates) @ U.T
    if c_kind == "zero":
        Ct = np.zeros((6, 6))
    if c_kind == "blind":  # C̃ v = 0 for an eigenvector v of K̃: an undamped mode, or an unrestrained drift
        v = V[:, 0]
        Pv = np.eye(6) - np.outer(v, v)
        Ct = Pv @ Ct @ Pv
    C = L @ Ct @ L.T
    C, K = 0.5 * (C + C.T), 0.5 * (K + K.T)
    Wp = np.linalg.pinv(W)
    modal = {"source": "contacts", **hand}
    if positions:
        modal["contacts"] = [{"name": f"c{i + 1}", "position": [float(v) for v in p]} for i, p in enumerate(P)]
    else:
        modal["grasp_matrix"] = rows(W)
    modal["contact_stiffness"] = rows(0.5 * (Wp @ K @ Wp.T + (Wp @ K @ Wp.T).T))
    if c_kind != "zero":
        Cc = Wp @ C @ Wp.T
        modal["contact_damping"] = rows(0.5 * (Cc + Cc.T))
    data = {"format_version": 1, "name": "random-modal",
            "object": {"mass": mass, "inertia": rows(J_o)}, "modal": modal}
    spec = load_spec("<random>", text=json.dumps(data))  # JSON is YAML, and much faster to write
    return spec, I, C, K


def companion_roots(I, C, K) -> np.ndarray:
    """The 2n roots of det(I s² + C s + K) = 0 as the eigenvalues of [[0, E], [−I⁻¹K, −I⁻¹C]]."""
    n = I.shape[0]
    return scipy.linalg.eigvals(np.block([[np.zeros((n, n)), np.eye(n)],
                                          [-np.linalg.solve(I, K), -np.linalg.solve(I, C)]]))


def by_roots(s: np.ndarray) -> str | None:
    """'asymptotically stable' / 'unstable' when the roots decide, 'axis' when some lie on the
    imaginary axis and none grows, None inside the band between."""
    mag = np.abs(s)
    zero = mag <= 1e-6 * mag.max()  # defective zero roots split by ~√ε, well inside this
    ratio = np.where(zero, 0.0, s.real / np.where(zero, 1.0, mag))
    if np.any(ratio > DECIDES):
        return "unstable"
    if np.all(ratio < -DECIDES):
        return "asymptotically stable"
    if np.all((ratio < -DECIDES) | (np.abs(ratio) < 1e-9)):
        return "axis"
    return None


def check_record(a: dict) -> None:
    assert isinstance(a["stable"], bool)
    assert a["stable"] == (a["verdict"] == "asymptotically stable")
    assert (a["margin"] > 0) == a["stable"], (a["verdict"], a["margin"])
    first = a["verdict"].split()[0].rstrip(":;,")
    assert a["reason"] and a["reason"].startswith(first), a
    assert a["margin_units"] == "1/s" and a["margin_name"]


@pytest.fixture(scope="module")
def cases():
    rng = np.random.default_rng(1994)
    kinds = list(KINDS)
    out = []
    for i in range(N_CASES):
        k_kind, c_kind = kinds[i % len(kinds)]
        spec, I, C, K = system(rng, k_kind, c_kind, positions=bool(i % 2), fingers=(i % 3 == 0))
        out.append((k_kind, c_kind, analyze(spec)["modal"], I, C, K))
    return out


def test_stable_is_exactly_every_companion_root_decaying(cases):
    seen, skipped = Counter(), 0
    for k_kind, c_kind, res, I, C, K in cases:
        a = res.attrs
        check_record(a)
        # the analyzer assembled the system this module generated
        for name, M in (("K", K), ("C", C), ("I", I)):
            np.testing.assert_allclose(res[f"matrices/{name}"].data, M, rtol=0, atol=1e-9 * np.max(np.abs(M)) + 1e-300)
        s = companion_roots(I, C, K)
        decided = by_roots(s)
        if decided is None:
            skipped += 1
            continue
        assert a["stable"] == (decided == "asymptotically stable"), (k_kind, c_kind, decided, a["verdict"])
        if decided == "axis":
            expected = KINDS[(k_kind, c_kind)]
            assert expected in ("marginally stable", "unstable"), (k_kind, c_kind)
            # zero roots are semisimple exactly when there are as many as K has null directions
            # (Q(0) = K): more means a drift, which grows like t
            zero = int(np.sum(np.abs(s) <= 1e-6 * np.abs(s).max()))
            lam_K = np.linalg.eigvalsh(np.linalg.solve(np.linalg.cholesky(I), np.linalg.solve(np.linalg.cholesky(I), K).T))
            null_K = int(np.sum(np.abs(lam_K) <= 1e-9 * np.abs(lam_K).max()))
            assert (zero == null_K) == (expected == "marginally stable"), (zero, null_K, k_kind, c_kind)
        else:
            expected = decided
            if KINDS[(k_kind, c_kind)] is not None:
                assert KINDS[(k_kind, c_kind)] == decided, (k_kind, c_kind, decided)
        assert a["verdict"].startswith(expected), (k_kind, c_kind, a["verdict"])
        seen[expected] += 1
    assert skipped <= 3
    assert seen["asymptotically stable"] >= 15 and seen["marginally stable"] >= 25 and seen["unstable"] >= 40, seen


def test_the_stacked_sweep_kernel_gives_the_same_record(cases):
    """``graspcli sweep`` evaluates modal points stacked (``sweep_figures``): the same verdict,
    ``stable`` and margin sign at every one of the systems above."""
    from graspcli.analyzers.modal import sweep_figures

    I, C, K = (np.stack([c[j] for c in cases]) for j in (3, 4, 5))
    verdict, stable, margin, _, why = sweep_figures(I, C, K, np.ones(len(cases), bool))
    assert not any(why)
    for (_, _, res, *_), v, st, mg in zip(cases, verdict, stable, margin):
        a = res.attrs
        assert st == a["stable"] and (mg > 0) == st, (v, mg)
        assert v.split(":")[0] == a["verdict"].split(":")[0]
