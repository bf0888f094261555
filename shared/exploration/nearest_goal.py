"""Algorithm 4: select the exploration goal nearest to the robot, applied repeatedly to order them all.

One addition: goals closer than ``min_goal_distance_m`` rank last. The depth sensor cannot see the floor
that close, so such a goal is best seen later, from further away. Algorithm 3 (the nearest goal in a
robot's Voronoi cell) ranks goals by the same key.
"""

from __future__ import annotations

import numpy as np

# Added to the distance of a goal that is too close to observe, so that it sorts after every other goal (m).
TOO_CLOSE_PENALTY_M = 1e6


def observable_distance(d: np.ndarray, min_goal_distance_m: float) -> np.ndarray:
    """Return the ranking key of goals at planar distances ``d``: the distance, too-close goals last."""
    return np.where(d < min_goal_distance_m, d + TOO_CLOSE_PENALTY_M, d)


def order_nearest_observable(goals: np.ndarray, x: float, y: float, min_goal_distance_m: float) -> np.ndarray:
    """Return goals (K, 3) nearest first from (x, y) in the plane, too-close goals last; ties keep order."""
    if len(goals) == 0:
        return goals
    d = np.hypot(goals[:, 0] - x, goals[:, 1] - y)
    return goals[np.argsort(observable_distance(d, min_goal_distance_m), kind="stable")]
