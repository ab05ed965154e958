# yaml-language-server: $schema=../schemas/grasp-spec.schema.json
# Three fingertips under a disc (at 210°, 270°, 330°), point contacts with friction. Their
# inward normals leave a 240° gap of directions, which the cones (half-angle atan μ) close only
# for μ > tan 30° ≈ 0.577: the closure boundary μ* of the sweep
#   graspcli sweep specs/closure_three_finger_frictional.yaml --vary 'contacts.mu=0.1:1.5:29'
# The forces hold the object's weight (0.981 N): the side fingers push 2 N each with 0.8 N of
# friction (|f_t|/(μ f_n) = 0.5 at μ = 0.8: they slip below μ = 0.4).
format_version: 1
name: closure-three-finger-frictional
description: >
  Three point contacts with Coulomb friction mu = 0.8 under a disc of radius 30 mm at 210, 270
  and 330 degrees, normals towards the centre, holding its weight; in force closure exactly
  for mu > tan(30 deg).
gravity: [0, -9.81]
object:
  mass: 0.1
contacts:
  dimension: planar
  model: point
  mu: 0.8
  points:
    - name: left
      position: ["-15*sqrt(3) mm", "-15 mm"]
      normal: ["sqrt(3)/2", 0.5]
      force: ["sqrt(3) + 0.4", "1 - 0.4*sqrt(3)"]
    - name: bottom
      position: [0, "-30 mm"]
      normal: [0, 1]
      force: [0, "0.8*sqrt(3) - 1.019"]
    - name: right
      position: ["15*sqrt(3) mm", "-15 mm"]
      normal: ["-sqrt(3)/2", 0.5]
      force: ["-sqrt(3) - 0.4", "1 - 0.4*sqrt(3)"]
analyses:
  closure: {}
