format: octofleet-world/1
name: late-rooms
description: Two 5 x 6 m rooms joined by a 1.2 m doorway, a partial wall and 12 random objects (written after the session-7 code was final, for a check; not shipped).
arena:
  min: [-5.0, -3.0]
  max: [5.0, 3.0]
  wall_height: 1.0
  wall_thickness: 0.1
evaluation:
  min: [-5.0, -3.0, 0.0]
  max: [5.0, 3.0, 0.5]
obstacles:
  - {shape: box, center: [0.0, -1.0, 0.5], size: [0.1, 4.0, 1.0]}
  - {shape: box, center: [0.0, 2.6, 0.5], size: [0.1, 0.8, 1.0]}
  - {shape: box, center: [-2.5, 1.2, 0.5], size: [2.0, 0.1, 1.0]}
  - {shape: box, center: [-1.41, 2.35, 0.178], size: [0.63, 0.42, 0.36], yaw: 5}
  - {shape: sphere, center: [1.01, 2.08, 0.397], radius: 0.40}
  - {shape: sphere, center: [4.11, 1.60, 0.378], radius: 0.38}
  - {shape: box, center: [3.08, -1.11, 0.380], size: [0.34, 0.31, 0.76], yaw: 4}
  - {shape: sphere, center: [-4.30, 0.02, 0.224], radius: 0.22}
  - {shape: cylinder, center: [-3.69, 2.31, 0.412], radius: 0.22, height: 0.82}
  - {shape: sphere, center: [-2.75, -0.12, 0.320], radius: 0.32}
  - {shape: box, center: [1.99, -1.90, 0.301], size: [0.32, 0.78, 0.60], yaw: 2}
  - {shape: cylinder, center: [-0.91, -1.71, 0.266], radius: 0.26, height: 0.53}
  - {shape: box, center: [2.37, 2.18, 0.246], size: [0.72, 0.70, 0.49], yaw: 35}
  - {shape: box, center: [1.28, 0.02, 0.250], size: [0.42, 0.50, 0.50], yaw: 31}
  - {shape: cylinder, center: [3.42, 0.07, 0.418], radius: 0.28, height: 0.84}
starts:
  - [-4.2, -2.3, 40]
  - [-3.6, -2.3, 40]
  - [-4.2, -1.6, 40]
