format: octofleet-world/1
name: cluttered-hall
description: >-
  A 10 x 10 m hall, all of it scored up to 0.5 m, cluttered with 26 boxes, cylinders and spheres of
  assorted sizes, at least 0.6 m apart and from the walls. Four robots start in the south-west corner.
arena:
  min: [-5.0, -5.0]
  max: [5.0, 5.0]
  wall_height: 1.0
  wall_thickness: 0.1
evaluation:
  min: [-5.0, -5.0, 0.0]
  max: [5.0, 5.0, 0.5]
obstacles:
  - {shape: box, center: [0.4, -2.8, 0.49], size: [0.65, 0.54, 0.98]}
  - {shape: box, center: [2.5, -2.5, 0.35], size: [0.55, 0.62, 0.7], yaw: 45}
  - {shape: box, center: [0.0, 0.3, 0.17], size: [0.63, 0.34, 0.34]}
  - {shape: box, center: [-1.5, 2.2, 0.475], size: [0.77, 0.58, 0.95], yaw: 15}
  - {shape: box, center: [-2.5, 3.9, 0.37], size: [0.54, 0.36, 0.74]}
  - {shape: box, center: [-0.4, 3.4, 0.36], size: [0.58, 0.42, 0.72], yaw: 15}
  - {shape: box, center: [1.7, -3.8, 0.275], size: [0.54, 0.55, 0.55]}
  - {shape: box, center: [-1.8, -3.0, 0.465], size: [0.35, 0.46, 0.93]}
  - {shape: box, center: [1.7, 0.8, 0.405], size: [0.8, 0.67, 0.81]}
  - {shape: box, center: [3.8, -3.3, 0.2], size: [0.39, 0.44, 0.4], yaw: 60}
  - {shape: cylinder, center: [3.0, 1.8, 0.3], radius: 0.28, height: 0.6}
  - {shape: cylinder, center: [1.2, 3.9, 0.55], radius: 0.33, height: 1.1}
  - {shape: cylinder, center: [-2.7, -2.2, 0.3], radius: 0.19, height: 0.6}
  - {shape: cylinder, center: [-0.7, -1.1, 0.45], radius: 0.15, height: 0.9}
  - {shape: cylinder, center: [-4.0, 3.9, 0.45], radius: 0.18, height: 0.9}
  - {shape: cylinder, center: [-0.5, -3.9, 0.35], radius: 0.29, height: 0.7}
  - {shape: cylinder, center: [3.9, 2.9, 0.3], radius: 0.32, height: 0.6}
  - {shape: cylinder, center: [-3.9, 0.8, 0.3], radius: 0.24, height: 0.6}
  - {shape: sphere, center: [1.1, -1.0, 0.3], radius: 0.3}
  - {shape: sphere, center: [-2.0, 0.6, 0.32], radius: 0.32}
  - {shape: sphere, center: [-3.0, -0.6, 0.4], radius: 0.4}
  - {shape: sphere, center: [1.4, 2.2, 0.16], radius: 0.16}
  - {shape: sphere, center: [2.7, 3.6, 0.26], radius: 0.26}
  - {shape: sphere, center: [-3.6, 2.2, 0.18], radius: 0.18}
  - {shape: sphere, center: [3.5, -1.1, 0.4], radius: 0.4}
  - {shape: sphere, center: [-3.9, -2.0, 0.22], radius: 0.22}
starts:
  - [-4.2, -4.2, 45]
  - [-3.4, -4.2, 45]
  - [-4.2, -3.4, 45]
  - [-3.4, -3.4, 45]
