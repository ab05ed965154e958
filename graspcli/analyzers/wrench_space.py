"""Friction cones, primitive wrenches, force closure and the Ferrari–Canny grasp quality.

Kernels of the ``closure`` analyzer (docs/closure.md), numpy on stacks: contacts on the
second-last axis (positions, inward normals ``(..., n, d)``, d = 2 planar or 3 spatial),
primitive wrenches ``(..., K, D)`` (D = 3 planar: (f_x, f_y, τ/L); D = 6 spatial:
(f, τ/L)). Every force is per unit normal force (N/N = 1) and every moment is divided by the
torque length L (m), so a wrench-space distance is dimensionless: ε = 0.3 means the contacts,
pushing with normal forces that sum to 1 N (L1) or are each at most 1 N (L∞), can resist any
disturbance of 0.3 N, or 0.3·L N·m, or a combination of that norm.

Cones. A Coulomb cone |f_t| ≤ μ f_n is linearised by m edges f = n + μ (cos θ_k t₁ + sin θ_k t₂),
θ_k = 2πk/m: the inscribed pyramid, which contains the cone of friction μ cos(π/m) — the
linearisation never claims closure that the true cone lacks, and it loses at most the factor
cos(π/m) of μ. Planar cones are exact with their two edges n ± μ t. A soft contact (spatial
only) adds the torsional moments ±γ f_n about the normal (γ in m): the hull of the m edges and
the two pure-torsion wrenches is inscribed in the elliptic soft-finger set
|f_t|²/μ² + m_n²/γ² ≤ f_n².

Force closure (Nguyen; Murray–Li–Sastry Prop. 5.2): the primitive wrenches positively span
R^D, i.e. they span R^D and some strictly positive combination of them is zero — exactly
Yamada App. F's condition on the matrix of eq. (A33) for frictionless contacts. Equivalently
the origin lies strictly inside their convex hull, whose distance to the hull's boundary is
Ferrari–Canny's ε_L1.
"""

from __future__ import annotations

import itertools
import math
from functools import lru_cache

import numpy as np

#: Most points ((edges + 1)^contacts) of the Minkowski sum of the per-contact wrench sets whose
#: hull ε_L∞ is computed on, by default: planar (3-D hulls, milliseconds) and spatial (6-D hulls:
#: Qhull takes about a second per 100 points there); larger grasps report ε_L∞ as NaN.
LINF_MAX_POINTS = {2: 4096, 3: 300}


# --- cones and wrenches -------------------------------------------------------------------------


def planar_tangent(normal) -> np.ndarray:
    """t = R(π/2) n: the tangent of each planar contact (..., 2), unit when n is."""
    n = np.asarray(normal, float)
    return np.stack([-n[..., 1], n[..., 0]], axis=-1)


def tangent_basis(normal) -> np.ndarray:
    """Two unit tangents (t₁, t₂) of each spatial unit normal, right-handed with n: (..., 3) → (..., 2, 3).

    t₁ is the normalised component of the world axis least aligned with n orthogonal to n, so
    the basis is continuous in n away from the switch between axes."""
    n = np.asarray(normal, float)
    axis = np.argmin(np.abs(n), axis=-1)
    e = np.zeros_like(n)
    np.put_along_axis(e, axis[..., None], 1.0, axis=-1)
    t1 = e - np.sum(e * n, axis=-1, keepdims=True) * n
    t1 /= np.linalg.norm(t1, axis=-1, keepdims=True)
    t2 = np.cross(n, t1)
    return np.stack([t1, t2], axis=-2)


def cone_edges(normal, mu, edges: int = 8) -> np.ndarray:
    """Edge forces of the linearised friction cones, per unit normal force (1).

    Planar (``normal`` (..., n, 2)): the exact cone's two edges n ± μ t, (..., n, 2, 2).
    Spatial ((..., n, 3)): ``edges`` = m edges n + μ (cos θ_k t₁ + sin θ_k t₂), θ_k = 2πk/m,
    (..., n, m, 3). ``mu`` (..., n) ≥ 0; μ = 0 gives m copies of n (a frictionless contact).
    """
    n = np.asarray(normal, float)
    mu = np.asarray(mu, float)[..., None, None]
    if n.shape[-1] == 2:
        t = planar_tangent(n)[..., None, :]
        sign = np.array([1.0, -1.0])[:, None]
        return n[..., None, :] + mu * sign * t
    theta = 2 * math.pi * np.arange(edges) / edges
    T = tangent_basis(n)  # (..., n, 2, 3)
    ring = np.cos(theta)[:, None] * T[..., 0:1, :] + np.sin(theta)[:, None] * T[..., 1:2, :]  # (..., n, m, 3)
    return n[..., None, :] + mu * ring


