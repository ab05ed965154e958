"""ε_L1 evaluations per second for stacks of 3-contact planar grasps.

Random grasps (contacts on a 30 mm disc at random angles, normals within 0.5 rad of the
centre, μ uniform in [0.1, 1]); each grasp's 6 primitive wrenches (2 exact cone edges per
contact, moments / L with L the largest contact distance) and its Ferrari–Canny ε_L1 by

- ``stacked``: graspcli.analyzers.wrench_space.planar_hull_quality, the whole stack in one call
  (no Qhull: every triple of wrenches as a candidate facet plane) — what ``graspcli sweep``
  runs for planar contact sets;
- ``qhull``: hull_quality, one scipy.spatial.ConvexHull per grasp (what ``analyze`` runs);

including the primitive wrenches' construction, and checks that both agree. Run:

    PYTHONPATH=. python bench/closure.py [--stack 100000] [--qhull 2000] [--repeat 3]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from graspcli.analyzers import wrench_space as ws


def make_grasps(n: int, seed: int = 0):
    g = np.random.default_rng(seed)
    phi = g.uniform(0, 2 * np.pi, size=(n, 3))
    p = 0.03 * np.stack([np.cos(phi), np.sin(phi)], -1)
    tilt = phi + np.pi + g.uniform(-0.5, 0.5, size=(n, 3))
    normals = np.stack([np.cos(tilt), np.sin(tilt)], -1)
    mu = g.uniform(0.1, 1.0, size=(n, 3))
    return p, normals, mu


def stacked(p, normals, mu):
    center = np.zeros((len(p), 2))
    W = ws.primitive_wrenches(p, normals, mu, center, ws.default_torque_length(p, center))
    return ws.planar_hull_quality(W.reshape(len(p), -1, 3))[0]


def qhull(p, normals, mu):
    center = np.zeros((len(p), 2))
    W = ws.primitive_wrenches(p, normals, mu, center, ws.default_torque_length(p, center))
    return ws.hull_quality(W.reshape(len(p), -1, 3))[0]


def best_time(fn, args, repeat: int) -> float:
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn(*args)
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--stack", type=int, default=100_000, help="grasps in the stacked call")
    ap.add_argument("--qhull", type=int, default=2000, help="grasps for the per-grasp Qhull path")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    grasps = make_grasps(args.stack)
    t_stack = best_time(stacked, grasps, args.repeat)
    small = tuple(a[: args.qhull] for a in grasps)
    t_qhull = best_time(qhull, small, args.repeat)
    a, b = stacked(*small), qhull(*small)
    agree = np.allclose(a, b, rtol=1e-9, atol=1e-12)
    closure = float(np.mean(stacked(*grasps) > 1e-9))
    print(f"3-contact planar grasps, ε_L1 (in closure: {100 * closure:.1f} %)")
    print(f"  stacked ({args.stack} grasps, one call): {args.stack / t_stack:12.0f} grasps/s  "
          f"({1e6 * t_stack / args.stack:.2f} µs each)")
    print(f"  qhull   ({args.qhull} grasps, one ConvexHull each): {args.qhull / t_qhull:7.0f} grasps/s  "
          f"({1e6 * t_qhull / args.qhull:.1f} µs each)")
    print(f"  speed-up {t_qhull / args.qhull / (t_stack / args.stack):.0f}×; both agree to 1e-9: {agree}")
    if not agree:
        raise SystemExit(1)


if __name__ == "__main__":
    main()
