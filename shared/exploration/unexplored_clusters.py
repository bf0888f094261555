"""Algorithm 1 as the robot and the server both run it: the candidate goals of a map inside a boundary.

``cluster_goals`` (cluster_goals.py) is the algorithm's core: the clusters whose unknown fraction reaches
the threshold. Around it, this file applies the boundary and the two filters that keep robots away from
clusters no pose can explore, then removes the unreachable set (Algorithm 1, lines 18-20):

* with ``skip_obstacle_columns``, unknown voxels in a column holding an obstacle surface count as known
  (an obstacle's inside);
* with ``frontier_only``, a cluster must hold an unknown voxel next to a known-free one (unknown space
  walled off by obstacles, or not yet reached, waits until the known free space reaches it).
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from shared.boundary import Boundary
from shared.exploration.cluster_goals import cluster_goals
from shared.exploration.goal_set import GoalSet
from shared.mapping import FREE, OCCUPIED, UNKNOWN
from shared.mapping.voxel_map import VoxelMap

# Occupied voxels whose centre is this high above the floor mark an obstacle column (below: floor returns).
OBSTACLE_COLUMN_MIN_Z_M = 0.1
# The states as int8, as the kernel compares them with int8 voxels.
_UNKNOWN, _FREE, _OCCUPIED = np.int8(UNKNOWN), np.int8(FREE), np.int8(OCCUPIED)


@dataclass(frozen=True)
class ClusterGoalSettings:
    """Algorithm 1's parameters: cluster edge lengths (m) and the unknown fraction that makes a goal."""

    cluster_size_m: tuple[float, float, float] = (0.25, 0.25, 0.25)
    unknown_fraction: float = 0.5
    skip_obstacle_columns: bool = True
    frontier_only: bool = True

    def __post_init__(self) -> None:
        if not 0.0 < self.unknown_fraction <= 1.0:
            raise ValueError("unknown_fraction must be in (0, 1]")
        if min(self.cluster_size_m) <= 0:
            raise ValueError("cluster_size_m must be positive")


def unexplored_clusters(
    vmap: VoxelMap, boundary: Boundary, unreachable: GoalSet, settings: ClusterGoalSettings
) -> np.ndarray:
    """Return Algorithm 1's goals (K, 3) inside the (possibly rotated) boundary, minus the unreachable."""
    area = boundary.aabb_local()
    states, origin = vmap.states_box(area.lo, area.hi)
    if states.size == 0:
        return np.zeros((0, 3))
    inside = boundary.column_mask(origin, vmap.resolution_m, states.shape[:2])
    states, frontier = goal_states(states, inside, origin, vmap.resolution_m, settings)
    goals = cluster_goals(
        states, origin, vmap.resolution_m, settings.cluster_size_m, settings.unknown_fraction, frontier
    )
    if len(goals):
        goals = goals[boundary.contains_xy(goals)]
    return unreachable.filter(goals)


def goal_states(
    states: np.ndarray,
    inside: np.ndarray,
    origin: np.ndarray,
    resolution_m: float,
    settings: ClusterGoalSettings,
) -> tuple[np.ndarray, np.ndarray | None]:
    """Return the states Algorithm 1 counts and its frontier mask (None without ``frontier_only``) for a block
    of voxel states whose columns ``inside`` marks in the area (per column: a region of the map works too)."""
    # The frontier is found with the voxels outside the area as no free space (as beyond the edge of an
    # axis-aligned area, where the block ends): set free, they would make every unknown voxel along a rotated
    # edge look like a frontier voxel. Voxels outside the real area count as known, so they never make a
    # cluster look unexplored. One pass: the same as frontier_voxels and known_inside_obstacles applied to
    # the masked states (tested so), without their temporary blocks.
    z = origin[2] + (np.arange(states.shape[2]) + 0.5) * resolution_m
    counted, frontier = _goal_states_kernel(
        np.ascontiguousarray(states, dtype=np.int8),
        np.ascontiguousarray(inside, dtype=np.bool_),
        z >= OBSTACLE_COLUMN_MIN_Z_M,
        settings.skip_obstacle_columns,
    )
    return counted, (frontier if settings.frontier_only else None)


@numba.njit(cache=True)
def _goal_states_kernel(states, inside, obstacle_z, skip_obstacle_columns):
    """Return (counted states, frontier mask) of a block: columns outside ``inside`` FREE and no frontier
    (their voxels are no free space to the frontier test); unknown voxels of columns holding an OCCUPIED
    voxel at an ``obstacle_z`` height FREE; frontier voxels as frontier_voxels finds them."""
    nx, ny, nz = states.shape
    counted = np.empty_like(states)
    frontier = np.zeros(states.shape, dtype=np.bool_)
    for x in range(nx):
        for y in range(ny):
            if not inside[x, y]:
                counted[x, y, :] = _FREE
                continue
            obstacle = False
            if skip_obstacle_columns:
                for z in range(nz):
                    if obstacle_z[z] and states[x, y, z] == _OCCUPIED:
                        obstacle = True
                        break
            for z in range(nz):
                s = states[x, y, z]
                if s != _UNKNOWN:
                    counted[x, y, z] = s
                    continue
                counted[x, y, z] = _FREE if obstacle else _UNKNOWN
                frontier[x, y, z] = (
                    (z > 0 and states[x, y, z - 1] == _FREE)
                    or (z + 1 < nz and states[x, y, z + 1] == _FREE)
                    or (x > 0 and inside[x - 1, y] and states[x - 1, y, z] == _FREE)
                    or (x + 1 < nx and inside[x + 1, y] and states[x + 1, y, z] == _FREE)
                    or (y > 0 and inside[x, y - 1] and states[x, y - 1, z] == _FREE)
                    or (y + 1 < ny and inside[x, y + 1] and states[x, y + 1, z] == _FREE)
                )
    return counted, frontier


def frontier_voxels(states: np.ndarray) -> np.ndarray:
    """Return the bool mask of UNKNOWN voxels with a FREE 6-neighbour (3D frontier voxels)."""
    free = states == FREE
    near_free = np.zeros_like(free)
    for axis in range(3):
        n = free.shape[axis]
        if n < 2:
            continue
        lo = [slice(None)] * 3
        hi = [slice(None)] * 3
        lo[axis], hi[axis] = slice(0, n - 1), slice(1, n)
        near_free[tuple(lo)] |= free[tuple(hi)]
        near_free[tuple(hi)] |= free[tuple(lo)]
    return near_free & (states == UNKNOWN)


def known_inside_obstacles(states: np.ndarray, origin: np.ndarray, resolution_m: float) -> np.ndarray:
    """Return states with the unknown voxels of obstacle columns set to FREE (counted as known)."""
    z = origin[2] + (np.arange(states.shape[2]) + 0.5) * resolution_m
    obstacle_col = np.any(states[:, :, z >= OBSTACLE_COLUMN_MIN_Z_M] == OCCUPIED, axis=2)
    hidden = obstacle_col[:, :, None] & (states == UNKNOWN)
    return np.where(hidden, np.int8(FREE), states)
