format: octofleet-world/1
name: campus-20x20
description: >-
  A 20 x 20 m campus: two 2.0 m corridors cross in the middle and split the floor into four quarters.
  North-west: four rooms (2 x 2), two of them reached only through a neighbour. North-east: an open lab
  cluttered with ten pieces. South-west: two long rooms with rows of desks. South-east: a pillared hall
  with two rooms behind it, one reached only through the hall. Every doorway is 1.2 m wide; interior walls
  are 0.1 m thick and 1.0 m high. A few cabinets and benches stand against the corridor walls. All eight
  robots start where the corridors cross.
arena:
  min: [-10.0, -10.0]
  max: [10.0, 10.0]
  wall_height: 1.0
  wall_thickness: 0.1
evaluation:
  min: [-10.0, -10.0, 0.0]
  max: [10.0, 10.0, 0.5]
obstacles:
  # Walls: boxes 0.1 m thick, 1.0 m high, with 1.2 m doorways
  # East-west corridor, north wall, west half (doorways to NW rooms)
  - {shape: box, center: [-9.200, 1.050, 0.5], size: [1.600, 0.1, 1.0]}
  - {shape: box, center: [-5.550, 1.050, 0.5], size: [3.300, 0.1, 1.0]}
  - {shape: box, center: [-1.850, 1.050, 0.5], size: [1.700, 0.1, 1.0]}
  # East-west corridor, north wall, east half (doorways to the NE lab)
  - {shape: box, center: [2.000, 1.050, 0.5], size: [2.000, 0.1, 1.0]}
  - {shape: box, center: [5.850, 1.050, 0.5], size: [3.300, 0.1, 1.0]}
  - {shape: box, center: [9.350, 1.050, 0.5], size: [1.300, 0.1, 1.0]}
  # East-west corridor, south wall, west half (doorways to SW rooms)
  - {shape: box, center: [-9.200, -1.050, 0.5], size: [1.600, 0.1, 1.0]}
  - {shape: box, center: [-5.550, -1.050, 0.5], size: [3.300, 0.1, 1.0]}
  - {shape: box, center: [-1.850, -1.050, 0.5], size: [1.700, 0.1, 1.0]}
  # East-west corridor, south wall, east half (doorway to the SE hall)
  - {shape: box, center: [3.000, -1.050, 0.5], size: [4.000, 0.1, 1.0]}
  - {shape: box, center: [8.100, -1.050, 0.5], size: [3.800, 0.1, 1.0]}
  # North-south corridor, west wall, north half
  - {shape: box, center: [-1.050, 4.150, 0.5], size: [0.1, 6.100, 1.0]}
  - {shape: box, center: [-1.050, 9.200, 0.5], size: [0.1, 1.600, 1.0]}
  # North-south corridor, east wall, north half (doorway to the NE lab)
  - {shape: box, center: [1.050, 3.050, 0.5], size: [0.1, 3.900, 1.0]}
  - {shape: box, center: [1.050, 8.100, 0.5], size: [0.1, 3.800, 1.0]}
  # North-south corridor, west wall, south half
  - {shape: box, center: [-1.050, -8.250, 0.5], size: [0.1, 3.500, 1.0]}
  - {shape: box, center: [-1.050, -3.200, 0.5], size: [0.1, 4.200, 1.0]}
  # North-south corridor, east wall, south half
  - {shape: box, center: [1.050, -9.200, 0.5], size: [0.1, 1.600, 1.0]}
  - {shape: box, center: [1.050, -5.550, 0.5], size: [0.1, 3.300, 1.0]}
  - {shape: box, center: [1.050, -1.900, 0.5], size: [0.1, 1.600, 1.0]}
  # NW rooms: divider at x = -5.55 (doorway between the two northern rooms)
  - {shape: box, center: [-5.550, 4.300, 0.5], size: [0.1, 6.400, 1.0]}
  - {shape: box, center: [-5.550, 9.350, 0.5], size: [0.1, 1.300, 1.0]}
  # NW rooms: divider at y = 5.55, west room (doorway north-south)
  - {shape: box, center: [-9.200, 5.550, 0.5], size: [1.600, 0.1, 1.0]}
  - {shape: box, center: [-6.400, 5.550, 0.5], size: [1.600, 0.1, 1.0]}
  # NW rooms: divider at y = 5.55, east room (closed)
  - {shape: box, center: [-3.300, 5.550, 0.5], size: [4.400, 0.1, 1.0]}
  # SW rooms: divider at x = -5.55 (doorway between them)
  - {shape: box, center: [-5.550, -9.250, 0.5], size: [0.1, 1.500, 1.0]}
  - {shape: box, center: [-5.550, -4.200, 0.5], size: [0.1, 6.200, 1.0]}
  # SE: divider at y = -5.55 (doorway from the hall into the south-east room)
  - {shape: box, center: [4.300, -5.550, 0.5], size: [6.400, 0.1, 1.0]}
  - {shape: box, center: [9.350, -5.550, 0.5], size: [1.300, 0.1, 1.0]}
  # SE: divider at x = 5.55 between the two southern rooms (closed)
  - {shape: box, center: [5.550, -7.800, 0.5], size: [0.1, 4.400, 1.0]}
  # Corridor furniture, against the walls (each leaves at least 1.5 m of corridor)
  - {shape: box, center: [-6.0, 0.8, 0.4], size: [0.6, 0.4, 0.8]}
  - {shape: box, center: [0.75, 4.0, 0.225], size: [0.5, 1.0, 0.45]}
  - {shape: box, center: [-0.75, -3.0, 0.3], size: [0.5, 0.8, 0.6]}
  - {shape: cylinder, center: [8.0, -0.8, 0.5], radius: 0.2, height: 1.0}
  # NW rooms
  - {shape: box, center: [-8.0, 3.5, 0.375], size: [1.4, 0.8, 0.75]}
  - {shape: cylinder, center: [-6.5, 4.4, 0.3], radius: 0.25, height: 0.6}
  - {shape: box, center: [-3.6, 3.8, 0.375], size: [1.0, 0.6, 0.75], yaw: 20}
  - {shape: sphere, center: [-2.1, 2.3, 0.3], radius: 0.3}
  - {shape: box, center: [-3.3, 9.7, 0.5], size: [2.0, 0.6, 1.0]}
  - {shape: cylinder, center: [-4.2, 7.2, 0.4], radius: 0.3, height: 0.8}
  - {shape: box, center: [-8.6, 8.6, 0.25], size: [0.8, 0.8, 0.5], yaw: 30}
  - {shape: box, center: [-9.7, 6.8, 0.45], size: [0.6, 1.2, 0.9]}
  # NE lab: clutter
  - {shape: box, center: [3.0, 3.2, 0.3], size: [0.8, 0.5, 0.6], yaw: 15}
  - {shape: cylinder, center: [5.5, 2.8, 0.35], radius: 0.3, height: 0.7}
  - {shape: box, center: [8.2, 3.5, 0.375], size: [1.2, 0.6, 0.75]}
  - {shape: sphere, center: [3.5, 6.0, 0.35], radius: 0.35}
  - {shape: box, center: [6.0, 5.0, 0.45], size: [0.6, 0.6, 0.9], yaw: 45}
  - {shape: cylinder, center: [8.5, 6.4, 0.5], radius: 0.25, height: 1.0}
  - {shape: box, center: [2.8, 8.5, 0.25], size: [0.7, 0.7, 0.5]}
  - {shape: box, center: [5.4, 7.9, 0.3], size: [1.4, 0.5, 0.6], yaw: -20}
  - {shape: sphere, center: [7.6, 8.6, 0.3], radius: 0.3}
  - {shape: box, center: [9.6, 9.6, 0.4], size: [0.8, 0.8, 0.8]}
  # SW rooms: desks
  - {shape: box, center: [-8.0, -4.0, 0.375], size: [1.6, 0.8, 0.75]}
  - {shape: box, center: [-8.0, -6.6, 0.375], size: [1.6, 0.8, 0.75]}
  - {shape: cylinder, center: [-6.8, -2.6, 0.3], radius: 0.25, height: 0.6}
  - {shape: box, center: [-9.7, -8.8, 0.5], size: [0.6, 1.5, 1.0]}
  - {shape: box, center: [-3.3, -4.0, 0.375], size: [0.8, 1.4, 0.75], yaw: 10}
  - {shape: sphere, center: [-2.3, -7.2, 0.35], radius: 0.35}
  - {shape: box, center: [-4.2, -9.7, 0.25], size: [1.4, 0.6, 0.5]}
  # SE hall and rooms
  - {shape: cylinder, center: [4.0, -3.3, 0.5], radius: 0.2, height: 1.0}
  - {shape: cylinder, center: [7.0, -3.3, 0.5], radius: 0.2, height: 1.0}
  - {shape: box, center: [9.5, -2.0, 0.3], size: [1.0, 0.8, 0.6]}
  - {shape: box, center: [5.5, -4.3, 0.225], size: [1.2, 0.5, 0.45]}
  - {shape: box, center: [3.3, -7.8, 0.25], size: [1.0, 1.0, 0.5], yaw: 30}
  - {shape: cylinder, center: [2.2, -9.0, 0.3], radius: 0.25, height: 0.6}
  - {shape: box, center: [7.8, -8.0, 0.5], size: [0.6, 0.6, 1.0]}
  - {shape: sphere, center: [9.7, -9.7, 0.3], radius: 0.3}
starts:
  - [-0.4, 0.45, 135]
  - [0.4, -0.45, -45]
  - [0.4, 0.45, 45]
  - [-0.4, -0.45, -135]
  - [-1.2, 0.45, 180]
  - [1.2, -0.45, 0]
  - [1.2, 0.45, 0]
  - [-1.2, -0.45, 180]
