# yaml-language-server: $schema=../schemas/grasp-spec.schema.json
# The illustrative example of Zhen Lu (1994), Sec. 12, with the geometry recovered in the notes:
# a cylinder of radius r = 30 mm held by three identical 3-joint fingers (D-H Table I,
# a1 = a2 = a3 = a = 50 mm, joint angles 0°, 45°, 45°: the last link along the inward normal).
# Contacts P_A = (0, 0, -r), P_B = (-r cos α_B, 0, r sin α_B), P_C likewise, with
# α_B = 30°, α_C = 150°; finger bases A_0(α) = R_y(α + 90°) R_z(90°) (α_A = -90°).
# K = G K_θ Gᵀ and C = G C_θ Gᵀ with G = W J⁻ᵀ (eq. 17); the paper's printed G is W J⁻¹
# (set grasp_map: printed to reproduce it).
format_version: 1
name: modal-three-finger-cylinder
description: >
  Three fingers of three revolute joints (a = 50 mm) hold a cylinder (r = 30 mm, 0.2 kg,
  100 mm long, axis along y) at 120° spacing; joint springs 10 N·m/rad, joint dampers
  0.02 N·m·s/rad. Free response to a 1 mm push along x.
gravity: [0, 0, -9.81]
object:
  mass: 0.2
  # solid cylinder about its centroid: I_xx = I_zz = m (3 r² + h²) / 12, I_yy = m r² / 2
  inertia: [[2.11667e-4, 0, 0], [0, 9.0e-5, 0], [0, 0, 2.11667e-4]]
modal:
  source: joints
  contacts:
    - name: A
      position: [0, 0, -30 mm]
      finger:
        base_orientation: [{ry: 0 deg}, {rz: 90 deg}]
        joint_defaults: {stiffness: 10, damping: 0.02}
        joints:
          - {a: 50 mm, alpha: 90 deg, theta: 0 deg}
          - {a: 50 mm, alpha: 0, theta: 45 deg}
          - {a: 50 mm, alpha: 0, theta: 45 deg}
    - name: B
      position: ["-0.03 * sqrt(3) / 2", 0, 15 mm]
      finger:
        base_orientation: [{ry: 120 deg}, {rz: 90 deg}]
        joint_defaults: {stiffness: 10, damping: 0.02}
        joints:
          - {a: 50 mm, alpha: 90 deg, theta: 0 deg}
          - {a: 50 mm, alpha: 0, theta: 45 deg}
          - {a: 50 mm, alpha: 0, theta: 45 deg}
    - name: C
      position: ["0.03 * sqrt(3) / 2", 0, 15 mm]
      finger:
        base_orientation: [{ry: 240 deg}, {rz: 90 deg}]
        joint_defaults: {stiffness: 10, damping: 0.02}
        joints:
          - {a: 50 mm, alpha: 90 deg, theta: 0 deg}
          - {a: 50 mm, alpha: 0, theta: 45 deg}
          - {a: 50 mm, alpha: 0, theta: 45 deg}
  weights: [1, 1, 1, 1, 1, 1]
  response:
    displacement: [0, 0, 0, 1 mm, 0, 0]
    duration: 0.1
    samples: 501
analyses:
  modal: {}
