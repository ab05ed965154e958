"""The ``rolling`` analyzer: the planar grasp under pure rolling contact (paper Sec. 4, 6.2, 6.3).

Adds the rolling parameter effects (eqs. 60–61): b_κ = ∂α_o/∂ε with ∂H_i/∂κ_o = ∂H_i/∂κ_f =
f_x b_κ b_κᵀ, b_s,j = ∂q_j/∂ε; and the sliding/rolling difference (eqs. 62–63):
G^fd = G^fr − G^fs = f_y W u2, H^fd = H^fr − H^fs = c_fd b_fd b_fdᵀ ⪰ 0 with
b_fd = b_κo + b_κf (sliding) and c_fd = det Σ / (zᵀ Σ z), Σ = U_αα − U_αβ U_ββ⁻¹ U_βα; it is
positive semi-definite where the sliding conditions hold.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from graspcli.analyzers import stack_of_one, stacked_sweep
from graspcli.analyzers import planar as pl
from graspcli.analyzers import planar_result as pr
from graspcli.analyzers import sliding
from graspcli.results import WRENCH_UNITS, Group, stiffness_units

NAME = "rolling"
SECTION = "planar"  # the spec section it reads
CONTACT = "rolling"


def effects(red) -> dict[str, np.ndarray]:
    """b_κ (3,) and b_s (N, 3) (eqs. 60b, 61b)."""
    d = np.swapaxes(red.dx_de, -1, -2)
    return {"b_kappa": d[..., :, 3], "b_stiffness": np.swapaxes(d[..., :, 5:], -1, -2)}


def difference(fi: pl.FingerInputs, rolling: pl.FingerReduction | None = None) -> dict[str, np.ndarray]:
    """Sliding/rolling difference of one finger with f_y set to 0 (eq. 63's common condition).

    Rolling adds the constraint r(ε, t) = α_o + α_f = 0 to the sliding energy, so
    H^fr − H^fs = c_fd b_fd b_fdᵀ with b_fd = ∂(α_o + α_f)/∂ε along the sliding motion and
    c_fd = 1 / (r_t U_tt⁻¹ r_tᵀ), r_t the constraint's row over the internal coordinates. With
    the paper's coordinates r_t = (1, 1, 0…) and c_fd = det Σ / (zᵀ Σ z) (eq. 63a). Returns
    H_fd = H^fr − H^fs, c_fd (N/m), b_fd, and G_fd = B_o^Lfᵀ (0, f_y, 0) (eq. 62, the actual f_y).
    ``rolling``: the finger's rolling reduction when already at hand (reused when f_y = 0).
    """
    w0 = fi.w.copy()
    w0[..., 1] = 0.0
    fi0 = dataclasses.replace(fi, w=w0)
    rs = pl.reduce_finger(fi0, "sliding")
    same = rolling is not None and np.array_equal(fi.w, w0)
    rr = rolling if same else pl.reduce_finger(fi0, "rolling")
    r_t = rs.T[..., 3, 3:] + rs.T[..., 4, 3:]
    Utt = rs.U[..., 3:, 3:]
    denom = np.einsum("...i,...i->...", r_t, np.linalg.solve(Utt, r_t[..., None])[..., 0]) if Utt.shape[-1] else 0.0
    with np.errstate(divide="ignore"):
        c_fd = 1.0 / np.asarray(denom, float)
    b = sliding.effects(rs)
    b_fd = b["b_kappa_object"] + b["b_kappa_finger"]
    G_fd = np.einsum("...ji,...j->...i", fi.B, fi.w - w0)
    return {"H_fd": rr.H - rs.H, "c_fd": c_fd, "b_fd": b_fd, "G_fd": G_fd}


def analyze(spec, options: dict) -> Group:
    """Analyze ``spec.planar`` under pure rolling contact; returns the ``/rolling`` group (the
    stack of one of :func:`analyze_stack`)."""
    return stack_of_one(analyze_stack, spec, options)


stack_key = pr.stack_key


def analyze_stack(specs, options: dict) -> list[Group | Exception]:
    """``/rolling`` of P specs of one :func:`stack_key`: each spec's group, or its failure."""
    return pr.analyze_stack(specs, options, CONTACT, _add_effects)


def _add_effects(roots: list, specs, setup: pr.PlanarSetup) -> None:
    """Each finger's parameter effects (eqs. 60–61) and sliding/rolling difference (eqs. 62–63),
    computed on the stack, into each spec's group; Σ_i H_i^fd into the grasp group."""
    H_fd_total = np.zeros(setup.H.shape)
    for i, (fi, red) in enumerate(zip(setup.inputs, setup.reds)):
        b = effects(red)
        fx = fi.w[..., 0, None, None]
        dH = fx * np.einsum("...i,...j->...ij", b["b_kappa"], b["b_kappa"])
        d = difference(fi, red)
        H_fd_total = H_fd_total + d["H_fd"]
        for p, root in enumerate(roots):
            if root is None:
                continue
            finger = specs[p].planar.fingers[i]
            fg = root["fingers"][finger.name]
            eff = fg.group("effects", "parameter effects (eqs. 60–61)")
            eff.add("b_kappa", b["b_kappa"][p], np.array(["1", "1", "m/rad"]),
                    labels=(pr.POSE_LABELS,), description="b_κ: ∂H_i/∂κ_o = ∂H_i/∂κ_f = f_x b bᵀ (eq. 60b)")
            eff.add("b_stiffness", b["b_stiffness"][p], pr.effect_units(finger, fi.n_joints),
                    labels=(pr.joint_labels(fi), pr.POSE_LABELS), description="row j: b_s,j, ∂H_i/∂s_j = b bᵀ (eq. 61b)")
            eff.add("dH_dkappa", dH[p], "N (per 1/m): as the stiffness entries × m", "f_x b_κ b_κᵀ")
            dg = fg.group("difference", "rolling minus sliding (eqs. 62–63), H with f_y = 0")
            dg.add("wrench", d["G_fd"][p], WRENCH_UNITS, "G^fd = f_y W u2 (eq. 62)")
            dg.add("stiffness", d["H_fd"][p], stiffness_units(), "H^fd = H^fr − H^fs (eq. 63a); ⪰ 0 where the sliding conditions (34) hold")
            dg.add("c_fd", d["c_fd"][p], "N/m", "1 / (r_t U_tt⁻¹ r_tᵀ) = det Σ / (zᵀ Σ z) (eq. 63a)")
            dg.add("b_fd", d["b_fd"][p], np.array(["1", "1", "m/rad"]), "Q^fs (1, 1, 0…)ᵀ (eq. 63b)")
    for p, root in enumerate(roots):
        if root is not None:
            root["grasp"].add("difference", H_fd_total[p], stiffness_units(), "Σ_i H_i^fd: rolling minus sliding stiffness")


def _stack_figures(stack, options: dict):
    """Vectorized figures over swept planar leaves — joint gains, masses and link centres,
    curvatures, contact forces, the object's mass and centre of mass, gravity (a swept frame:
    point by point), :func:`planar_result.stack_figures`."""
    return pr.stack_figures(stack, options, CONTACT)


sweep = stacked_sweep(_stack_figures)
