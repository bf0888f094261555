format: octofleet-world/1
name: narrow-gap
description: >-
  A world made to hold a narrow passage (session 16), not a shipped world. Two 2.2 x 3 m rooms either side
  of a 0.6 m thick partition, joined only by a 0.64 m gap between the partition's north end and the north
  wall. Once the depth noise has spread each face into the cell beside it, the gap is wider than the body
  (0.36 m) and its narrow margin (0.06 m a side), and narrower than the body and the full margin (0.1 m a
  side), as the clinic's couch gap was. The gap is 0.6 m deep, so little of the east room shows through it.
  One robot starts in the west room facing north.
arena: {min: [-2.5, -1.5], max: [2.5, 1.5], wall_height: 1.0, wall_thickness: 0.1}
evaluation: {min: [-2.5, -1.5, 0.0], max: [2.5, 1.5, 0.5]}
obstacles:
  # the partition (x -0.3 .. 0.3), from the south wall to y 0.86: the gap is y 0.86 .. 1.5
  - {shape: box, center: [0.0, -0.32, 0.5], size: [0.6, 2.36, 1.0]}
  # a post in each room
  - {shape: cylinder, center: [-1.4, -0.6, 0.5], radius: 0.15, height: 1.0}
  - {shape: cylinder, center: [1.4, -0.6, 0.5], radius: 0.15, height: 1.0}
starts:
  - [-1.5, 0.4, 90]
