format: octofleet-world/1
name: hostel-unseen
description: >-
  An 8 x 7 m hostel floor, written in session 16 after the code was final (the review commit's robot and
  server code) and tuned on nothing: a common room in the south with a sofa, a low table and a pillar; a
  corridor across the middle behind a 1.0 m doorway; three dormitory rooms north of it behind 0.9 m
  doorways, each with a bunk bed along a wall and a locker. Two robots start in the common room facing
  east and north.
arena:
  min: [-4.0, -3.5]
  max: [4.0, 3.5]
  wall_height: 1.0
  wall_thickness: 0.1
evaluation:
  min: [-4.0, -3.5, 0.0]
  max: [4.0, 3.5, 0.5]
obstacles:
  # Common room / corridor wall at y = -0.5, doorway x 0.0 .. 1.0
  - {shape: box, center: [-2.0, -0.5, 0.5], size: [4.0, 0.1, 1.0]}
  - {shape: box, center: [2.5, -0.5, 0.5], size: [3.0, 0.1, 1.0]}
  # Corridor / dormitory wall at y = 0.9, doorways x -3.2 .. -2.3, -0.4 .. 0.5, 2.4 .. 3.3
  - {shape: box, center: [-3.6, 0.9, 0.5], size: [0.8, 0.1, 1.0]}
  - {shape: box, center: [-1.35, 0.9, 0.5], size: [1.9, 0.1, 1.0]}
  - {shape: box, center: [1.45, 0.9, 0.5], size: [1.9, 0.1, 1.0]}
  - {shape: box, center: [3.65, 0.9, 0.5], size: [0.7, 0.1, 1.0]}
  # Dormitory partitions at x -1.3 and 1.3 (y 0.9 .. 3.5)
  - {shape: box, center: [-1.3, 2.2, 0.5], size: [0.1, 2.6, 1.0]}
  - {shape: box, center: [1.3, 2.2, 0.5], size: [0.1, 2.6, 1.0]}
  # Bunk beds (0.9 x 2.0, 0.7 high) and lockers (0.5 x 0.5, 1.8 high)
  - {shape: box, center: [-3.5, 2.5, 0.35], size: [0.9, 2.0, 0.7]}
  - {shape: box, center: [-1.7, 3.2, 0.9], size: [0.5, 0.5, 1.8]}
  - {shape: box, center: [0.0, 3.0, 0.35], size: [2.0, 0.9, 0.7]}
  - {shape: box, center: [1.6, 1.3, 0.9], size: [0.5, 0.5, 1.8]}
  - {shape: box, center: [3.5, 2.4, 0.35], size: [0.9, 2.0, 0.7]}
  # Common room: sofa, low table, pillar
  - {shape: box, center: [-2.6, -3.0, 0.4], size: [2.0, 0.8, 0.8]}
  - {shape: box, center: [-2.4, -1.8, 0.2], size: [1.0, 0.6, 0.4], yaw: 10}
  - {shape: cylinder, center: [1.8, -2.0, 0.5], radius: 0.2, height: 1.0}
starts:
  - [0.5, -2.5, 0]
  - [-0.5, -1.8, 90]
