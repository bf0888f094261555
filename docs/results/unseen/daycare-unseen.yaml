format: octofleet-world/1
name: daycare-unseen
description: >-
  A 8 x 7 m daycare, written at the end of session 17 after the code was final and tuned on nothing: a
  play room in the south with a low table, a toy shelf and two round pouffes, a 1.1 m opening north into a
  corridor, and a nap room and a kitchen behind 0.9 m doorways, each with a cot or a counter. Three robots
  start in the play room facing east, north and north-east.
arena:
  min: [-4.0, -3.5]
  max: [4.0, 3.5]
  wall_height: 1.0
  wall_thickness: 0.1
evaluation:
  min: [-4.0, -3.5, 0.0]
  max: [4.0, 3.5, 0.5]
obstacles:
  # Play room / corridor wall (y -0.55 .. -0.45), opening at x -0.55 .. 0.55
  - {shape: box, center: [-2.3, -0.5, 0.5], size: [3.5, 0.1, 1.0]}
  - {shape: box, center: [2.3, -0.5, 0.5], size: [3.5, 0.1, 1.0]}
  # Corridor / rooms wall (y 1.0), doorways at x -2.5 .. -1.6 (nap room) and 1.6 .. 2.5 (kitchen)
  - {shape: box, center: [-3.3, 1.0, 0.5], size: [1.4, 0.1, 1.0]}
  - {shape: box, center: [0.0, 1.0, 0.5], size: [3.2, 0.1, 1.0]}
  - {shape: box, center: [3.3, 1.0, 0.5], size: [1.4, 0.1, 1.0]}
  # Nap room / kitchen wall (x 0)
  - {shape: box, center: [0.0, 2.25, 0.5], size: [0.1, 2.5, 1.0]}
  # Play room: low table, toy shelf, two pouffes
  - {shape: box, center: [1.2, -2.2, 0.2], size: [1.0, 0.6, 0.4], yaw: 10}
  - {shape: box, center: [3.5, -2.0, 0.6], size: [0.4, 1.2, 1.2]}
  - {shape: cylinder, center: [-1.0, -1.6, 0.15], radius: 0.25, height: 0.3}
  - {shape: cylinder, center: [-2.6, -2.5, 0.15], radius: 0.22, height: 0.3}
  # Nap room: cot; kitchen: counter
  - {shape: box, center: [-2.2, 2.7, 0.35], size: [1.2, 0.6, 0.7]}
  - {shape: box, center: [2.5, 3.05, 0.45], size: [2.0, 0.6, 0.9]}
starts:
  - [-3.2, -2.8, 0]
  - [-3.2, -1.6, 90]
  - [-2.2, -2.9, 45]
