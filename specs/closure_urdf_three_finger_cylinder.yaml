# yaml-language-server: $schema=../schemas/grasp-spec.schema.json
# Force closure of the three-finger cylinder grasp with the contacts taken from the hand's URDF
# (hands/three_finger_cylinder.urdf, as in specs/modal_urdf_three_finger_cylinder.yaml): each
# contact point is a fingertip, each normal the fingertip link's x axis (the last link lies
# along the inward normal of the cylinder). Three hard-finger contacts with μ = 0.5 in the
# cylinder's x–z plane at 120° spacing.
format_version: 1
name: closure-urdf-three-finger-cylinder
description: >
  Three point contacts with Coulomb friction mu = 0.5 on a cylinder of radius 30 mm at 120°
  spacing, positions and inward normals from the fingertips of a URDF hand at joint angles
  0°, 45°, 45°.
object:
  mass: 0.2
hand:
  urdf: hands/three_finger_cylinder.urdf
  require_all: true
  joint_values: {a_j1: 0 deg, a_j2: 45 deg, a_j3: 45 deg,
                 b_j1: 0 deg, b_j2: 45 deg, b_j3: 45 deg,
                 c_j1: 0 deg, c_j2: 45 deg, c_j3: 45 deg}
  fingers:
    - {name: A, from: palm, to: a_tip, normal: [1, 0, 0]}
    - {name: B, from: palm, to: b_tip, normal: [1, 0, 0]}
    - {name: C, from: palm, to: c_tip, normal: [1, 0, 0]}
contacts:
  dimension: spatial
  model: point
  mu: 0.5
  points:
    - {hand: A}
    - {hand: B}
    - {hand: C}
analyses:
  closure: {}
