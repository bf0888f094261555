"""``oens``: the thesis's two-stage OctoMap exploration (robot stage: Algorithms 1 and 4).

Alone, a robot evaluates its own map with Algorithm 1 and drives to the nearest candidate. With more than one
robot the fleet also runs the server (stage 2, Voronoi assignment), whose goals win in the multiplexer.
``oens-independent`` is the same robot logic with no server: the baseline that shows what coordination buys.
"""

from __future__ import annotations

import numpy as np

from shared.exploration.cluster_goals import cluster_goals
from shared.exploration.stale_goals import StaleGoalFilter
from shared.mapping import FREE, OCCUPIED, UNKNOWN
from shared.strategies.base import ExplorationContext, ExplorationStrategy, register

# Occupied voxels whose centre is this high above the floor mark an obstacle column (below: floor returns).
OBSTACLE_COLUMN_MIN_Z_M = 0.1


def unexplored_clusters(
    ctx: ExplorationContext,
    cluster_size_m,
    unknown_fraction: float,
    skip_obstacle_columns: bool = True,
    frontier_only: bool = True,
) -> np.ndarray:
    """Return Algorithm 1's candidate goals inside the (possibly rotated) boundary, minus unreachable ones.

    Two filters keep robots away from clusters no pose can explore: with ``skip_obstacle_columns``, unknown
    voxels in a column holding an obstacle surface count as known (an obstacle's inside); with
    ``frontier_only``, a cluster must hold an unknown voxel next to a known-free one (unknown space walled
    off by obstacles, or not yet reached, waits until the known free space reaches it)."""
    area = ctx.boundary.aabb_local()
    states, origin = ctx.map.states_box(area.lo, area.hi)
    if states.size == 0:
        return np.zeros((0, 3))
    inside = ctx.boundary.column_mask(origin, ctx.map.resolution_m, states.shape[:2])
    # Voxels outside the real area count as known, so they never make a cluster look unexplored.
    states = np.where(inside[:, :, None], states, np.int8(FREE))
    frontier = frontier_voxels(states) if frontier_only else None
    if skip_obstacle_columns:
        states = _known_inside_obstacles(states, origin, ctx.map.resolution_m)
    goals = cluster_goals(states, origin, ctx.map.resolution_m, cluster_size_m, unknown_fraction, frontier)
    if len(goals):
        goals = goals[ctx.boundary.contains_xy(goals)]
    return ctx.unreachable.filter(goals)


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


def _known_inside_obstacles(states: np.ndarray, origin: np.ndarray, resolution_m: float) -> np.ndarray:
    """Return states with the unknown voxels of obstacle columns set to FREE (counted as known)."""
    z = origin[2] + (np.arange(states.shape[2]) + 0.5) * resolution_m
    obstacle_col = np.any(states[:, :, z >= OBSTACLE_COLUMN_MIN_Z_M] == OCCUPIED, axis=2)
    hidden = obstacle_col[:, :, None] & (states == UNKNOWN)
    return np.where(hidden, np.int8(FREE), states)


def order_nearest_observable(goals: np.ndarray, x: float, y: float, min_goal_distance_m: float) -> np.ndarray:
    """Order goals nearest first (Algorithm 4, applied repeatedly), but put goals closer than
    ``min_goal_distance_m`` last: the sensor cannot see the floor that close, so they are best seen later
    from further away."""
    if len(goals) == 0:
        return goals
    d = np.hypot(goals[:, 0] - x, goals[:, 1] - y)
    key = np.where(d < min_goal_distance_m, d + 1e6, d)
    return goals[np.argsort(key, kind="stable")]


@register
class Oens(ExplorationStrategy):
    """Nearest unexplored voxel cluster (Algorithms 1 and 4); Voronoi server with several robots."""

    name = "oens"
    coordinator = "voronoi"
    scan_on_arrival = True

    def __init__(
        self,
        cluster_size_m: tuple[float, float, float] = (0.25, 0.25, 0.25),
        unknown_fraction: float = 0.5,
        min_goal_distance_m: float = 0.8,
    ) -> None:
        if not 0.0 < unknown_fraction <= 1.0:
            raise ValueError("unknown_fraction must be in (0, 1]")
        if min(cluster_size_m) <= 0:
            raise ValueError("cluster_size_m must be positive")
        self.cluster_size_m = tuple(cluster_size_m)
        self.unknown_fraction = unknown_fraction
        self.min_goal_distance_m = min_goal_distance_m
        self.stale = StaleGoalFilter()

    def candidates(self, ctx: ExplorationContext) -> np.ndarray:
        """Return Algorithm 1's candidates, nearest observable first."""
        goals = unexplored_clusters(ctx, self.cluster_size_m, self.unknown_fraction)
        if self.stale.update(goals, [(ctx.pose.x, ctx.pose.y)], ctx.now_s, ctx.unreachable):
            goals = ctx.unreachable.filter(goals)
        return order_nearest_observable(goals, ctx.pose.x, ctx.pose.y, self.min_goal_distance_m)

    def still_useful(self, goal: np.ndarray, ctx: ExplorationContext) -> bool:
        """Keep the goal while its cluster is still a candidate."""
        goals = unexplored_clusters(ctx, self.cluster_size_m, self.unknown_fraction)
        if len(goals) == 0:
            return False
        return bool(
            np.min(np.hypot(goals[:, 0] - goal[0], goals[:, 1] - goal[1]) + np.abs(goals[:, 2] - goal[2]))
            < 1e-6
        )

    def on_finished(self, goal: np.ndarray, ctx: ExplorationContext) -> None:
        """A goal still unexplored after the robot reached it and scanned cannot be explored: drop it."""
        if self.still_useful(goal, ctx):
            ctx.unreachable.add(goal)


@register
class OensIndependent(Oens):
    """The same robot logic with no server: every robot explores alone."""

    name = "oens-independent"
    coordinator = None
