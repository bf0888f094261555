"""Algorithms 2 and 3: the Voronoi division of goals among robots, and the nearest goal in a robot's cell.

``VoronoiCoordinator`` (voronoi_coordinator.py) runs them every server cycle, with its keep-goal and
fill-in rules around them.
"""

from __future__ import annotations

import numpy as np

from shared.exploration.nearest_goal import observable_distance

RobotPositions = dict[str, tuple[float, float]]


def _as_goals(goals: np.ndarray) -> np.ndarray:
    """Return goals as a float (K, D) array; an empty input becomes (0, 3)."""
    goals = np.asarray(goals, dtype=np.float64)
    return goals.reshape(0, 3) if goals.size == 0 else goals


def _planar_d2(goals: np.ndarray, x: float, y: float) -> np.ndarray:
    """Return squared planar distances from (x, y) to each goal."""
    return (goals[:, 0] - x) ** 2 + (goals[:, 1] - y) ** 2


def assign_goals_to_robots(goals: np.ndarray, robots: RobotPositions) -> dict[str, np.ndarray]:
    """Algorithm 2: return per robot the ascending indices of the goals nearest to it (eq. 4.3), ties to the
    first name."""
    goals = _as_goals(goals)
    names = sorted(robots)
    if not names:
        return {}
    d2 = np.stack([_planar_d2(goals, *robots[n][:2]) for n in names])
    owner = np.argmin(d2, axis=0)
    return {n: np.flatnonzero(owner == i) for i, n in enumerate(names)}


def nearest_goal_in_cell(
    goals: np.ndarray, cell: np.ndarray, xy: tuple[float, float], min_goal_distance_m: float
) -> int | None:
    """Algorithm 3: return the index (from ``cell``) of the goal nearest ``xy``, too-close goals last (ties
    go low); None for an empty cell."""
    if len(cell) == 0:
        return None
    d = np.hypot(goals[cell, 0] - xy[0], goals[cell, 1] - xy[1])
    return int(cell[int(np.argmin(observable_distance(d, min_goal_distance_m)))])
