"""The simulation service: the PyBullet world on the bus."""
