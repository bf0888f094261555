format: octofleet-world/1
name: depot-unseen-20x20
description: >-
  A 20 x 20 m depot, written at the start of session 27 before any run on it and tuned on nothing: a 2 m
  east-west corridor along the north with five offices off it (two joined by an inner door), a north-south
  corridor down the middle-west, a rack hall with four rows of 1.2 m racks and a cold store behind it in
  the west, a workshop, an east room behind a lab and a loading bay through a 2 m opening in the east.
  Doorways are 1.0-1.2 m. The eight robots start where the two corridors meet.
arena:
  min: [-10.0, -10.0]
  max: [10.0, 10.0]
  wall_height: 1.0
  wall_thickness: 0.1
evaluation:
  min: [-10.0, -10.0, 0.0]
  max: [10.0, 10.0, 0.5]
obstacles:
  - {shape: box, center: [-9.500, 6.000, 0.5], size: [1.000, 0.1, 1.0]}
  - {shape: box, center: [-6.800, 6.000, 0.5], size: [2.400, 0.1, 1.0]}
  - {shape: box, center: [-3.300, 6.000, 0.5], size: [2.600, 0.1, 1.0]}
  - {shape: box, center: [0.300, 6.000, 0.5], size: [2.600, 0.1, 1.0]}
  - {shape: box, center: [3.500, 6.000, 0.5], size: [1.800, 0.1, 1.0]}
  - {shape: box, center: [5.700, 6.000, 0.5], size: [0.600, 0.1, 1.0]}
  - {shape: box, center: [-9.300, 4.000, 0.5], size: [1.400, 0.1, 1.0]}
  - {shape: box, center: [-6.000, 4.000, 0.5], size: [2.800, 0.1, 1.0]}
  - {shape: box, center: [-2.800, 4.000, 0.5], size: [1.600, 0.1, 1.0]}
  - {shape: box, center: [1.500, 4.000, 0.5], size: [3.000, 0.1, 1.0]}
  - {shape: box, center: [5.050, 4.000, 0.5], size: [1.900, 0.1, 1.0]}
  - {shape: box, center: [-6.800, 6.900, 0.5], size: [0.1, 1.800, 1.0]}
  - {shape: box, center: [-6.800, 9.400, 0.5], size: [0.1, 1.200, 1.0]}
  - {shape: box, center: [-3.400, 8.000, 0.5], size: [0.1, 4.000, 1.0]}
  - {shape: box, center: [0.000, 8.000, 0.5], size: [0.1, 4.000, 1.0]}
  - {shape: box, center: [3.200, 7.300, 0.5], size: [0.1, 2.600, 1.0]}
  - {shape: box, center: [3.200, 9.800, 0.5], size: [0.1, 0.400, 1.0]}
  - {shape: box, center: [6.000, 3.250, 0.5], size: [0.1, 2.500, 1.0]}
  - {shape: box, center: [6.000, 7.800, 0.5], size: [0.1, 4.400, 1.0]}
  - {shape: box, center: [-2.000, -8.750, 0.5], size: [0.1, 2.500, 1.0]}
  - {shape: box, center: [-2.000, -3.700, 0.5], size: [0.1, 5.400, 1.0]}
  - {shape: box, center: [-2.000, 2.050, 0.5], size: [0.1, 3.900, 1.0]}
  - {shape: box, center: [0.000, -8.000, 0.5], size: [0.1, 4.000, 1.0]}
  - {shape: box, center: [0.000, -2.150, 0.5], size: [0.1, 5.500, 1.0]}
  - {shape: box, center: [0.000, 2.850, 0.5], size: [0.1, 2.300, 1.0]}
  - {shape: box, center: [6.800, 2.000, 0.5], size: [1.600, 0.1, 1.0]}
  - {shape: box, center: [9.400, 2.000, 0.5], size: [1.200, 0.1, 1.0]}
  - {shape: box, center: [2.000, -3.000, 0.5], size: [4.000, 0.1, 1.0]}
  - {shape: box, center: [8.000, -3.000, 0.5], size: [4.000, 0.1, 1.0]}
  - {shape: box, center: [-5.300, -3.000, 0.5], size: [1.400, 0.1, 1.0]}
  - {shape: box, center: [-2.700, -3.000, 0.5], size: [1.400, 0.1, 1.0]}
  - {shape: box, center: [-6.000, -7.500, 0.5], size: [0.1, 5.000, 1.0]}
  - {shape: box, center: [-6.000, -3.450, 0.5], size: [0.1, 0.900, 1.0]}
  - {shape: box, center: [-8.60, 0.60, 0.6], size: [0.5, 4.40, 1.2]}
  - {shape: box, center: [-8.60, -6.40, 0.6], size: [0.5, 4.40, 1.2]}
  - {shape: box, center: [-7.00, 0.60, 0.6], size: [0.5, 4.40, 1.2]}
  - {shape: box, center: [-7.00, -6.40, 0.6], size: [0.5, 4.40, 1.2]}
  - {shape: box, center: [-4.2, 1.6, 0.6], size: [2.6, 0.5, 1.2]}
  - {shape: box, center: [-4.6, -0.6, 0.3], size: [1.0, 0.7, 0.6], yaw: 25}
  - {shape: box, center: [-4.8, -6.5, 0.2], size: [1.0, 1.0, 0.4]}
  - {shape: box, center: [-3.0, -8.6, 0.35], size: [1.2, 0.8, 0.7], yaw: 10}
  - {shape: cylinder, center: [-2.7, -4.2, 0.4], radius: 0.3, height: 0.8}
  - {shape: box, center: [-9.0, 9.3, 0.375], size: [1.4, 0.7, 0.75]}
  - {shape: box, center: [-5.0, 8.0, 0.375], size: [0.8, 1.4, 0.75], yaw: 15}
  - {shape: cylinder, center: [-1.2, 8.6, 0.3], radius: 0.3, height: 0.6}
  - {shape: box, center: [1.6, 9.4, 0.45], size: [2.0, 0.5, 0.9]}
  - {shape: sphere, center: [4.8, 7.6, 0.3], radius: 0.3}
  - {shape: box, center: [8.0, 8.0, 0.45], size: [1.6, 0.8, 0.9]}
  - {shape: box, center: [7.2, 4.6, 0.3], size: [0.6, 0.6, 0.6], yaw: 40}
  - {shape: cylinder, center: [9.2, 5.8, 0.5], radius: 0.25, height: 1.0}
  - {shape: box, center: [8.4, -0.8, 0.25], size: [1.2, 1.2, 0.5], yaw: 30}
  - {shape: box, center: [2.6, 0.2, 0.45], size: [1.6, 0.7, 0.9], yaw: -10}
  - {shape: box, center: [4.8, 2.9, 0.2], size: [0.9, 0.9, 0.4]}
  - {shape: cylinder, center: [1.2, -2.0, 0.35], radius: 0.25, height: 0.7}
  - {shape: box, center: [3.0, -7.0, 0.6], size: [2.4, 1.0, 1.2]}
  - {shape: box, center: [7.5, -6.0, 0.3], size: [1.0, 1.4, 0.6], yaw: 20}
  - {shape: cylinder, center: [5.6, -9.0, 0.4], radius: 0.3, height: 0.8}
  - {shape: box, center: [9.3, -9.3, 0.5], size: [0.8, 0.8, 1.0]}
  - {shape: box, center: [-6.0, 4.25, 0.4], size: [0.8, 0.35, 0.8]}
  - {shape: cylinder, center: [-0.25, -8.5, 0.3], radius: 0.18, height: 0.6}
starts:
  - [-1.5, 4.6, 90]
  - [-0.5, 4.6, 0]
  - [-1.5, 3.4, -90]
  - [-0.5, 3.4, 0]
  - [-1.5, 2.4, -90]
  - [-0.5, 2.4, -90]
  - [0.6, 5.0, 0]
  - [-2.6, 5.0, 180]
