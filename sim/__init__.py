"""The simulated world: PyBullet physics, robots, depth sensors, noisy odometry/SLAM and ground truth."""
