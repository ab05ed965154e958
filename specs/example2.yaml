# yaml-language-server: $schema=../schemas/grasp-spec.schema.json
# Paper Example 2 (Table 7): Example 1 with one more link and joint per finger; the third
# joint's pi/3 is split into two joints of pi/6.
format_version: 1
name: example-2
description: >
  Two fingers of five revolute joints (links 0.02 m, fingertip radius 0.005 m) hold an object
  of half-width 0.02 m; kappa_o = 100 1/m, kappa_f = 200 1/m, 10 N grip, joint springs
  10 N·m/rad, no masses.
gravity: [0, 0]
object:
  mass: 0
planar:
  # the fingertips meet the object at (±L_o, 0) when the object centre is at (2 + √3) L
  object_pose: [{ty: "(2 + sqrt(3)) * 0.02"}]
  fingers:
    - name: right
      base: [{tx: 0.025}]
      joint_defaults: {stiffness: 10}
      joints:
        - {type: revolute, transform: [{rz: pi/6}]}
        - {type: revolute, transform: [{tx: 0.02}, {rz: pi/6}]}
        - {type: revolute, transform: [{tx: 0.02}, {rz: pi/6}]}
        - {type: revolute, transform: [{tx: 0.02}, {rz: pi/6}]}
        - {type: revolute, transform: [{tx: 0.02}, {rz: pi/6}]}
      tip: [{tx: 0.02}, {rz: pi/6}, {tx: 0.005}]
      contact:
        fingertip_frame: [{tx: 0.02}, {rz: pi}]
        kappa_object: 100
        kappa_finger: 200
        normal_force: 10
    - name: left
      base: [{tx: -0.025}]
      joint_defaults: {stiffness: 10}
      joints:
        - {type: revolute, transform: [{rz: 5*pi/6}]}
        - {type: revolute, transform: [{tx: 0.02}, {rz: -pi/6}]}
        - {type: revolute, transform: [{tx: 0.02}, {rz: -pi/6}]}
        - {type: revolute, transform: [{tx: 0.02}, {rz: -pi/6}]}
        - {type: revolute, transform: [{tx: 0.02}, {rz: -pi/6}]}
      tip: [{tx: 0.02}, {rz: -pi/6}, {tx: 0.005}]
      contact:
        fingertip_frame: [{tx: -0.02}, {rz: 0}]
        kappa_object: 100
        kappa_finger: 200
        normal_force: 10
analyses:
  sliding: {}
  rolling: {}
  closure: {}                         # first-order: force closure (frictionless here), ε, forces against their cones
