"""The ``sliding`` analyzer: planar grasp, frictionless sliding contact (paper Sec. 3, 6.1).

Adds to the shared planar result the sliding parameter effects (eqs. 57–59):
b_κo = ∂α_o/∂ε, b_κf = ∂α_f/∂ε, b_s,j = ∂q_j/∂ε along the reduced motion, with
∂H_i/∂κ_o = f_x b_κo b_κoᵀ, ∂H_i/∂κ_f = f_x b_κf b_κfᵀ, ∂H_i/∂s_j = b_s,j b_s,jᵀ.
"""

from __future__ import annotations

import numpy as np

from graspcli.analyzers import stack_of_one, stacked_sweep
from graspcli.analyzers import planar_result as pr
from graspcli.results import Group

NAME = "sliding"
SECTION = "planar"  # the spec section it reads
CONTACT = "sliding"


def effects(red) -> dict[str, np.ndarray]:
    """b_κo (3,), b_κf (3,), b_s (N, 3) from the total derivative dx/dε (eqs. 58–59)."""
    d = np.swapaxes(red.dx_de, -1, -2)  # (..., 3, 5+N): column = one coordinate of x
    return {"b_kappa_object": d[..., :, 3], "b_kappa_finger": d[..., :, 4],
            "b_stiffness": np.swapaxes(d[..., :, 5:], -1, -2)}


def analyze(spec, options: dict) -> Group:
    """Analyze ``spec.planar`` under frictionless sliding contact; returns the ``/sliding`` group
    (the stack of one of :func:`analyze_stack`)."""
    return stack_of_one(analyze_stack, spec, options)


stack_key = pr.stack_key


def analyze_stack(specs, options: dict) -> list[Group | Exception]:
    """``/sliding`` of P specs of one :func:`stack_key`: each spec's group, or its failure."""
    return pr.analyze_stack(specs, options, CONTACT, _add_effects)


def _add_effects(roots: list, specs, setup: pr.PlanarSetup) -> None:
    """Each finger's parameter effects (eqs. 57–59), computed on the stack, into each spec's group."""
    for i, (fi, red) in enumerate(zip(setup.inputs, setup.reds)):
        b = effects(red)
        fx = fi.w[..., 0, None, None]
        dH_o = fx * np.einsum("...i,...j->...ij", b["b_kappa_object"], b["b_kappa_object"])
        dH_f = fx * np.einsum("...i,...j->...ij", b["b_kappa_finger"], b["b_kappa_finger"])
        for p, root in enumerate(roots):
            if root is None:
                continue
            finger = specs[p].planar.fingers[i]
            eff = root["fingers"][finger.name].group("effects", "parameter effects (eqs. 57–59)")
            eff.add("b_kappa_object", b["b_kappa_object"][p], np.array(["1", "1", "m/rad"]),
                    labels=(pr.POSE_LABELS,), description="b_κo: ∂H_i/∂κ_o = f_x b bᵀ (eq. 58a)")
            eff.add("b_kappa_finger", b["b_kappa_finger"][p], np.array(["1", "1", "m/rad"]),
                    labels=(pr.POSE_LABELS,), description="b_κf: ∂H_i/∂κ_f = f_x b bᵀ (eq. 58b)")
            eff.add("b_stiffness", b["b_stiffness"][p], pr.effect_units(finger, fi.n_joints),
                    labels=(pr.joint_labels(fi), pr.POSE_LABELS), description="row j: b_s,j, ∂H_i/∂s_j = b bᵀ (eq. 59)")
            eff.add("dH_dkappa_object", dH_o[p], "N (per 1/m): as the stiffness entries × m", "f_x b_κo b_κoᵀ")
            eff.add("dH_dkappa_finger", dH_f[p], "N (per 1/m): as the stiffness entries × m", "f_x b_κf b_κfᵀ")


def _stack_figures(stack, options: dict):
    """Vectorized figures over swept planar leaves — joint gains, masses and link centres,
    curvatures, contact forces, the object's mass and centre of mass, gravity (a swept frame:
    point by point), :func:`planar_result.stack_figures`."""
    return pr.stack_figures(stack, options, CONTACT)


sweep = stacked_sweep(_stack_figures)
