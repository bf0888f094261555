"""Algorithms 2 and 3: Voronoi division of goals among robots, then the nearest goal in each robot's cell."""

from __future__ import annotations

import numpy as np

RobotPositions = dict[str, tuple[float, float]]


def _as_goals(goals: np.ndarray) -> np.ndarray:
    """Return goals as a float (K, D) array; an empty input becomes (0, 3)."""
    goals = np.asarray(goals, dtype=np.float64)
    return goals.reshape(0, 3) if goals.size == 0 else goals


def _planar_d2(goals: np.ndarray, x: float, y: float) -> np.ndarray:
    """Return squared planar distances from (x, y) to each goal."""
    return (goals[:, 0] - x) ** 2 + (goals[:, 1] - y) ** 2


def assign_goals_to_robots(goals: np.ndarray, robots: RobotPositions) -> dict[str, np.ndarray]:
    """Return per robot the ascending indices of goals nearest to it (eq. 4.3); ties go to the first name."""
    goals = _as_goals(goals)
    names = sorted(robots)
    if not names:
        return {}
    d2 = np.stack([_planar_d2(goals, *robots[n][:2]) for n in names])
    owner = np.argmin(d2, axis=0)
    return {n: np.flatnonzero(owner == i) for i, n in enumerate(names)}


def select_goal_per_robot(
    goals: np.ndarray, robots: RobotPositions, assignment: dict[str, np.ndarray]
) -> dict[str, int | None]:
    """Return per robot the index of the nearest goal in its cell (ties go low), None for an empty cell."""
    goals = _as_goals(goals)
    out: dict[str, int | None] = {}
    for name in sorted(robots):
        cell = np.asarray(assignment.get(name, ()), dtype=np.int64)
        if len(cell) == 0:
            out[name] = None
            continue
        d2 = _planar_d2(goals[cell], *robots[name][:2])
        out[name] = int(cell[np.argmin(d2)])
    return out


def voronoi_goals(goals: np.ndarray, robots: RobotPositions) -> dict[str, np.ndarray | None]:
    """Return per robot its selected goal coordinates (Algorithm 2 then 3), None when its cell is empty."""
    goals = _as_goals(goals)
    chosen = select_goal_per_robot(goals, robots, assign_goals_to_robots(goals, robots))
    return {n: (None if i is None else goals[i].copy()) for n, i in chosen.items()}