def effective_mu(mu, edges: int, dimension: int) -> np.ndarray:
    """μ cos(π/m): the friction of the largest circular cone inside the m-edge pyramid (spatial);
    μ itself for planar cones, which two edges describe exactly."""
    mu = np.asarray(mu, float)
    return mu if dimension == 2 else mu * math.cos(math.pi / edges)


def contact_wrenches(positions, forces, center, torque_length) -> np.ndarray:
    """Wrenches (f, τ/L) of forces applied at contact points, about ``center``.

    ``positions`` (..., n, d) m, ``forces`` (..., n, k, d) (k forces per contact; N or per unit
    normal force), ``center`` (..., d) m, ``torque_length`` L (...) m > 0. Planar (d = 2):
    τ = (p − c) × f (scalar), wrench (..., n, k, 3); spatial: (..., n, k, 6).
    """
    p = np.asarray(positions, float) - np.asarray(center, float)[..., None, :]
    f = np.asarray(forces, float)
    L = np.asarray(torque_length, float)[..., None, None]
    r = p[..., None, :]
    if p.shape[-1] == 2:
        tau = r[..., 0] * f[..., 1] - r[..., 1] * f[..., 0]
        return np.concatenate([f, (tau / L)[..., None]], axis=-1)
    tau = np.cross(np.broadcast_to(r, f.shape), f)
    return np.concatenate([f, tau / L[..., None]], axis=-1)


def primitive_wrenches(positions, normals, mu, center, torque_length, edges: int = 8, gamma=None) -> np.ndarray:
    """The primitive contact wrenches of the linearised cones, per contact: (..., n, E, D).

    E = 2 (planar) or m (spatial), plus 2 for spatial grasps with soft contacts: the wrenches
    (n, ±γ n / L) of the torsional moments, γ in m (``gamma`` (..., n), 0 for contacts that are
    not soft; the two then repeat the normal, which changes no hull). Units: 1 (per unit
    normal force; moments divided by L). See :func:`cone_edges`, :func:`contact_wrenches`.
    """
    normals = np.asarray(normals, float)
    W = contact_wrenches(positions, cone_edges(normals, mu, edges), center, torque_length)
    if gamma is None or normals.shape[-1] == 2:
        return W
    gamma = np.asarray(gamma, float)
    if not np.any(gamma):
        return W
    base = contact_wrenches(positions, normals[..., None, :], center, torque_length)  # (..., n, 1, 6)
    twist = (gamma / np.asarray(torque_length, float)[..., None])[..., None, None] * normals[..., None, :]
    sign = np.array([1.0, -1.0])[:, None]
    soft = np.concatenate([np.repeat(base[..., :3], 2, axis=-2), base[..., 3:] + sign * twist], axis=-1)
    return np.concatenate([W, soft], axis=-2)


def default_torque_length(positions, center) -> np.ndarray:
    """L = the largest distance from the centre of mass to a contact (m), (..., n, d) → (...)."""
    p = np.asarray(positions, float) - np.asarray(center, float)[..., None, :]
    return np.max(np.linalg.norm(p, axis=-1), axis=-1)


# --- the exact test: a linear program -------------------------------------------------------------


