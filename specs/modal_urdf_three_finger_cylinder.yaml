# yaml-language-server: $schema=../schemas/grasp-spec.schema.json
# specs/modal_three_finger_cylinder.yaml with its hand read from a URDF file: the same three
# fingers of three revolute joints (a = 50 mm) written as URDF joints in hands/three_finger_cylinder.urdf,
# whose root link is the object frame. The contact points are the fingertips; the joint dampers
# come from the URDF's <dynamics damping> (0.02 N·m·s/rad), the springs from hand.joint_defaults.
# K, C and the roots equal those of the D–H spec (tests/spec/test_hand_section.py).
format_version: 1
name: modal-urdf-three-finger-cylinder
description: >
  The three-finger cylinder grasp of Sec. 12 (Zhen Lu 1994) with the fingers from a URDF file:
  joints at 0°, 45°, 45°, springs 10 N·m/rad, dampers 0.02 N·m·s/rad from <dynamics damping>.
  Free response to a 1 mm push along x.
gravity: [0, 0, -9.81]
object:
  mass: 0.2
  inertia: [[2.11667e-4, 0, 0], [0, 9.0e-5, 0], [0, 0, 2.11667e-4]]
hand:
  urdf: hands/three_finger_cylinder.urdf
  require_all: true
  strict_limits: true
  joint_values: {a_j1: 0 deg, a_j2: 45 deg, a_j3: 45 deg,
                 b_j1: 0 deg, b_j2: 45 deg, b_j3: 45 deg,
                 c_j1: 0 deg, c_j2: 45 deg, c_j3: 45 deg}
  joint_defaults: {stiffness: 10}
  fingers:
    - {name: A, from: palm, to: a_tip}
    - {name: B, from: palm, to: b_tip}
    - {name: C, from: palm, to: c_tip}
modal:
  source: joints          # contacts: one per hand finger, at its fingertip
  weights: [1, 1, 1, 1, 1, 1]
  response:
    displacement: [0, 0, 0, 1 mm, 0, 0]
    duration: 0.1
    samples: 501
analyses:
  modal: {}
