"""Proof tests of the wrench-space kernels: Nguyen's two-contact condition, frictionless
closure needs four planar contacts, the LP and the hull agree, invariances, the disc closed form."""

from __future__ import annotations

import math

import numpy as np
import pytest

from graspcli.analyzers import wrench_space as ws
from tests.analyzers.closure_cases import disc_contacts, disc_epsilon, epsilon, random_unit


def _planar_wrenches(p, n, mu, L=None):
    p, n = np.asarray(p, float), np.asarray(n, float)
    L = ws.default_torque_length(p, np.zeros(p.shape[:-2] + (2,))) if L is None else L
    W = ws.primitive_wrenches(p, n, mu, np.zeros(p.shape[:-2] + (2,)), L)
    return W.reshape(W.shape[:-3] + (-1, 3))


def _angle(a, b):
    return np.arccos(np.clip(np.sum(a * b, axis=-1), -1, 1))


def test_two_planar_point_contacts_are_in_closure_iff_the_line_between_them_lies_inside_both_cones():
    rng = np.random.default_rng(1)
    P = 400
    p = rng.uniform(-1, 1, size=(P, 2, 2))
    mu = rng.uniform(0.05, 1.5, size=(P, 2))
    d = p[:, 1] - p[:, 0]
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    # normals turned from the joining line by random angles, so that both outcomes are common
    a = rng.uniform(-1.3, 1.3, size=(P, 2))
    rot = lambda v, t: np.stack([np.cos(t) * v[:, 0] - np.sin(t) * v[:, 1], np.sin(t) * v[:, 0] + np.cos(t) * v[:, 1]], -1)
    n = np.stack([rot(d, a[:, 0]), rot(-d, a[:, 1])], axis=1)
    half = np.arctan(mu)
    # Nguyen: the segment p1→p2 inside cone 1 (about n1) and p2→p1 inside cone 2
    slack = np.minimum(half[:, 0] - _angle(d, n[:, 0]), half[:, 1] - _angle(-d, n[:, 1]))
    keep = np.abs(slack) > 1e-3  # away from the boundary, where either answer is right
    expected = slack[keep] > 0
    W = _planar_wrenches(p[keep], n[keep], mu[keep])
    lp, _, _ = ws.positive_span(W)
    eps = ws.hull_quality(W)[0]
    assert 40 < expected.sum() < keep.sum() - 40  # both outcomes well represented
    np.testing.assert_array_equal(lp, expected)
    np.testing.assert_array_equal(eps > 1e-9, expected)


def test_three_frictionless_planar_contacts_are_never_in_closure_and_four_can_be():
    rng = np.random.default_rng(2)
    p = rng.uniform(-1, 1, size=(300, 3, 2))
    n = random_unit(rng, 900, 2).reshape(300, 3, 2)
    W = _planar_wrenches(p, n, np.zeros((300, 3)))
    lp, _, rank = ws.positive_span(W)
    assert not lp.any()
    assert np.all(ws.hull_quality(W)[0] <= 1e-12)
    assert (rank == 3).sum() > 250  # not for want of rank: three vectors cannot positively span R³
    # four: the Appendix F placement (normals at ±60°, ±120°, meeting in pairs at (±L_o/2, 0))
    a = np.radians([60, -60, 120, -120])
    centre = np.array([[0.01, 0], [0.01, 0], [-0.01, 0], [-0.01, 0]])
    out = np.stack([np.cos(a), np.sin(a)], -1)
    p4 = centre + 0.01 * out
    lp4, t4, rank4 = ws.positive_span(_planar_wrenches(p4, -out, np.zeros(4)))
    assert lp4 and rank4 == 3 and t4 == pytest.approx(1.0)  # equal normal forces balance


