"""Volumetric occupancy mapping with OctoMap semantics."""

# Voxel / cell states used across mapping, exploration and planning (int8).
UNKNOWN = -1
FREE = 0
OCCUPIED = 1
