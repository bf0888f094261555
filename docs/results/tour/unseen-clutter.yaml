format: octofleet-world/1
name: unseen-clutter
description: A 9 x 7 m room with a partial wall and 11 random objects (made for a check, not shipped).
arena:
  min: [-4.5, -3.5]
  max: [4.5, 3.5]
  wall_height: 1.0
  wall_thickness: 0.1
evaluation:
  min: [-4.5, -3.5, 0.0]
  max: [4.5, 3.5, 0.5]
obstacles:
  - {shape: box, center: [0.5, -0.8, 0.5], size: [0.1, 3.2, 1.0]}
  - {shape: sphere, center: [2.55, 0.94, 0.391], radius: 0.39}
  - {shape: cylinder, center: [3.40, -1.88, 0.454], radius: 0.35, height: 0.91}
  - {shape: cylinder, center: [1.18, 1.43, 0.186], radius: 0.14, height: 0.37}
  - {shape: sphere, center: [3.39, 2.35, 0.322], radius: 0.32}
  - {shape: box, center: [-0.97, -1.76, 0.262], size: [0.72, 0.70, 0.52], yaw: 35}
  - {shape: sphere, center: [-1.80, 0.71, 0.356], radius: 0.36}
  - {shape: cylinder, center: [-3.41, -0.36, 0.247], radius: 0.21, height: 0.49}
  - {shape: box, center: [-2.99, 1.69, 0.406], size: [0.65, 0.34, 0.81], yaw: 7}
  - {shape: cylinder, center: [-0.28, 1.63, 0.175], radius: 0.25, height: 0.35}
  - {shape: sphere, center: [1.90, -1.39, 0.381], radius: 0.38}
  - {shape: cylinder, center: [-2.81, -1.52, 0.275], radius: 0.32, height: 0.55}
starts:
  - [-3.6, -2.6, 30]
  - [-3.0, -2.6, 30]
