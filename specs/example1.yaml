# yaml-language-server: $schema=../schemas/grasp-spec.schema.json
# Paper Example 1 (Tables 1-2): an object held by two fingers of four revolute joints each.
format_version: 1
name: example-1
description: >
  Two 4-joint fingers (0.02 m links, 0.005 m tips) hold an object of half-width 0.02 m; kappa_o = 100 1/m, kappa_f = 200 1/m, 10 N grip, joints 10 N·m/rad.
  As in the paper: unstable under sliding contact (expected), stable under rolling.
gravity: [0, 0]
object:
  mass: 0
planar:
  object_pose: [{ty: "(1 + sqrt(3)) * 0.02"}]
  fingers:
    - name: right
      base: [{tx: 0.025}]
      joint_defaults: {stiffness: 10}
      joints:
        - {type: revolute, transform: [{rz: pi/6}]}
        - {type: revolute, transform: [{tx: 0.02}, {rz: pi/6}]}
        - {type: revolute, transform: [{tx: 0.02}, {rz: pi/3}]}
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
        - {type: revolute, transform: [{tx: 0.02}, {rz: -pi/3}]}
        - {type: revolute, transform: [{tx: 0.02}, {rz: -pi/6}]}
      tip: [{tx: 0.02}, {rz: -pi/6}, {tx: 0.005}]
      contact:
        fingertip_frame: [{tx: -0.02}, {rz: 0}]
        kappa_object: 100
        kappa_finger: 200
        normal_force: 10
analyses:
  sliding: {}
  rolling:
    weights: [0.001, 0.001, pi/180]   # also report H_M for (mm, mm, deg), eq. (69)
