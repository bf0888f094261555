format: octofleet-world/1
name: warehouse-unseen
description: An unseen 10 x 7 m store room with three rows of shelves (1.2 m aisles) and a cross aisle.
arena:
  min: [-5.0, -3.5]
  max: [5.0, 3.5]
  wall_height: 1.0
  wall_thickness: 0.1
evaluation:
  min: [-5.0, -3.5, 0.0]
  max: [5.0, 3.5, 0.5]
obstacles:
  - {shape: box, center: [-2.6, 1.8, 0.6], size: [3.6, 0.5, 1.2]}
  - {shape: box, center: [2.6, 1.8, 0.6], size: [3.6, 0.5, 1.2]}
  - {shape: box, center: [-2.6, 0.1, 0.6], size: [3.6, 0.5, 1.2]}
  - {shape: box, center: [2.6, 0.1, 0.6], size: [3.6, 0.5, 1.2]}
  - {shape: box, center: [-2.6, -1.6, 0.6], size: [3.6, 0.5, 1.2]}
  - {shape: box, center: [2.6, -1.6, 0.6], size: [3.6, 0.5, 1.2]}
  - {shape: cylinder, center: [0.0, 2.9, 0.3], radius: 0.2, height: 0.6}
  - {shape: box, center: [4.3, -3.0, 0.4], size: [0.8, 0.6, 0.8]}
starts:
  - [-4.4, -3.0, 0]
  - [-3.6, -3.0, 0]
  - [-2.8, -3.0, 0]