def test_lp_and_hull_agree_on_random_planar_and_spatial_grasps():
    rng = np.random.default_rng(3)
    for d, n_c, edges in ((2, 3, 8), (2, 4, 8), (3, 3, 6), (3, 4, 4)):
        P = 120
        p = rng.uniform(-1, 1, size=(P, n_c, d))
        # normals roughly towards the centroid, so that both outcomes occur
        n = -p + 0.8 * rng.normal(size=p.shape)
        n /= np.linalg.norm(n, axis=-1, keepdims=True)
        mu = rng.uniform(0.0, 1.5, size=(P, n_c))
        c = np.zeros((P, d))
        W = ws.primitive_wrenches(p, n, mu, c, ws.default_torque_length(p, c), edges)
        W = W.reshape(P, -1, W.shape[-1])
        lp, _, _ = ws.positive_span(W)
        eps = ws.hull_quality(W)[0]
        clear = np.abs(eps) > 1e-7
        assert 8 < lp[clear].sum() < clear.sum() - 8, (d, n_c)
        np.testing.assert_array_equal(lp[clear], eps[clear] > 0)
        if d == 2:
            fast, _ = ws.planar_hull_quality(W)
            np.testing.assert_allclose(fast, eps, rtol=1e-9, atol=1e-12)


def test_vectorized_planar_hull_gives_qhulls_distance_and_facet_normal():
    rng = np.random.default_rng(4)
    pts = rng.normal(size=(200, 6, 3))
    d_q, u_q, _ = ws.hull_quality(pts)
    d_v, u_v = ws.planar_hull_quality(pts)
    np.testing.assert_allclose(d_v, d_q, rtol=1e-10, atol=1e-12)
    inside = d_q > 1e-6
    np.testing.assert_allclose(u_v[inside], u_q[inside], atol=1e-8)


def test_flat_point_sets_have_zero_distance_and_no_direction():
    flat = np.array([[[1.0, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0]]])
    few = np.array([[[1.0, 0, 0], [-1, 0, 0]]])  # one planar contact's two edges
    for pts in (flat, few):
        for d, u in (ws.planar_hull_quality(pts), ws.hull_quality(pts)[:2]):
            assert d[0] == 0 and np.all(np.isnan(u[0]))


@pytest.mark.parametrize("n", [3, 4, 5, 7])
@pytest.mark.parametrize("mu", [0.05, 0.3, 0.8, 1.0, 2.5, 6.0])
def test_epsilon_of_equally_spaced_disc_contacts_follows_the_closed_form(n, mu):
    p, nrm = disc_contacts(n, radius=0.03, phase=0.4)
    assert epsilon(p, nrm, mu) == pytest.approx(disc_epsilon(n, mu), rel=1e-9)
    W = _planar_wrenches(p, nrm, np.full(n, mu))
    assert float(ws.planar_hull_quality(W)[0]) == pytest.approx(disc_epsilon(n, mu), rel=1e-9)


@pytest.mark.parametrize("scale", [0.25, 0.5, 2.0, 10.0])
def test_epsilon_scales_with_the_torque_length_as_the_closed_form_says(scale):
    R, mu, n = 0.03, 0.7, 3
    p, nrm = disc_contacts(n, radius=R)
    L = R * scale  # moments enter as τ/L: the disc's moment arm becomes c = μ R / L
    got = epsilon(p, nrm, mu, L=L)
    assert got == pytest.approx(disc_epsilon(n, mu, c=mu * R / L), rel=1e-9)
    # a longer L shrinks the moment axis: ε cannot grow
    assert got <= epsilon(p, nrm, mu, L=R * scale / 2) + 1e-12


