format: octofleet-world/1
name: office
description: >-
  A 12 x 8 m office: an east-west corridor (1.5 m wide) with three rooms to the north and two to the
  south, 1.0 m doorways, a door between the two southern rooms, and a few pieces of furniture.
  Interior walls are 0.1 m thick and 1.0 m high. All four robots start in the corridor.
arena:
  min: [-6.0, -4.0]
  max: [6.0, 4.0]
  wall_height: 1.0
  wall_thickness: 0.1
evaluation:
  min: [-6.0, -4.0, 0.0]
  max: [6.0, 4.0, 0.5]
obstacles:
  # North corridor wall (y 0.75 .. 0.85), doorways at x -4.5..-3.5, -0.5..0.5, 3.5..4.5
  - {shape: box, center: [-5.25, 0.8, 0.5], size: [1.5, 0.1, 1.0]}
  - {shape: box, center: [-2.0, 0.8, 0.5], size: [3.0, 0.1, 1.0]}
  - {shape: box, center: [2.0, 0.8, 0.5], size: [3.0, 0.1, 1.0]}
  - {shape: box, center: [5.25, 0.8, 0.5], size: [1.5, 0.1, 1.0]}
  # South corridor wall (y -0.85 .. -0.75), doorways at x -3.5..-2.5 and 2.5..3.5
  - {shape: box, center: [-4.75, -0.8, 0.5], size: [2.5, 0.1, 1.0]}
  - {shape: box, center: [0.0, -0.8, 0.5], size: [5.0, 0.1, 1.0]}
  - {shape: box, center: [4.75, -0.8, 0.5], size: [2.5, 0.1, 1.0]}
  # North room dividers at x = -2 and x = 2
  - {shape: box, center: [-2.0, 2.425, 0.5], size: [0.1, 3.15, 1.0]}
  - {shape: box, center: [2.0, 2.425, 0.5], size: [0.1, 3.15, 1.0]}
  # South room divider at x = 0, with a doorway at y -3.2 .. -2.2
  - {shape: box, center: [0.0, -3.6, 0.5], size: [0.1, 0.8, 1.0]}
  - {shape: box, center: [0.0, -1.525, 0.5], size: [0.1, 1.35, 1.0]}
  # Furniture
  - {shape: box, center: [-4.0, 3.0, 0.375], size: [1.2, 0.6, 0.75]}
  - {shape: box, center: [0.0, 2.6, 0.375], size: [1.0, 1.0, 0.75]}
  - {shape: box, center: [5.2, 2.4, 0.9], size: [0.4, 1.4, 1.8]}
  - {shape: cylinder, center: [3.2, 3.2, 0.3], radius: 0.2, height: 0.6}
  - {shape: box, center: [-4.0, -2.6, 0.375], size: [1.6, 0.8, 0.75]}
  - {shape: box, center: [2.0, -3.0, 0.5], size: [0.6, 0.6, 1.0], yaw: 15}
  - {shape: box, center: [4.5, -3.0, 0.4], size: [1.8, 0.8, 0.8]}
starts:
  - [-5.0, 0.0, 0]
  - [-4.2, 0.0, 0]
  - [-3.4, 0.0, 0]
  - [-2.6, 0.0, 0]
