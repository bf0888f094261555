format: octofleet-world/1
name: clinic-unseen
description: >-
  A 9 x 6 m clinic, written in session 15 after the code was final (3b2b536's robot and server code) and
  tuned on nothing: a waiting area in the west with two benches and a post, a 1.2 m doorway east into a
  hall, and two treatment rooms north and south of the hall behind 0.9 m doorways, each with a couch and a
  cabinet. Two robots start in the waiting area facing north and east.
arena:
  min: [-4.5, -3.0]
  max: [4.5, 3.0]
  wall_height: 1.0
  wall_thickness: 0.1
evaluation:
  min: [-4.5, -3.0, 0.0]
  max: [4.5, 3.0, 0.5]
obstacles:
  # Waiting area / hall wall (x -1.05 .. -0.95), doorway at y -0.6 .. 0.6
  - {shape: box, center: [-1.0, -1.8, 0.5], size: [0.1, 2.4, 1.0]}
  - {shape: box, center: [-1.0, 1.8, 0.5], size: [0.1, 2.4, 1.0]}
  # Hall walls (y +-0.8), doorways at x 1.0 .. 1.9 (north) and 2.6 .. 3.5 (south)
  - {shape: box, center: [0.0, 0.8, 0.5], size: [2.0, 0.1, 1.0]}
  - {shape: box, center: [3.2, 0.8, 0.5], size: [2.6, 0.1, 1.0]}
  - {shape: box, center: [0.8, -0.8, 0.5], size: [3.6, 0.1, 1.0]}
  - {shape: box, center: [4.0, -0.8, 0.5], size: [1.0, 0.1, 1.0]}
  # Waiting area: two benches and a post
  - {shape: box, center: [-3.8, 2.2, 0.2], size: [1.2, 0.4, 0.4]}
  - {shape: box, center: [-2.2, -2.4, 0.2], size: [1.0, 0.4, 0.4], yaw: 20}
  - {shape: cylinder, center: [-2.6, 0.6, 0.5], radius: 0.15, height: 1.0}
  # North room: couch and cabinet; south room: couch and cabinet
  - {shape: box, center: [0.5, 2.3, 0.3], size: [1.6, 0.6, 0.6]}
  - {shape: box, center: [4.1, 2.4, 0.9], size: [0.5, 0.9, 1.8]}
  - {shape: box, center: [1.5, -2.3, 0.3], size: [0.7, 1.6, 0.6]}
  - {shape: box, center: [4.1, -2.5, 0.9], size: [0.6, 0.6, 1.8]}
starts:
  - [-3.5, -1.0, 90]
  - [-3.5, 0.0, 0]
