# yaml-language-server: $schema=../schemas/grasp-spec.schema.json
# Three virtual-spring fingers hold an object in the horizontal plane under gravity; the grasp is
# stable only while the centre of gravity stays out of a cone about the upward vertical.
format_version: 1
name: gravity-spring-cone
description: >
  Three 3D virtual-spring fingers (k_x, k_y, k_z) squeeze an object of 4 kg at contacts in the
  horizontal plane (alpha = 0, 135, 225 deg); the radial squeeze sqrt(2)*5 N, 5 N, 5 N balances in
  the plane and the vertical spring displacements are solved for equilibrium at the given COG.
  g = 9.8 m/s^2 (gravity omitted). Stable set of cos(beta_g): [-1, e2~) with -1 < e2~ < 1.
object:
  mass: 4
gravity_spring:
  solve_delta_z: true
  cog: {r: 0.1, alpha: 30 deg, beta: 120 deg}
  fingers:
    - name: f1
      stiffness: [800, 400, 1500]
      contact: {r: 0.04, alpha: 0 deg}
      force: ["-sqrt(2)*5", 0]
      force_frame: spring
    - name: f2
      stiffness: [600, 300, 1000]
      contact: {r: 0.05, alpha: 135 deg}
      force: [-5, 0]
      force_frame: spring
    - name: f3
      stiffness: [600, 300, 1000]
      contact: {r: 0.06, alpha: 225 deg}
      force: [-5, 0]
      force_frame: spring
analyses:
  gravity-spring:
    sweep_points: 181
