format: octofleet-world/1
name: rooms-20
description: 20 x 20 m, 16 rooms
arena:
  min: [-10.0, -10.0]
  max: [10.0, 10.0]
evaluation:
  min: [-10.0, -10.0, 0.0]
  max: [10.0, 10.0, 0.5]
obstacles:
  - {shape: box, center: [-5.0, -9.0, 0.5], size: [0.1, 2.0, 1.0]}
  - {shape: box, center: [-5.0, -6.0, 0.5], size: [0.1, 2.0, 1.0]}
  - {shape: box, center: [-5.0, -4.0, 0.5], size: [0.1, 2.0, 1.0]}
  - {shape: box, center: [-5.0, -1.0, 0.5], size: [0.1, 2.0, 1.0]}
  - {shape: box, center: [-5.0, 1.0, 0.5], size: [0.1, 2.0, 1.0]}
  - {shape: box, center: [-5.0, 4.0, 0.5], size: [0.1, 2.0, 1.0]}
  - {shape: box, center: [-5.0, 6.0, 0.5], size: [0.1, 2.0, 1.0]}
  - {shape: box, center: [-5.0, 9.0, 0.5], size: [0.1, 2.0, 1.0]}
  - {shape: box, center: [0.0, -9.0, 0.5], size: [0.1, 2.0, 1.0]}
  - {shape: box, center: [0.0, -6.0, 0.5], size: [0.1, 2.0, 1.0]}
  - {shape: box, center: [0.0, -4.0, 0.5], size: [0.1, 2.0, 1.0]}
  - {shape: box, center: [0.0, -1.0, 0.5], size: [0.1, 2.0, 1.0]}
  - {shape: box, center: [0.0, 1.0, 0.5], size: [0.1, 2.0, 1.0]}
  - {shape: box, center: [0.0, 4.0, 0.5], size: [0.1, 2.0, 1.0]}
  - {shape: box, center: [0.0, 6.0, 0.5], size: [0.1, 2.0, 1.0]}
  - {shape: box, center: [0.0, 9.0, 0.5], size: [0.1, 2.0, 1.0]}
  - {shape: box, center: [5.0, -9.0, 0.5], size: [0.1, 2.0, 1.0]}
  - {shape: box, center: [5.0, -6.0, 0.5], size: [0.1, 2.0, 1.0]}
  - {shape: box, center: [5.0, -4.0, 0.5], size: [0.1, 2.0, 1.0]}
  - {shape: box, center: [5.0, -1.0, 0.5], size: [0.1, 2.0, 1.0]}
  - {shape: box, center: [5.0, 1.0, 0.5], size: [0.1, 2.0, 1.0]}
  - {shape: box, center: [5.0, 4.0, 0.5], size: [0.1, 2.0, 1.0]}
  - {shape: box, center: [5.0, 6.0, 0.5], size: [0.1, 2.0, 1.0]}
  - {shape: box, center: [5.0, 9.0, 0.5], size: [0.1, 2.0, 1.0]}
  - {shape: box, center: [-9.0, -5.0, 0.5], size: [2.0, 0.1, 1.0]}
  - {shape: box, center: [-6.0, -5.0, 0.5], size: [2.0, 0.1, 1.0]}
  - {shape: box, center: [-4.0, -5.0, 0.5], size: [2.0, 0.1, 1.0]}
  - {shape: box, center: [-1.0, -5.0, 0.5], size: [2.0, 0.1, 1.0]}
  - {shape: box, center: [1.0, -5.0, 0.5], size: [2.0, 0.1, 1.0]}
  - {shape: box, center: [4.0, -5.0, 0.5], size: [2.0, 0.1, 1.0]}
  - {shape: box, center: [6.0, -5.0, 0.5], size: [2.0, 0.1, 1.0]}
  - {shape: box, center: [9.0, -5.0, 0.5], size: [2.0, 0.1, 1.0]}
  - {shape: box, center: [-9.0, 0.0, 0.5], size: [2.0, 0.1, 1.0]}
  - {shape: box, center: [-6.0, 0.0, 0.5], size: [2.0, 0.1, 1.0]}
  - {shape: box, center: [-4.0, 0.0, 0.5], size: [2.0, 0.1, 1.0]}
  - {shape: box, center: [-1.0, 0.0, 0.5], size: [2.0, 0.1, 1.0]}
  - {shape: box, center: [1.0, 0.0, 0.5], size: [2.0, 0.1, 1.0]}
  - {shape: box, center: [4.0, 0.0, 0.5], size: [2.0, 0.1, 1.0]}
  - {shape: box, center: [6.0, 0.0, 0.5], size: [2.0, 0.1, 1.0]}
  - {shape: box, center: [9.0, 0.0, 0.5], size: [2.0, 0.1, 1.0]}
  - {shape: box, center: [-9.0, 5.0, 0.5], size: [2.0, 0.1, 1.0]}
  - {shape: box, center: [-6.0, 5.0, 0.5], size: [2.0, 0.1, 1.0]}
  - {shape: box, center: [-4.0, 5.0, 0.5], size: [2.0, 0.1, 1.0]}
  - {shape: box, center: [-1.0, 5.0, 0.5], size: [2.0, 0.1, 1.0]}
  - {shape: box, center: [1.0, 5.0, 0.5], size: [2.0, 0.1, 1.0]}
  - {shape: box, center: [4.0, 5.0, 0.5], size: [2.0, 0.1, 1.0]}
  - {shape: box, center: [6.0, 5.0, 0.5], size: [2.0, 0.1, 1.0]}
  - {shape: box, center: [9.0, 5.0, 0.5], size: [2.0, 0.1, 1.0]}
  - {shape: box, center: [-6.5, -6.5, 0.375], size: [1.2, 0.6, 0.75], yaw: 0}
  - {shape: cylinder, center: [-8.7, -8.5, 0.3], radius: 0.25, height: 0.6}
  - {shape: box, center: [-1.5, 8.5, 0.375], size: [1.2, 0.6, 0.75], yaw: 15}
  - {shape: cylinder, center: [-3.7, 6.5, 0.3], radius: 0.25, height: 0.6}
  - {shape: box, center: [3.5, -1.5, 0.375], size: [1.2, 0.6, 0.75], yaw: 30}
  - {shape: cylinder, center: [1.3, -3.5, 0.3], radius: 0.25, height: 0.6}
  - {shape: box, center: [8.5, 3.5, 0.375], size: [1.2, 0.6, 0.75], yaw: 45}
  - {shape: cylinder, center: [6.3, 1.5, 0.3], radius: 0.25, height: 0.6}
  - {shape: box, center: [-6.5, 3.5, 0.375], size: [1.2, 0.6, 0.75], yaw: 60}
  - {shape: cylinder, center: [-8.7, 1.5, 0.3], radius: 0.25, height: 0.6}
  - {shape: box, center: [8.5, -6.5, 0.375], size: [1.2, 0.6, 0.75], yaw: 75}
  - {shape: cylinder, center: [6.3, -8.5, 0.3], radius: 0.25, height: 0.6}
starts:
  - [-7.5, -7.5, 0]
  - [-7.0, -7.5, 0]
  - [-6.5, -7.5, 0]
