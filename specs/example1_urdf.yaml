# yaml-language-server: $schema=../schemas/grasp-spec.schema.json
# Paper Example 1 (Tables 1-2) with its two fingers read from a planar URDF file
# (hands/example1_two_fingers.urdf): every joint turns about the root link's z axis, so each
# chain is a planar finger. The fingertip contact frames come from the chains (the fingertip
# link moved by contact_offset, x along the offset: into the object); H equals Example 1's
# (tests/spec/test_hand_section.py). The closure analyzer takes the same contacts.
format_version: 1
name: example-1-urdf
description: >
  Example 1's two 4-joint fingers from a URDF (0.02 m links, 0.005 m tips) on an object of
  half-width 0.02 m; kappa_o = 100 1/m, kappa_f = 200 1/m, 10 N grip, joints 10 N·m/rad.
  Unstable under sliding contact (as in the paper), stable under rolling; frictionless
  contacts do not close the grasp.
gravity: [0, 0]
object:
  mass: 0
hand:
  urdf: hands/example1_two_fingers.urdf
  require_all: true
  joint_values:
    right_j1: pi/6
    right_j2: pi/6
    right_j3: pi/3
    right_j4: pi/6
    left_j1: 5*pi/6
    left_j2: -pi/6
    left_j3: -pi/3
    left_j4: -pi/6
  joint_defaults: {stiffness: 10}
  fingers:
    - {name: right, from: base, to: right_tip, contact_offset: [0.005, 0, 0]}
    - {name: left, from: base, to: left_tip, contact_offset: [0.005, 0, 0]}
planar:
  object_pose: [{ty: "(1 + sqrt(3)) * 0.02"}]
  fingers:
    - hand: right
      contact: {kappa_object: 100, kappa_finger: 200, normal_force: 10}
    - hand: left
      contact: {kappa_object: 100, kappa_finger: 200, normal_force: 10}
analyses:
  sliding: {}
  rolling: {}
  closure: {}
