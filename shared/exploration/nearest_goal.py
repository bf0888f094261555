"""Algorithm 4: select the exploration goal nearest to the robot."""

from __future__ import annotations

import numpy as np


def nearest_goal(goals: np.ndarray, x: float, y: float) -> int | None:
    """Return the index of the goal (K, 2|3) nearest to (x, y) in the plane; ties go low; None when K = 0."""
    goals = np.asarray(goals, dtype=np.float64)
    if len(goals) == 0:
        return None
    d2 = (goals[:, 0] - x) ** 2 + (goals[:, 1] - y) ** 2
    return int(np.argmin(d2))
