# yaml-language-server: $schema=../schemas/grasp-spec.schema.json
# Four virtual-spring fingers hold a 3 kg object: the grasp is stable wherever the centre
# of gravity is on its sphere, here even straight above the contact plane.
format_version: 1
name: gravity-spring-always-stable
description: >
  Four 3D virtual-spring fingers at 90 deg spacing, r = 0.05 m, (k_x, k_y, k_z) = (500, 500, 500) N/m,
  each compressed 4 mm radially and extended vertically to carry an object of 3 kg whose centre
  of gravity is 0.05 m straight above C. g = 9.81 m/s^2 from gravity [0, 0, -9.81]. e2~ > 1: stable
  for every COG position (beta_g anywhere in [0, pi]).
gravity: [0, 0, -9.81]
object:
  mass: 3
gravity_spring:
  cog: {point: [0, 0, 0.05]}
  fingers:
    - name: east
      stiffness: [500, 500, 500]
      contact: {point: [0.05, 0]}
      displacement: [4 mm, 0, "-3*9.81/2000"]
    - name: north
      stiffness: [500, 500, 500]
      contact: {point: [0, 0.05]}
      displacement: [4 mm, 0, "-3*9.81/2000"]
    - name: west
      stiffness: [500, 500, 500]
      contact: {r: 0.05, alpha: 180 deg}
      displacement: [4 mm, 0, "-3*9.81/2000"]
    - name: south
      stiffness: [500, 500, 500]
      contact: {r: 0.05, alpha: 270 deg}
      displacement: [4 mm, 0, "-3*9.81/2000"]
