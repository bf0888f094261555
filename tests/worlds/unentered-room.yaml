format: octofleet-world/1
name: unentered-room
description: >-
  Regression world for an early "done" (issue 13), not a shipped world. A 9 m dead-end corridor (1.2 m
  wide) with a shallow north room (x -1 .. 4.5, 1.7 m deep) behind a 0.7 m doorway that faces the corridor,
  and a south room at the corridor's far end. The robot starts at the west end facing east; it drives the
  corridor past the doorway to the south room and back. With the stale filter that dropped goals a robot
  had merely been near (before issue 13), the frontier just inside the doorway was dropped while the robot
  worked in the corridor and oens reported no_goals at 96.9 % (seed 1), the north room's east part never
  seen.
arena: {min: [-4.5, -2.5], max: [4.5, 2.4], wall_height: 1.0, wall_thickness: 0.1}
evaluation: {min: [-4.5, -2.5, 0.0], max: [4.5, 2.4, 0.5]}
obstacles:
  # corridor north wall (y 0.6 .. 0.7), doorway x 1.0 .. 1.7 into the shallow north room (x -1 .. 4.5)
  - {shape: box, center: [-1.75, 0.65, 0.5], size: [5.5, 0.1, 1.0]}
  - {shape: box, center: [3.1, 0.65, 0.5], size: [2.8, 0.1, 1.0]}
  - {shape: box, center: [-1.05, 1.55, 0.5], size: [0.1, 1.7, 1.0]}
  - {shape: box, center: [-2.75, 1.55, 0.5], size: [3.5, 1.7, 1.0]}
  # corridor south wall (y -0.7 .. -0.6), doorway x 3.6 .. 4.4 into the south room (x 1 .. 4.5)
  - {shape: box, center: [-0.45, -0.65, 0.5], size: [8.1, 0.1, 1.0]}
  - {shape: box, center: [4.45, -0.65, 0.5], size: [0.1, 0.1, 1.0]}
  - {shape: box, center: [0.95, -1.6, 0.5], size: [0.1, 1.8, 1.0]}
  - {shape: box, center: [-1.8, -1.6, 0.5], size: [5.4, 1.8, 1.0]}
starts:
  - [-4.0, 0.0, 0]
