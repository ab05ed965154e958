# yaml-language-server: $schema=../schemas/grasp-spec.schema.json
# Paper (contact stability of two-fingered grasps) Example 5: an ellipsoid held by two flat
# fingertips at the ends of its a-axis. Contact stable iff b > a and c > a.
format_version: 1
name: contact-dynamics-example-5
description: >
  Solid ellipsoid x²/a² + y²/b² + z²/c² = 1 (a = 30 mm, b = 40 mm, c = 50 mm, 0.2 kg) pinched
  by two flat soft fingertips at (±a, 0, 0) with 5 N each, rolling resistance 1 mm·s. The
  principal relative curvatures are a/b² and a/c² (the paper prints 1/b and 1/c, see
  docs/contact-dynamics.md) and r = a: stable iff b > a and c > a.
contact_dynamics:
  inertia: {ellipsoid: [30 mm, 40 mm, 50 mm], mass: 0.2}
  rolling_resistance: 0.001          # κ_f, m·s
  contacts:
    - name: right
      position: [30 mm, 0, 0]
      normal: [1, 0, 0]
      tangent: [0, 1, 0]             # x along the b-axis, so y = z_i × x_i is the c-axis
      object_curvature: {ellipsoid: [30 mm, 40 mm, 50 mm]}
      finger_curvature: flat
      normal_force: 5
    - name: left
      position: [-30 mm, 0, 0]
      normal: [-1, 0, 0]
      tangent: [0, 1, 0]             # y = (−x) × y = −z: R22 = diag(1, −1) as in Sec. 4.4
      object_curvature: {ellipsoid: [30 mm, 40 mm, 50 mm]}
      finger_curvature: flat
      normal_force: 5
analyses:
  contact-dynamics: {}
  closure: {}                         # first-order: force closure (frictionless here), ε, forces against their cones
