"""Time per grasp of the series-compliance stiffness K = W (K_c⁻¹ + J K_q⁻¹ Jᵀ)⁻¹ Wᵀ.

For k = 2, 3, 5, 10, 20 hard-finger contacts, each made by its own 3-revolute-joint finger
(a D–H chain whose tip meets the contact), this prints the time per grasp of

- ``plain``: a plain NumPy transcription of the formula with dense matrices (W 6 × 3k, J, K_c,
  K_q assembled beforehand), one grasp at a time;
- ``one/call``: graspcli's kernel (graspcli.analyzers.modal.series_stiffness, which solves k
  3 × 3 blocks instead of one 3k × 3k system), one grasp per call;
- ``stack``: the same kernel on a stack of 1,000 grasps in one call;

and checks that all three agree. The peer toolbox's figures (SynGrasp under Octave, 26 µs at
k = 2 and 400 µs at k = 20 per grasp, one grasp per call) are quoted from issue 7, not measured:
Octave is not installed here, so they come from another machine and another run, and are
printed apart from the table without any ratio to the local times. Run:

    PYTHONPATH=. python bench/stiffness.py [--stack 1000] [--single 200] [--repeat 5]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import scipy.linalg

from graspcli.analyzers import modal

#: SynGrasp under Octave, µs per grasp, one grasp per call: quoted from issue 7, not measured here
QUOTED_PEER_US = {2: 26.0, 20: 400.0}


def make_grasps(n: int, k: int, seed: int = 0) -> dict:
    """``n`` random grasps with ``k`` contacts on a sphere of radius 40 mm; each finger a
    3-revolute D–H chain (a = 50, 40, 30 mm) at random joint angles, based so that its tip
    meets the contact; contact stiffness 1000 N/m along the normal, 300 N/m across; joint
    stiffness 5–15 N·m/rad."""
    g = np.random.default_rng(seed)
    normals = g.normal(size=(n, k, 3))
    normals /= np.linalg.norm(normals, axis=-1, keepdims=True)
    P = 0.04 * normals
    a = np.array([0.05, 0.04, 0.03])
    alpha = np.array([np.pi / 2, 0.0, 0.0])
    theta = g.uniform(-0.3, 0.3, size=(n, k, 3)) + np.array([0.0, np.pi / 4, np.pi / 4])
    R = np.stack([scipy.linalg.expm(modal.cross_matrix(v)) for v in g.normal(size=(n * k, 3))]).reshape(n, k, 3, 3)
    base = np.zeros((n, k, 4, 4))
    base[..., :3, :3] = R
    base[..., 3, 3] = 1.0
    local = modal.dh_frames(np.eye(4), a, alpha, np.zeros(3), theta)  # (n, k, 4, 4, 4)
    tip = local[..., -1, :3, 3]
    base[..., :3, 3] = P - np.einsum("...ij,...j->...i", R, tip)
    frames = modal.dh_frames(base, a, alpha, np.zeros(3), theta)
    J = modal.contact_jacobian(frames, np.zeros(3), np.zeros(3, bool))  # (n, k, 3, 3)
    nn = np.einsum("...i,...j->...ij", normals, normals)
    Kc = 300.0 * np.eye(3) + 700.0 * nn
    kq = g.uniform(5.0, 15.0, size=(n, k, 3))
    return {"P": P, "J": J, "Kc": Kc, "kq": kq}


def dense(grasps: dict, i: int) -> tuple[np.ndarray, ...]:
    """The hand-level matrices of grasp ``i`` for the plain transcription."""
    P = grasps["P"][i]
    return (modal.grasp_matrix(P), scipy.linalg.block_diag(*grasps["J"][i]),
            scipy.linalg.block_diag(*grasps["Kc"][i]), np.diag(grasps["kq"][i].ravel()))


def plain(W, J, Kc, Kq):
    return W @ np.linalg.inv(np.linalg.inv(Kc) + J @ np.linalg.inv(Kq) @ J.T) @ W.T


def best(fun, repeat: int) -> float:
    out = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fun()
        out = min(out, time.perf_counter() - t0)
    return out


def run(ks=(2, 3, 5, 10, 20), stack: int = 1000, single: int = 200, repeat: int = 5) -> list[dict]:
    rows = []
    for k in ks:
        grasps = make_grasps(stack, k, seed=k)
        mats = [dense(grasps, i) for i in range(single)]
        P, J, Kc, kq = grasps["P"], grasps["J"], grasps["Kc"], grasps["kq"]
        K_stack = modal.series_stiffness(P, J, Kc, kq)
        err = 0.0
        for i in range(single):
            ref = plain(*mats[i])
            one = modal.series_stiffness(P[i], J[i], Kc[i], kq[i])
            scale = np.abs(ref).max()
            err = max(err, np.abs(one - ref).max() / scale, np.abs(K_stack[i] - ref).max() / scale)

        def do_plain():
            for m in mats:
                plain(*m)

        def do_one():
            for i in range(single):
                modal.series_stiffness(P[i], J[i], Kc[i], kq[i])

        t_plain = best(do_plain, repeat) / single
        t_one = best(do_one, repeat) / single
        t_stack = best(lambda: modal.series_stiffness(P, J, Kc, kq), repeat) / stack
        rows.append({"k": k, "plain": t_plain * 1e6, "one": t_one * 1e6, "stack": t_stack * 1e6, "err": err})
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--stack", type=int, default=1000, help="grasps in the stacked call (default 1000)")
    ap.add_argument("--single", type=int, default=200, help="grasps timed one at a time (default 200)")
    ap.add_argument("--repeat", type=int, default=5, help="repetitions, the best is kept (default 5)")
    args = ap.parse_args()
    rows = run(stack=args.stack, single=args.single, repeat=args.repeat)
    print("series-compliance stiffness K = W (K_c⁻¹ + J K_q⁻¹ Jᵀ)⁻¹ Wᵀ, 3-joint finger per contact")
    print(f"time per grasp in µs (best of {args.repeat}); stack = {args.stack} grasps per call")
    print("all columns measured in this run on this machine")
    print(f"{'k':>3} {'plain':>9} {'one/call':>9} {'stack':>8} {'plain/stack':>12} {'max rel. diff':>14}")
    for r in rows:
        print(f"{r['k']:3d} {r['plain']:9.2f} {r['one']:9.2f} {r['stack']:8.3f} {r['plain'] / r['stack']:12.1f} "
              f"{r['err']:14.2e}")
    quoted = ", ".join(f"{v:g} µs at k = {k}" for k, v in QUOTED_PEER_US.items())
    print(f"not measured: the peer toolbox (SynGrasp under Octave, one grasp per call) is quoted from issue 7 "
          f"as {quoted},\non another machine and in another run (Octave is not installed here); no ratio to the "
          f"times above is computed, as it would compare different machines.")


if __name__ == "__main__":
    main()
