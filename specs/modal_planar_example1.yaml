# yaml-language-server: $schema=../schemas/grasp-spec.schema.json
# Modal analysis of the planar grasp of Example 1 (the sliding/rolling paper, Tables 1-2): the
# stiffness K is the rolling grasp stiffness H, the damping C the joint dampers (0.01 N·m·s/rad
# each) mapped through the same reduction, I = diag(m, m, I_zz) of the object.
format_version: 1
name: modal-planar-example-1
description: >
  Example 1 (two fingers of four revolute joints, 10 N grip, joint springs 10 N·m/rad) with joint
  dampers 0.01 N·m·s/rad and a 50 g object (I_zz = 1.33e-5 kg·m²): 3-DOF modal analysis under
  pure rolling contact, free response to a 1 mm push along x.
gravity: [0, 0]
object:
  mass: 0.05
  inertia: 1.3333e-5   # a 40 mm × 40 mm square plate: m (w² + h²) / 12
planar:
  object_pose: [{ty: "(1 + sqrt(3)) * 0.02"}]
  fingers:
    - name: right
      base: [{tx: 0.025}]
      joint_defaults: {stiffness: 10, damping: 0.01}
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
      joint_defaults: {stiffness: 10, damping: 0.01}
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
modal:
  source: planar
  contact_model: rolling
  response:
    displacement: [1 mm, 0, 0]
    duration: 0.05
    samples: 501
analyses:
  rolling: {}
  modal: {}
  closure: {}                         # first-order: force closure (frictionless here), ε, forces against their cones
