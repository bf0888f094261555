format: octofleet-world/1
name: twin-rooms
description: >-
  A world made to fool registration (issue 15), not a shipped world. Two 4 x 4 m rooms side by side, alike
  under a 4 m shift: the same box and the same post at the same places in each, and each robot starts at
  the same place in its room, facing the same way. Only the 1.0 m doorway between them tells the rooms
  apart: it is in the east wall of the west room and in the west wall of the east room. Each robot's first
  map fits the other's room as well as its own.
arena: {min: [-4.0, -2.0], max: [4.0, 2.0], wall_height: 1.0, wall_thickness: 0.1}
evaluation: {min: [-4.0, -2.0, 0.0], max: [4.0, 2.0, 0.5]}
obstacles:
  # the dividing wall (x -0.05 .. 0.05), doorway at y 0.5 .. 1.5
  - {shape: box, center: [0.0, -0.75, 0.5], size: [0.1, 2.5, 1.0]}
  - {shape: box, center: [0.0, 1.75, 0.5], size: [0.1, 0.5, 1.0]}
  # the west room's furniture, and the same 4 m east
  - {shape: box, center: [-2.8, 1.0, 0.3], size: [0.6, 0.6, 0.6]}
  - {shape: cylinder, center: [-1.2, -1.1, 0.5], radius: 0.2, height: 1.0}
  - {shape: box, center: [1.2, 1.0, 0.3], size: [0.6, 0.6, 0.6]}
  - {shape: cylinder, center: [2.8, -1.1, 0.5], radius: 0.2, height: 1.0}
starts:
  - [-2.0, -0.6, 0]
  - [2.0, -0.6, 0]
