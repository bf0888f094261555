format: octofleet-world/1
name: thesis-multi
description: >-
  Multi-robot test world: a 10 x 10 m walled arena, all of it scored up to 0.5 m, with sparse obstacles.
  Robots 1-3 start side by side near the south wall facing north; start 4 is for a robot joining mid-run.
arena:
  min: [-5.0, -5.0]
  max: [5.0, 5.0]
  wall_height: 1.0
  wall_thickness: 0.1
evaluation:
  min: [-5.0, -5.0, 0.0]
  max: [5.0, 5.0, 0.5]
obstacles:
  - {shape: box, center: [-2.5, -1.5, 0.3], size: [1.0, 0.6, 0.6], yaw: 30}
  - {shape: box, center: [2.5, 1.0, 0.4], size: [0.8, 0.8, 0.8]}
  - {shape: box, center: [1.5, 3.5, 0.35], size: [1.5, 0.4, 0.7], yaw: -15}
  - {shape: box, center: [-4.0, -0.5, 0.25], size: [0.5, 0.5, 0.5]}
  - {shape: cylinder, center: [0.5, 0.5, 0.4], radius: 0.3, height: 0.8}
  - {shape: cylinder, center: [-3.0, 2.5, 0.25], radius: 0.4, height: 0.5}
  - {shape: sphere, center: [3.0, -2.0, 0.35], radius: 0.35}
  - {shape: sphere, center: [-0.5, 3.2, 0.3], radius: 0.3}
starts:
  - [-1.0, -4.0, 90]
  - [0.0, -4.0, 90]
  - [1.0, -4.0, 90]
  - [2.0, -4.0, 90]
