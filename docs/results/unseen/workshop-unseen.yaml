format: octofleet-world/1
name: workshop-unseen
description: >-
  A 9 x 6 m workshop, written at the end of session 18 after the code was final and tuned on nothing: a
  west bay with low crates set at odd angles (20, 35 and 70 degrees) and a round drum, a 1.0 m gap through a
  partition at x = 0.5 into an east bay with a rotated workbench, a low pallet and a tall cabinet at 25
  degrees, and a store room in the north-east corner behind a 0.9 m doorway. Two robots start in the west
  bay facing east and north.
arena:
  min: [-4.5, -3.0]
  max: [4.5, 3.0]
  wall_height: 1.0
  wall_thickness: 0.1
evaluation:
  min: [-4.5, -3.0, 0.0]
  max: [4.5, 3.0, 0.5]
obstacles:
  # Partition at x 0.5 (x 0.45 .. 0.55), gap at y -0.2 .. 0.8
  - {shape: box, center: [0.5, -1.6, 0.5], size: [0.1, 2.8, 1.0]}
  - {shape: box, center: [0.5, 1.9, 0.5], size: [0.1, 2.2, 1.0]}
  # Store room in the north-east: wall at y 1.2 from x 2.3 to 4.5, doorway at x 2.3 .. 3.2
  - {shape: box, center: [3.85, 1.2, 0.5], size: [1.3, 0.1, 1.0]}
  - {shape: box, center: [2.3, 2.1, 0.5], size: [0.1, 1.8, 1.0]}
  # West bay: low crates at odd angles, a drum
  - {shape: box, center: [-2.6, 0.9, 0.2], size: [0.5, 0.4, 0.4], yaw: 20}
  - {shape: box, center: [-1.0, -1.4, 0.25], size: [0.6, 0.45, 0.5], yaw: 35}
  - {shape: box, center: [-3.3, 2.2, 0.15], size: [0.45, 0.45, 0.3], yaw: 70}
  - {shape: cylinder, center: [-0.7, 1.6, 0.3], radius: 0.3, height: 0.6}
  # East bay: workbench, low pallet, tall cabinet
  - {shape: box, center: [2.2, -1.8, 0.45], size: [1.4, 0.6, 0.9], yaw: 15}
  - {shape: box, center: [1.5, 0.4, 0.1], size: [0.8, 0.8, 0.2], yaw: 40}
  - {shape: box, center: [3.9, -0.6, 0.8], size: [0.5, 0.9, 1.6], yaw: 25}
  # Store room: shelf
  - {shape: box, center: [3.9, 2.6, 0.4], size: [0.9, 0.4, 0.8]}
starts:
  - [-3.6, -2.2, 0]
  - [-3.6, -1.2, 90]
