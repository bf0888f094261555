format: octofleet-world/1
name: ward-unseen
description: >-
  An 11 x 9 m ward, written in session 14 after the code was final (103e8ec) and tuned on nothing: a
  north-south corridor 1.6 m wide with two rooms to the west (1.0 m doorways) and one large room to the
  east with two doorways and a partial wall making an alcove. A bed, a pillar, a table, a sphere, a tall
  cabinet, a rotated crate, a low bench and a thin post. Three robots start in the corridor.
arena:
  min: [-5.5, -4.5]
  max: [5.5, 4.5]
  wall_height: 1.0
  wall_thickness: 0.1
evaluation:
  min: [-5.4, -4.4, 0.0]
  max: [5.4, 4.4, 0.5]
obstacles:
  # West corridor wall (x -0.9 .. -0.8), doorways at y -2.5..-1.5 and 1.5..2.5
  - {shape: box, center: [-0.85, -3.5, 0.5], size: [0.1, 2.0, 1.0]}
  - {shape: box, center: [-0.85, 0.0, 0.5], size: [0.1, 3.0, 1.0]}
  - {shape: box, center: [-0.85, 3.5, 0.5], size: [0.1, 2.0, 1.0]}
  # East corridor wall (x 0.8 .. 0.9), doorways at y -0.5..0.5 and 3.0..4.0
  - {shape: box, center: [0.85, -2.5, 0.5], size: [0.1, 4.0, 1.0]}
  - {shape: box, center: [0.85, 1.75, 0.5], size: [0.1, 2.5, 1.0]}
  - {shape: box, center: [0.85, 4.25, 0.5], size: [0.1, 0.5, 1.0]}
  # Wall between the two west rooms, and the east room's partial wall (the alcove north of it)
  - {shape: box, center: [-3.2, 0.0, 0.5], size: [4.6, 0.1, 1.0]}
  - {shape: box, center: [4.25, 1.0, 0.5], size: [2.5, 0.1, 1.0]}
  # Furniture
  - {shape: box, center: [-3.5, 3.2, 0.3], size: [1.9, 0.9, 0.6]}
  - {shape: cylinder, center: [-2.0, 1.0, 0.5], radius: 0.25, height: 1.0}
  - {shape: box, center: [-3.2, -2.5, 0.375], size: [1.2, 0.8, 0.75]}
  - {shape: sphere, center: [-4.6, -1.0, 0.3], radius: 0.3}
  - {shape: box, center: [5.1, -2.0, 0.9], size: [0.5, 1.2, 1.8]}
  - {shape: box, center: [2.5, -2.8, 0.35], size: [0.7, 0.7, 0.7], yaw: 30}
  - {shape: box, center: [3.5, 2.3, 0.2], size: [1.2, 0.4, 0.4]}
  - {shape: cylinder, center: [2.0, 1.8, 0.3], radius: 0.12, height: 0.6}
starts:
  - [0.0, -3.5, 90]
  - [0.0, -2.7, 90]
  - [0.0, -1.9, 90]