def positive_span(W, rtol: float = 1e-9) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Do the columns of each ``W`` (..., K, D) — the rows here — positively span R^D?

    The linear program (scipy HiGHS) max t s.t. Σ λ_k w_k = 0, Σ λ_k = 1, λ_k ≥ t, t ≤ 1/K:
    t* > 0 iff a strictly positive combination of the wrenches is zero; with rank W = D this is
    force closure. Returns (closure bool (...), t*·K (...) — 1 when the equal weights balance,
    ≤ 0 when no positive combination does, NaN when the LP is infeasible, i.e. the origin is
    outside the hull — and rank (...)). The stack's LPs are solved together, as blocks of
    stacked block-diagonal LPs (:func:`positive_span_many`).
    """
    W = np.asarray(W, float)
    batch, (K, D) = W.shape[:-2], W.shape[-2:]
    closure, t_star, rank = positive_span_many([W.reshape((-1, K, D))], rtol)[0]
    return closure.reshape(batch), t_star.reshape(batch), rank.reshape(batch)


#: Stage 1 of :func:`positive_span_many` takes a block's t*·K from the stacked relaxed LP when it
#: exceeds this (1) and that block's solution is feasible for the block's own LP (Σ λ = 1 and
#: Σ λ_k w_k = 0 within :data:`_LP_FEASIBLE`); smaller values — the origin on or beyond the hull's
#: boundary — are decided by stage 2 or by the block's own LP.
_LP_POSITIVE = 1e-6
#: Largest |Σ λ − 1| and |Σ λ_k w_k / scale|_∞ of a stage-1 solution taken as feasible for the
#: block's own LP: HiGHS's primal feasibility tolerance (1e-7, absolute).
_LP_FEASIBLE = 1e-7
#: Stage 2 of :func:`positive_span_many` declares a block's LP infeasible when a dual vector y
#: separates the origin from the scaled wrenches by this margin: y·w_k ≥ δ |y|₁ for every k
#: (or ≤ −δ |y|₁), so every convex combination misses Σ λ_k w_k = 0 by at least δ in some
#: component (|y·v| ≤ |y|₁ |v|_∞): 100 times the tolerance within which HiGHS accepts a point.
_LP_SEPARATED = 1e-5
#: Most variables of one stacked LP (:func:`_chunks`).
_LP_CHUNK = 3000
#: Stacked LPs with at most this many matrix entries go to HiGHS as dense matrices.
_DENSE_ENTRIES = 20_000


def positive_span_many(Ws, rtol: float = 1e-9) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """:func:`positive_span` of each wrench stack in ``Ws`` (arrays (P_j, K_j, D_j), shapes free),
    every grasp's linear program solved in stacked LPs — two for each :data:`_LP_CHUNK`
    variables' worth of grasps — instead of one LP per grasp.

    Each grasp's LP (:func:`positive_span`, on its wrenches divided by their largest entry) is a
    block of a block-diagonal LP; the blocks share no variable, so the stacked optimum is every
    block's optimum. The stacked LP must be feasible whatever the grasps, so:

    1. Relaxed LP, max Σ t_b s.t. Σ_k λ_bk w_bk = 0, Σ_k λ_bk ≤ 1, λ_bk ≥ t_b, λ ≥ 0,
       t_b ≤ 1/K_b: feasible (λ = 0, t = 0) and bounded. A relaxation, so its value per block
       is at least the block's t*; a block is taken from here when t·K > :data:`_LP_POSITIVE`
       and its solution is a feasible point of the block's own LP (Σ λ = 1 and Σ λ_k w_k = 0
       within :data:`_LP_FEASIBLE`, checked), which makes that value the block's optimum. (In
       exact arithmetic every block with t* > 0 qualifies: a point with t > 0 and Σ λ < 1
       scales to Σ λ = 1 with a larger t.) Blocks whose own LP is infeasible, or whose t* is 0,
       have value 0 here.
    2. Phase 1 for the others, min Σ_b |s_b|₁ s.t. Σ_k λ_bk w_bk + s_b⁺ − s_b⁻ = 0,
       Σ_k λ_bk = 1, λ, s ≥ 0 (always feasible): the duals y_b of a block's wrench rows are
       checked in numpy as a separating certificate (:data:`_LP_SEPARATED`); a certified
       block's own LP is infeasible: t* NaN.
    3. Any other block — the origin on the hull's boundary or within tolerance of it, or a
       stacked LP that did not solve — gets its own LP (:func:`_block_lp`), as before stacking;
       so does a block left alone before stage 1 or 2 (a stacked LP of one costs as much).

    Returns per array (closure bool (P_j,), t*·K (P_j,), rank (P_j,)), as :func:`positive_span`.
    """
    Ws = [np.asarray(W, float) for W in Ws]
    scaled, ranks, t_star = [], [], []
    for W in Ws:
        P, K, D = W.shape
        scale = np.maximum(np.max(np.abs(W), axis=(-2, -1), initial=0.0), np.finfo(float).tiny)
        w = W / scale[:, None, None]
        s = np.linalg.svd(w, compute_uv=False) if P else np.zeros((0, min(K, D)))
        ranks.append(np.sum(s > rtol * max(K, D) * np.maximum(s[:, :1], np.finfo(float).tiny), axis=-1))
        scaled.append(w)
        t_star.append(np.full(P, np.nan))
    left = [np.arange(len(w)) for w in scaled]
    for stage, variables in ((_relaxed_stage, lambda K, D: K + 1), (_separation_stage, lambda K, D: K + 2 * D)):
        if sum(len(idx) for idx in left) < 2:
            break  # one block left: its own LP costs what a stacked one would, and decides it
        still: list[list[np.ndarray]] = [[] for _ in scaled]
        for chunk in _chunks([w.shape[1:] for w in scaled], left, variables):
            rest = stage([scaled[j][idx] for j, idx in chunk], [idx for _, idx in chunk], [t_star[j] for j, _ in chunk])
            for (j, _), idx in zip(chunk, rest):
                still[j].append(idx)
        left = [np.concatenate(v) if v else np.zeros(0, np.intp) for v in still]
    for w, idx, t in zip(scaled, left, t_star):
        for i in idx:
            t[i] = _block_lp(w[i])
    return [((rank == W.shape[-1]) & (np.nan_to_num(t, nan=-1.0) > rtol), t, rank)
            for W, rank, t in zip(Ws, ranks, t_star)]


def _chunks(shapes, left, variables):
    """The blocks ``left[j]`` (indices into stack j of block shape ``shapes[j]`` = (K, D)) in
    chunks [(j, indices)] of at most :data:`_LP_CHUNK` variables (``variables(K, D)`` per block;
    one block at least): HiGHS's time per block grows with the LP's size beyond a few thousand
    variables, so a large stack is solved as several stacked LPs."""
    chunk, used = [], 0
    for j, ((K, D), idx) in enumerate(zip(shapes, left)):
        v, start = variables(K, D), 0
        while start < len(idx):
            room = _LP_CHUNK - used
            if used and room < v:  # full: the next block starts a chunk
                yield chunk
                chunk, used = [], 0
                continue
            part = idx[start:start + max(1, room // v)]
            chunk.append((j, part))
            used, start = used + len(part) * v, start + len(part)
    if chunk:
        yield chunk


def _block_lp(w) -> float:
    """t*·K of one grasp's LP (:func:`positive_span`) on its scaled wrenches ``w`` (K, D), HiGHS
    on that LP alone; NaN unless it solves (infeasible: the origin is outside the hull)."""
    from scipy.optimize import linprog

    K, D = w.shape
    c = np.zeros(K + 1)
    c[-1] = -1.0  # maximise t
    A_ub = np.hstack([-np.eye(K), np.ones((K, 1))])  # t − λ_k ≤ 0
    b_ub = np.zeros(K)
    bounds = [(0, None)] * K + [(None, 1.0 / K)]
    A_eq = np.vstack([np.hstack([w.T, np.zeros((D, 1))]), np.r_[np.ones(K), 0.0]])
    b_eq = np.r_[np.zeros(D), 1.0]
    res = linprog(c, A_ub=A_ub, b_ub=b_ub, A_eq=A_eq, b_eq=b_eq, bounds=bounds, method="highs")
    return float(res.x[-1] * K) if res.status == 0 else math.nan


def _relaxed_stage(ws_, left, t_star) -> list[np.ndarray]:
    """Stage 1 of :func:`positive_span_many` on the blocks ``ws_[j]`` (P, K, D), indices ``left[j]``
    into ``t_star[j]``: writes t*·K of the blocks it decides, returns the indices of the others."""
    groups = []
    for w in ws_:
        P, K, D = w.shape
        v = K + 1  # λ_1 … λ_K, t
        A_eq = np.zeros((P, D, v))
        A_eq[:, :, :K] = np.swapaxes(w, -1, -2)  # Σ λ_k w_k = 0
        A_ub = np.zeros((P, K + 1, v))
        A_ub[:, :K, :K] = -np.eye(K)
        A_ub[:, :K, K] = 1.0  # t − λ_k ≤ 0
        A_ub[:, K, :K] = 1.0  # Σ λ_k ≤ 1
        b_ub = np.zeros((P, K + 1))
        b_ub[:, K] = 1.0
        c, lo, hi = np.zeros((P, v)), np.zeros((P, v)), np.full((P, v), np.inf)
        c[:, K], lo[:, K], hi[:, K] = -1.0, -np.inf, 1.0 / K  # maximise t ≤ 1/K
        groups.append(dict(c=c, A_eq=A_eq, b_eq=np.zeros((P, D)), A_ub=A_ub, b_ub=b_ub, lo=lo, hi=hi))
    solved = _solve_blocks(groups)
    if solved is None:
        return left
    out = []
    for w, idx, t, (x, _) in zip(ws_, left, t_star, solved):
        K = w.shape[1]
        lam, tk = x[:, :K], x[:, K] * K
        residual = np.max(np.abs(np.einsum("bk,bkd->bd", lam, w)), axis=-1, initial=0.0)
        ok = (tk > _LP_POSITIVE) & (np.abs(lam.sum(axis=-1) - 1.0) <= _LP_FEASIBLE) & (residual <= _LP_FEASIBLE)
        t[idx[ok]] = tk[ok]
        out.append(idx[~ok])
    return out


def _separation_stage(ws_, left, t_star) -> list[np.ndarray]:
    """Stage 2 of :func:`positive_span_many` (arguments as :func:`_relaxed_stage`): NaN for the
    blocks whose phase-1 duals certify an infeasible LP; returns the indices of the others."""
    groups = []
    for w in ws_:
        P, K, D = w.shape
        v = K + 2 * D  # λ_1 … λ_K, s⁺, s⁻
        A_eq = np.zeros((P, D + 1, v))
        A_eq[:, :D, :K] = np.swapaxes(w, -1, -2)
        A_eq[:, :D, K:K + D] = np.eye(D)
        A_eq[:, :D, K + D:] = -np.eye(D)  # Σ λ_k w_k + s⁺ − s⁻ = 0
        A_eq[:, D, :K] = 1.0  # Σ λ_k = 1
        b_eq = np.zeros((P, D + 1))
        b_eq[:, D] = 1.0
        c = np.zeros((P, v))
        c[:, K:] = 1.0  # min |s|₁
        groups.append(dict(c=c, A_eq=A_eq, b_eq=b_eq, A_ub=None, b_ub=None, lo=np.zeros((P, v)),
                           hi=np.full((P, v), np.inf)))
    solved = _solve_blocks(groups)
    if solved is None:
        return left
    out = []
    for w, idx, t, (_, dual) in zip(ws_, left, t_star, solved):
        D = w.shape[2]
        y = dual[:, :D]
        g = np.einsum("bkd,bd->bk", w, y)  # y·w_k
        margin = _LP_SEPARATED * np.sum(np.abs(y), axis=-1)
        certified = (margin > 0) & ((np.max(g, axis=-1) <= -margin) | (np.min(g, axis=-1) >= margin))
        t[idx[certified]] = math.nan
        out.append(idx[~certified])
    return out


def _solve_blocks(groups):
    """One HiGHS LP of the blocks of ``groups``, each a dict of per-block arrays over its P blocks
    (c, lo, hi (P, v); A_eq (P, r, v), b_eq (P, r); A_ub (P, q, v), b_ub (P, q) or None):
    min Σ c·x s.t. A_eq x = b_eq, A_ub x ≤ b_ub, lo ≤ x ≤ hi, block by block on the diagonal.
    Returns per group (x (P, v), the duals of the equality rows (P, r)), or None unless solved."""
    from scipy.optimize import linprog
    from scipy.sparse import coo_matrix

    def diagonal(key):
        rows, cols, vals, nrow, ncol = [], [], [], 0, 0
        for g in groups:
            A = g[key]
            P, r, v = A.shape
            b, i, j = np.nonzero(A)  # exact zeros left out
            rows.append(nrow + b * r + i), cols.append(ncol + b * v + j), vals.append(A[b, i, j])
            nrow, ncol = nrow + P * r, ncol + P * v
        rows, cols, vals = np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)
        if nrow * ncol <= _DENSE_ENTRIES:  # a grasp or two: scipy's sparse set-up would cost more than the LP
            A = np.zeros((nrow, ncol))
            A[rows, cols] = vals
            return A
        return coo_matrix((vals, (rows, cols)), shape=(nrow, ncol)).tocsc()

    flat = {key: np.concatenate([g[key].ravel() for g in groups]) for key in ("c", "lo", "hi", "b_eq")}
    ub = groups[0]["A_ub"] is not None
    res = linprog(flat["c"], A_ub=diagonal("A_ub") if ub else None,
                  b_ub=np.concatenate([g["b_ub"].ravel() for g in groups]) if ub else None,
                  A_eq=diagonal("A_eq"), b_eq=flat["b_eq"],
                  bounds=np.stack([flat["lo"], flat["hi"]], axis=-1), method="highs")
    if res.status != 0:
        return None
    out, x0, r0 = [], 0, 0
    for g in groups:
        P, r, v = g["A_eq"].shape
        out.append((res.x[x0:x0 + P * v].reshape(P, v), np.asarray(res.eqlin.marginals)[r0:r0 + P * r].reshape(P, r)))
        x0, r0 = x0 + P * v, r0 + P * r
    return out


# --- hulls: ε_L1, ε_L∞, volume ----------------------------------------------------------------------


def hull_quality(points, rtol: float = 1e-9) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The signed distance from the origin to the boundary of conv(points), the outward unit
    normal of the nearest facet, and the hull's volume, for each point set (..., K, D).

    Signed distance = min over facets of −b_f (facet planes u_f·x + b_f = 0, u_f unit, the hull
    on the side u_f·x + b_f ≤ 0): > 0 is the radius of the largest ball about the origin inside
    the hull (Ferrari–Canny ε); ≤ 0 when the origin is not strictly inside (then minus the
    largest distance by which the origin lies beyond a facet plane, at most the distance to the
    hull). A hull that is flat (points spanning fewer than D dimensions) has distance 0,
    direction NaN and volume 0. Flatness is decided for the whole stack at once (the singular
    values of each centred set), then scipy.spatial.ConvexHull (Qhull) per solid point set;
    units those of the points (volume: their D-th power).
    """
    from scipy.spatial import ConvexHull, QhullError

    P = np.asarray(points, float)
    batch, (K, D) = P.shape[:-2], P.shape[-2:]
    flat = P.reshape((-1, K, D))
    dist, direction, volume = np.zeros(len(flat)), np.full((len(flat), D), np.nan), np.zeros(len(flat))
    if len(flat) and K >= D:  # fewer points than dimensions: flat
        # flat (the wrenches span less than R^D) by the singular values of the centred points
        # per unit of their largest entry, for the whole stack at once; Qhull for the others
        scale = np.maximum(np.max(np.abs(flat), axis=(-2, -1)), np.finfo(float).tiny)
        centred = flat - flat.mean(axis=-2, keepdims=True)
        s = np.linalg.svd(centred / scale[:, None, None], compute_uv=False)
        solid = ~(s[:, D - 1] <= rtol * max(K, D) * s[:, 0])
    else:
        solid = np.zeros(len(flat), bool)
    for i in np.flatnonzero(solid):
        pts = flat[i]
        try:
            hull = ConvexHull(pts)
        except QhullError:
            hull = ConvexHull(pts, qhull_options="QJ")  # nearly flat: joggled input
        offsets = -hull.equations[:, -1]
        j = int(np.argmin(offsets))
        dist[i], direction[i], volume[i] = offsets[j], hull.equations[j, :-1], hull.volume
    return dist.reshape(batch), direction.reshape(batch + (D,)), volume.reshape(batch)


