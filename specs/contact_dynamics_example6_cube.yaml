# yaml-language-server: $schema=../schemas/grasp-spec.schema.json
# Paper (contact stability of two-fingered grasps) Example 6: a cube held at the centres of
# two opposite faces by spherical fingertips of radius R. Contact stable iff R > d/2.
format_version: 1
name: contact-dynamics-example-6
description: >
  Solid cube of side d = 50 mm (0.1 kg) pinched at the centres of two opposite faces by
  spherical soft fingertips of radius R = 30 mm with 4 N each, rolling resistance 1 mm·s.
  The principal relative curvatures are both 1/R and r = d/2: stable iff R > d/2.
contact_dynamics:
  inertia: {box: [50 mm, 50 mm, 50 mm], mass: 0.1}
  rolling_resistance: 0.001          # κ_f, m·s
  contacts:
    - name: right
      position: [25 mm, 0, 0]
      normal: [1, 0, 0]
      tangent: [0, 1, 0]
      object_curvature: flat
      finger_curvature: {sphere: 30 mm}
      normal_force: 4
    - name: left
      position: [-25 mm, 0, 0]
      normal: [-1, 0, 0]
      tangent: [0, 1, 0]
      object_curvature: flat
      finger_curvature: {sphere: 30 mm}
      normal_force: 4
analyses:
  contact-dynamics: {}
  closure: {}                         # first-order: force closure (frictionless here), ε, forces against their cones
