"""The three-finger cylinder of Sec. 12 as spec data, for the modal tests (a helper module)."""

from __future__ import annotations

import math

import yaml

from conftest import SPECS

R, A = 0.03, 0.05
SQ2 = math.sqrt(2.0)
EXAMPLE = SPECS / "modal_three_finger_cylinder.yaml"
K_VALUES = [11.0, 12.5, 9.0, 10.5, 8.0, 13.0, 7.5, 14.0, 9.5]  # distinct, to catch index errors
C_VALUES = [0.011, 0.017, 0.023, 0.013, 0.019, 0.029, 0.007, 0.031, 0.015]


def cylinder_data(alpha_b_deg: float = 30.0, alpha_c_deg: float = 150.0, grasp_map: str = "theory",
                  k=K_VALUES, c=C_VALUES, masses: bool = False) -> dict:
    d = yaml.safe_load(EXAMPLE.read_text())
    mod = d["modal"]
    mod["grasp_map"] = grasp_map
    alphas = [-90.0, alpha_b_deg, alpha_c_deg]
    for i, (contact, alpha) in enumerate(zip(mod["contacts"], alphas)):
        a = math.radians(alpha)
        contact["position"] = [-R * math.cos(a), 0.0, R * math.sin(a)]
        f = contact["finger"]
        f["base_orientation"] = [{"ry": f"{alpha + 90.0} deg"}, {"rz": "90 deg"}]
        f.pop("joint_defaults")
        for j, joint in enumerate(f["joints"]):
            joint["stiffness"] = k[3 * i + j]
            joint["damping"] = c[3 * i + j]
            if masses:
                joint.update(mass=0.02 + 0.005 * j, com=[-0.02, 0.001 * j, 0.002],
                             inertia=[[2e-6, 1e-7, 0], [1e-7, 3e-6, 0], [0, 0, 4e-6]])
    return d
