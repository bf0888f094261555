format: octofleet-world/1
name: library-unseen
description: >-
  A 12 x 8 m library, written in session 15 at 26a8a81 before any run on it and tuned on nothing. A
  lobby in the south-west where the robots start, facing three different ways; a reading room north of
  it behind two 1.0 m doorways, with three tall bookshelves making aisles; and an east wing behind a wall
  with two doorways, split by a partial wall into a north room with a long table and a south room with a
  pillar, a tall cabinet and a low bench. Shelves and walls are repeated shapes, the trap for registration.
arena:
  min: [-6.0, -4.0]
  max: [6.0, 4.0]
  wall_height: 1.0
  wall_thickness: 0.1
evaluation:
  min: [-6.0, -4.0, 0.0]
  max: [6.0, 4.0, 0.5]
obstacles:
  # Lobby / reading room wall (y -0.05 .. 0.05, x -6 .. 1), doorways at x -4.5..-3.5 and -1.0..0.0
  - {shape: box, center: [-5.25, 0.0, 0.5], size: [1.5, 0.1, 1.0]}
  - {shape: box, center: [-2.25, 0.0, 0.5], size: [2.5, 0.1, 1.0]}
  - {shape: box, center: [0.5, 0.0, 0.5], size: [1.0, 0.1, 1.0]}
  # East wing wall (x 0.95 .. 1.05), doorways at y -2.5..-1.5 and 2.0..3.0
  - {shape: box, center: [1.0, -3.25, 0.5], size: [0.1, 1.5, 1.0]}
  - {shape: box, center: [1.0, 0.25, 0.5], size: [0.1, 3.5, 1.0]}
  - {shape: box, center: [1.0, 3.5, 0.5], size: [0.1, 1.0, 1.0]}
  # East wing partial wall (y 0.45 .. 0.55, x 3 .. 6): the two rooms open to each other at x 1..3
  - {shape: box, center: [4.5, 0.5, 0.5], size: [3.0, 0.1, 1.0]}
  # Reading room: three bookshelves 2.0 m long, aisles 1.2 m wide
  - {shape: box, center: [-4.8, 2.0, 0.8], size: [0.3, 2.0, 1.6]}
  - {shape: box, center: [-3.3, 2.0, 0.8], size: [0.3, 2.0, 1.6]}
  - {shape: box, center: [-1.8, 2.0, 0.8], size: [0.3, 2.0, 1.6]}
  # Lobby: a round table and a planter
  - {shape: cylinder, center: [-2.0, -2.4, 0.375], radius: 0.4, height: 0.75}
  - {shape: sphere, center: [-0.2, -3.4, 0.25], radius: 0.25}
  # North-east room: a long table and a rotated crate
  - {shape: box, center: [4.0, 2.6, 0.375], size: [2.0, 0.8, 0.75]}
  - {shape: box, center: [2.2, 3.2, 0.25], size: [0.5, 0.5, 0.5], yaw: 45}
  # South-east room: a pillar, a tall cabinet, a low bench
  - {shape: cylinder, center: [3.0, -1.5, 0.5], radius: 0.2, height: 1.0}
  - {shape: box, center: [5.6, -2.8, 0.9], size: [0.6, 1.2, 1.8]}
  - {shape: box, center: [3.8, -3.4, 0.175], size: [1.0, 0.35, 0.35]}
starts:
  - [-5.0, -3.2, 0]
  - [-4.2, -3.2, 45]
  - [-5.0, -2.4, 90]
