# yaml-language-server: $schema=../schemas/grasp-spec.schema.json
# The grasp of specs/modal_three_finger_cylinder.yaml (Zhen Lu 1994, Sec. 12) after the
# contact-point planning of Sec. 11, written by
#   graspcli optimize specs/modal_three_finger_cylinder.yaml --objective modal.F \
#       --move contacts --surface cylinder --friction 0.5 --multi-start 4 -o specs/modal_three_finger_cylinder_planned.yaml
# (each contact within 10 mm of its place along the surface coordinates, friction f = 0.5,
# a 1 N squeeze per finger). The contacts moved over the cylinder (eq. 60), the joint values
# follow by inverse kinematics and the finger bases are written out (they stay where the
# original spec placed them). F = -sum rho_p s_p fell from -642.5 to -3231.3 1/s, with
# contact C on the edge of its friction cone (eq. 65 active); see
# docs/optimize.md for what that does to the slowest mode.
format_version: 1
name: modal-three-finger-cylinder-planned
description: >
  Sec. 11 contact planning of the Sec. 12 grasp: the three contacts of
  modal_three_finger_cylinder moved over the cylinder (r = 30 mm, 0.2 kg, axis along y) to
  lower F = -sum rho_p s_p, the three-joint fingers (a = 50 mm, springs 10 N·m/rad, dampers
  0.02 N·m·s/rad) following by inverse kinematics. Free response to a 1 mm push along x.
gravity: [0, 0, -9.81]
object:
  mass: 0.2
  # solid cylinder about its centroid: I_xx = I_zz = m (3 r² + h²) / 12, I_yy = m r² / 2
  inertia: [[2.11667e-4, 0, 0], [0, 9.0e-5, 0], [0, 0, 2.11667e-4]]
modal:
  source: joints
  contacts:
    - name: A
      position: [-0.003886651583172538, 0.01, -0.029747166915036167]
      finger:
        base_orientation: [{ry: 0 deg}, {rz: 90 deg}]
        joint_defaults: {stiffness: 10, damping: 0.02}
        joints:
          - {a: 50 mm, alpha: 90 deg, theta: 0.04073711447417819}
          - {a: 50 mm, alpha: 0, theta: 0.8339453796091341}
          - {a: 50 mm, alpha: 0, theta: 0.49785090144254457}
        base_position: [-1.032315182715842e-33, -0.08535533905932739, -0.11535533905932738]
    - name: B
      position: [-0.029458622081676208, 0.01, 0.005673586612450629]
      finger:
        base_orientation: [{ry: 120 deg}, {rz: 90 deg}]
        joint_defaults: {stiffness: 10, damping: 0.02}
        joints:
          - {a: 50 mm, alpha: 90 deg, theta: -0.1025782970776562}
          - {a: 50 mm, alpha: 0, theta: 0.9039530220495615}
          - {a: 50 mm, alpha: 0, theta: 0.36353834991496725}
        base_position: [-0.09990065408754482, -0.08535533905932739, 0.05767766952966367]
    - name: C
      position: [0.029458622081676208, 0.01, 0.005673586612450629]
      finger:
        base_orientation: [{ry: 240 deg}, {rz: 90 deg}]
        joint_defaults: {stiffness: 10, damping: 0.02}
        joints:
          - {a: 50 mm, alpha: 90 deg, theta: 0.1025782970776562}
          - {a: 50 mm, alpha: 0, theta: 0.9039530220495616}
          - {a: 50 mm, alpha: 0, theta: 0.36353834991496714}
        base_position: [0.0999006540875448, -0.08535533905932739, 0.05767766952966372]
  weights: [1, 1, 1, 1, 1, 1]
  response:
    displacement: [0, 0, 0, 1 mm, 0, 0]
    duration: 0.1
    samples: 501
analyses:
  modal: {}
