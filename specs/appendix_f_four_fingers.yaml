# yaml-language-server: $schema=../schemas/grasp-spec.schema.json
# Paper Appendix F (Figure A1, Table A1): a four-finger grasp that immobilises the object to
# first order (force closure). The printed placement table lost its signs; this reading
# reproduces the printed stiffness H = diag(9.71e3, 1.89e4, 1.69) of eq. (A35) in H22 and H33
# to three figures and gives H11 = 9.41e3 (taken to be a misprint of 9.71e3):
# fingers 1 and 3 use the chain of Example 1's finger 1 with the fingertip angle -pi/6,
# fingers 2 and 4 the chain of Example 1's finger 2 with the fingertip angle +pi/6; the
# contact normals point at -60° (finger 1, lower right), +60° (2, upper right), +120° (3,
# upper left) and -120° (4, lower left), so the two pairs of normals meet at (±L_o/2, 0) and
# the wrench matrix of eq. (A33) is full rank with four equal forces in equilibrium. The
# finger bases are not printed: each base is placed so that its chain meets its contact
# (H does not depend on the base).
format_version: 1
name: appendix-f-four-fingers
description: >
  Four fingers of four revolute joints (as in Example 1, fingertip angles ∓π/6) on an object
  with L_o = 0.02 m; contact normals at ±60° and ±120°; kappa_o = 100 1/m, kappa_f = 200 1/m,
  10 N each, joint springs 10 N·m/rad, no masses. Paper: H = diag(9.71e3, 1.89e4, 1.69).
gravity: [0, 0]
object:
  mass: 0
planar:
  object_pose: []
  fingers:
    - name: "1"           # lower right
      joint_defaults: {stiffness: 10}
      joints:
        - {type: revolute, transform: [{rz: pi/6}]}
        - {type: revolute, transform: [{tx: 0.02}, {rz: pi/6}]}
        - {type: revolute, transform: [{tx: 0.02}, {rz: pi/3}]}
        - {type: revolute, transform: [{tx: 0.02}, {rz: pi/6}]}
      tip: [{tx: 0.02}, {rz: -pi/6}, {tx: 0.005}]
      contact:
        object_frame: [{tx: 0.01}, {rz: -pi/3}, {tx: 0.01}]
        kappa_object: 100
        kappa_finger: 200
        normal_force: 10
    - name: "2"           # upper right
      joint_defaults: {stiffness: 10}
      joints:
        - {type: revolute, transform: [{rz: 5*pi/6}]}
        - {type: revolute, transform: [{tx: 0.02}, {rz: -pi/6}]}
        - {type: revolute, transform: [{tx: 0.02}, {rz: -pi/3}]}
        - {type: revolute, transform: [{tx: 0.02}, {rz: -pi/6}]}
      tip: [{tx: 0.02}, {rz: pi/6}, {tx: 0.005}]
      contact:
        object_frame: [{tx: 0.01}, {rz: pi/3}, {tx: 0.01}]
        kappa_object: 100
        kappa_finger: 200
        normal_force: 10
    - name: "3"           # upper left
      joint_defaults: {stiffness: 10}
      joints:
        - {type: revolute, transform: [{rz: pi/6}]}
        - {type: revolute, transform: [{tx: 0.02}, {rz: pi/6}]}
        - {type: revolute, transform: [{tx: 0.02}, {rz: pi/3}]}
        - {type: revolute, transform: [{tx: 0.02}, {rz: pi/6}]}
      tip: [{tx: 0.02}, {rz: -pi/6}, {tx: 0.005}]
      contact:
        object_frame: [{tx: -0.01}, {rz: 2*pi/3}, {tx: 0.01}]
        kappa_object: 100
        kappa_finger: 200
        normal_force: 10
    - name: "4"           # lower left
      joint_defaults: {stiffness: 10}
      joints:
        - {type: revolute, transform: [{rz: 5*pi/6}]}
        - {type: revolute, transform: [{tx: 0.02}, {rz: -pi/6}]}
        - {type: revolute, transform: [{tx: 0.02}, {rz: -pi/3}]}
        - {type: revolute, transform: [{tx: 0.02}, {rz: -pi/6}]}
      tip: [{tx: 0.02}, {rz: pi/6}, {tx: 0.005}]
      contact:
        object_frame: [{tx: -0.01}, {rz: -2*pi/3}, {tx: 0.01}]
        kappa_object: 100
        kappa_finger: 200
        normal_force: 10
analyses:
  sliding: {}
  rolling: {}
  closure: {}                         # first-order: force closure (frictionless here), ε, forces against their cones