def test_epsilon_is_invariant_under_contact_reordering_and_object_frame_rotation():
    rng = np.random.default_rng(5)
    for d in (2, 3):
        for _ in range(10):
            n_c = 4
            p = rng.uniform(-1, 1, size=(n_c, d))
            n = -p + 0.3 * rng.normal(size=p.shape)
            n /= np.linalg.norm(n, axis=-1, keepdims=True)
            mu = rng.uniform(0.3, 1.0, size=n_c)
            ref = epsilon(p, n, mu, edges=8)
            perm = rng.permutation(n_c)
            assert epsilon(p[perm], n[perm], mu[perm], edges=8) == pytest.approx(ref, rel=1e-9, abs=1e-12)
            Q, _ = np.linalg.qr(rng.normal(size=(d, d)))
            if d == 2:
                assert epsilon(p @ Q.T, n @ Q.T, mu) == pytest.approx(ref, rel=1e-9, abs=1e-12)
    # spatial: a pyramid's edges turn with the tangent basis the kernel picks, so rotation
    # invariance is exact for frictionless contacts (seven or more can be in closure in space)
    for _ in range(5):
        p = rng.uniform(-1, 1, size=(9, 3))
        n = -p + 0.3 * rng.normal(size=p.shape)
        n /= np.linalg.norm(n, axis=-1, keepdims=True)
        Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        Q *= np.sign(np.linalg.det(Q))
        ref = epsilon(p, n, 0.0)
        assert epsilon(p @ Q.T, n @ Q.T, 0.0) == pytest.approx(ref, rel=1e-9, abs=1e-12)
        perm = rng.permutation(9)
        assert epsilon(p[perm], n[perm], 0.0) == pytest.approx(ref, rel=1e-9, abs=1e-12)


def test_spatial_epsilon_increases_to_its_limit_as_the_cone_is_linearised_more_finely():
    n, mu = 3, 0.8
    p, nrm = disc_contacts(n, radius=1.0, dimension=3)
    eps = {m: epsilon(p, nrm, mu, edges=m) for m in (4, 8, 16, 32)}  # Qhull in 6-D: keep m small
    values = list(eps.values())
    # nested pyramids (each edge set contains the previous): ε never decreases
    assert all(b >= a - 1e-12 for a, b in zip(values, values[1:]))
    # the m-edge pyramid holds the cone of μ cos(π/m), which holds the 32-edge pyramid of it
    for m, e in eps.items():
        assert e >= epsilon(p, nrm, mu * math.cos(math.pi / m), edges=32) - 1e-12
    # the gaps shrink like the linearisation error 1 − cos(π/m) ~ 1/m²
    gaps = [b - a for a, b in zip(values, values[1:])]
    assert gaps[-1] < gaps[0] / 4
    # restricted to the plane the pyramid with edges at ±t is the planar cone: ε ≤ the planar closed form
    assert values[-1] <= disc_epsilon(n, mu) + 1e-12


def test_soft_contacts_add_torsional_resistance_and_gamma_zero_is_a_point_contact():
    p, nrm = disc_contacts(3, radius=1.0, dimension=3)
    point = epsilon(p, nrm, 0.5, edges=8)
    assert epsilon(p, nrm, 0.5, edges=8, gamma=np.zeros(3)) == pytest.approx(point)
    assert epsilon(p, nrm, 0.5, edges=8, gamma=np.full(3, 0.2)) > point + 1e-6


def test_cone_edges_lie_on_the_cone_and_the_effective_cone_inside_the_pyramid():
    rng = np.random.default_rng(6)
    n = random_unit(rng, 50, 3)
    mu = rng.uniform(0.1, 2, size=50)
    E = ws.cone_edges(n, mu, 7)
    fn = np.einsum("ekd,ed->ek", E, n)
    ft = np.linalg.norm(E - fn[..., None] * n[:, None], axis=-1)
    np.testing.assert_allclose(fn, 1.0)
    np.testing.assert_allclose(ft, np.broadcast_to(mu[:, None], ft.shape))
    assert ws.effective_mu(1.0, 7, 3) == pytest.approx(math.cos(math.pi / 7))


def test_cone_ratio_of_forces_inside_on_and_outside_the_cone():
    n = np.array([[0.0, 1.0], [0.0, 1.0], [0.0, 1.0], [0.0, 1.0]])
    f = np.array([[0.2, 1.0], [0.5, 1.0], [0.8, 1.0], [0.0, -1.0]])
    fn, ft, ratio, margin = ws.cone_ratio(f, n, np.full(4, 0.5))
    np.testing.assert_allclose(ratio[:3], [0.4, 1.0, 1.6])
    np.testing.assert_allclose(margin, [0.3, 0.0, -0.3, -1.0])
    assert np.isnan(ratio[3])
