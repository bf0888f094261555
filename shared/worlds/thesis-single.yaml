format: octofleet-world/1
name: thesis-single
description: >-
  Single-robot test world after thesis section 5.2.2: a 6 x 6 m walled arena whose central 5 x 5 m is
  scored up to 0.5 m, with cubes, cylinders and spheres covering about 1.6 m2 of floor.
arena:
  min: [-3.0, -3.0]
  max: [3.0, 3.0]
  wall_height: 1.0
  wall_thickness: 0.1
evaluation:
  min: [-2.5, -2.5, 0.0]
  max: [2.5, 2.5, 0.5]
obstacles:
  - {shape: box, center: [0.9, 1.3, 0.25], size: [0.5, 0.5, 0.5], yaw: 20}
  - {shape: box, center: [-1.1, 0.2, 0.3], size: [0.6, 0.6, 0.6]}
  - {shape: box, center: [1.5, -1.1, 0.2], size: [0.4, 0.4, 0.4], yaw: 45}
  - {shape: cylinder, center: [-1.4, 1.4, 0.3], radius: 0.25, height: 0.6}
  - {shape: cylinder, center: [0.3, -0.5, 0.4], radius: 0.2, height: 0.8}
  - {shape: cylinder, center: [-0.3, 1.5, 0.25], radius: 0.15, height: 0.5}
  - {shape: sphere, center: [1.9, 0.2, 0.3], radius: 0.3}
  - {shape: sphere, center: [-0.5, -1.6, 0.25], radius: 0.25}
starts:
  - [-2.0, -2.0, 45]
  - [2.0, -2.0, 135]
  - [-2.0, 2.0, -45]