def minkowski_points(W) -> np.ndarray:
    """All sums Σ_i v_i with v_i ∈ {0} ∪ {w_i,1 … w_i,E}: the points whose hull is the L∞ wrench
    set ⊕_i conv({0} ∪ W_i) (every normal force at most 1). (..., n, E, D) → (..., (E+1)^n, D)."""
    W = np.asarray(W, float)
    n, E, D = W.shape[-3:]
    choices = np.concatenate([np.zeros(W.shape[:-3] + (n, 1, D)), W], axis=-2)  # (..., n, E+1, D)
    total = choices[..., 0, :, :]
    for i in range(1, n):
        total = (total[..., :, None, :] + choices[..., i, None, :, :]).reshape(W.shape[:-3] + (-1, D))
    return total


def minkowski_size(n: int, E: int) -> int:
    """(E + 1)^n: how many points :func:`minkowski_points` makes."""
    return (E + 1) ** n


# --- the planar case, vectorized --------------------------------------------------------------------


@lru_cache(maxsize=None)
def _triples(K: int) -> np.ndarray:
    return np.array(list(itertools.combinations(range(K), 3)), dtype=np.intp).reshape(-1, 3)


def planar_hull_quality(points, rtol: float = 1e-9) -> tuple[np.ndarray, np.ndarray]:
    """:func:`hull_quality`'s signed distance and nearest-facet normal for point sets in R³
    (..., K, 3), vectorized over the stack with no Qhull call.

    Every triple of non-collinear points spans a candidate plane; it is a facet's plane when all
    K points lie on one side of it (within rtol of the set's size): a supporting plane through
    three non-collinear points of the set meets the hull in a 2-D face. The signed distance is
    the least support value among those planes, oriented away from the points. C(K, 3) planes × K
    points per grasp: meant for the few contacts of a planar grasp (3 contacts: 20 × 6).
    A flat point set has distance 0 and direction NaN, as in :func:`hull_quality`.
    """
    P = np.asarray(points, float)
    batch, K = P.shape[:-2], P.shape[-2]
    if K < 4:  # fewer than four points span no solid: flat
        return np.zeros(batch), np.full(batch + (3,), np.nan)
    flat = P.reshape((-1, K, 3))
    idx = _triples(K)
    a, b, c = flat[:, idx[:, 0]], flat[:, idx[:, 1]], flat[:, idx[:, 2]]  # (B, T, 3)
    normal = np.cross(b - a, c - a)
    size = np.max(np.linalg.norm(flat - flat.mean(axis=1, keepdims=True), axis=-1), axis=-1)  # (B,)
    norm = np.linalg.norm(normal, axis=-1)
    proper = norm > rtol * np.maximum(size, np.finfo(float).tiny)[:, None] ** 2 * 4
    u = normal / np.where(proper, norm, 1.0)[..., None]
    height = np.einsum("btk,bpk->btp", u, flat) - np.einsum("btk,btk->bt", u, a)[..., None]  # (B, T, K)
    tol = rtol * np.maximum(size, np.finfo(float).tiny)[:, None, None] * 4
    below, above = np.all(height <= tol, axis=-1), np.all(height >= -tol, axis=-1)
    facet = proper & (below | above)
    flip = np.where(below, 1.0, -1.0)  # orient u away from the points
    u = u * flip[..., None]
    support = np.einsum("btk,btk->bt", u, a)  # = max over the points of u·x
    support = np.where(facet, support, np.inf)
    # a set whose points all lie on one plane has that plane supporting it from both sides
    flat_set = np.all(~facet | (below & above), axis=-1)
    j = np.argmin(support, axis=-1)
    dist = np.take_along_axis(support, j[:, None], axis=-1)[:, 0]
    direction = np.take_along_axis(u, j[:, None, None], axis=-2)[:, 0]
    dist = np.where(flat_set | ~np.isfinite(dist), 0.0, dist)
    direction = np.where((flat_set | ~np.isfinite(dist))[:, None], np.nan, direction)
    return dist.reshape(batch), direction.reshape(batch + (3,))


