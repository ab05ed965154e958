"""The ``sliding`` analyzer: planar grasp, frictionless sliding contact (paper Sec. 3, 6.1).

Adds to the shared planar result the sliding parameter effects (eqs. 57–59):
b_κo = ∂α_o/∂ε, b_κf = ∂α_f/∂ε, b_s,j = ∂q_j/∂ε along the reduced motion, with
∂H_i/∂κ_o = f_x b_κo b_κoᵀ, ∂H_i/∂κ_f = f_x b_κf b_κfᵀ, ∂H_i/∂s_j = b_s,j b_s,jᵀ.
"""

from __future__ import annotations

import numpy as np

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
    """Analyze ``spec.planar`` under frictionless sliding contact; returns the ``/sliding`` group."""
    setup = pr.planar_setup(spec, options, CONTACT)
    root = pr.grasp_result(spec, options, CONTACT, setup)
    for finger, fi, red in zip(spec.planar.fingers, setup.inputs, setup.reds):
        eff = root["fingers"][finger.name].group("effects", "parameter effects (eqs. 57–59)")
        b = effects(red)
        fx = fi.w[..., 0]
        eff.add("b_kappa_object", b["b_kappa_object"], np.array(["1", "1", "m/rad"]),
                labels=(pr.POSE_LABELS,), description="b_κo: ∂H_i/∂κ_o = f_x b bᵀ (eq. 58a)")
        eff.add("b_kappa_finger", b["b_kappa_finger"], np.array(["1", "1", "m/rad"]),
                labels=(pr.POSE_LABELS,), description="b_κf: ∂H_i/∂κ_f = f_x b bᵀ (eq. 58b)")
        eff.add("b_stiffness", b["b_stiffness"], pr.effect_units(finger, fi.n_joints),
                labels=(pr.joint_labels(fi), pr.POSE_LABELS), description="row j: b_s,j, ∂H_i/∂s_j = b bᵀ (eq. 59)")
        eff.add("dH_dkappa_object", fx * np.einsum("...i,...j->...ij", b["b_kappa_object"], b["b_kappa_object"]),
                "N (per 1/m): as the stiffness entries × m", "f_x b_κo b_κoᵀ")
        eff.add("dH_dkappa_finger", fx * np.einsum("...i,...j->...ij", b["b_kappa_finger"], b["b_kappa_finger"]),
                "N (per 1/m): as the stiffness entries × m", "f_x b_κf b_κfᵀ")
    return root


def sweep(spec, options: dict, overrides: dict):
    """Vectorized figures over swept contact/joint parameters (None: evaluate point by point)."""
    from graspcli.analyzers.planar_sweep import sweep_figures

    return sweep_figures(spec, options, CONTACT, overrides)