# --- the spec's forces against their cones ---------------------------------------------------------


def cone_ratio(forces, normals, mu) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Each contact force f (..., n, d) N against its cone of friction μ (..., n) about the
    inward unit normal n: (f_n N, |f_t| N, ratio |f_t| / (μ f_n) (1), friction margin N).

    margin = μ f_n − |f_t| for a pushing contact (f_n > 0): > 0 inside the cone, < 0 where the
    contact would slip; f_n − |f_t| (≤ 0) for a contact that pulls or carries no normal force.
    ratio: 0 with no tangential force on a pushing contact (frictionless ones included), inf with a
    tangential force and μ f_n ≤ 0 (a frictionless contact cannot carry one), NaN for a contact
    that carries no force or pulls without tangential force.
    """
    f, n = np.asarray(forces, float), np.asarray(normals, float)
    mu = np.asarray(mu, float)
    fn = np.sum(f * n, axis=-1)
    ft = np.linalg.norm(f - fn[..., None] * n, axis=-1)
    cap = mu * fn
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(cap > 0, ft / np.where(cap > 0, cap, 1.0),
                         np.where(ft > 0, np.inf, np.where(fn > 0, 0.0, np.nan)))
    margin = np.where(fn > 0, cap - ft, fn - ft)
    return fn, ft, ratio, margin
