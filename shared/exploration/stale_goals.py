"""Dropping candidate goals that stay unexplored although a robot has been close for a while.

A cluster that is still "unexplored" after robots spent ``stale_after_s`` within ``near_m`` of it holds
voxels no pose can see (behind an obstacle, under a sphere, in a wall corner). Visiting it would cost a trip
and a scan for nothing, so it joins the unreachable set instead.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from shared.exploration.goal_set import GoalSet

# Goals are matched across calls on a 1 cm lattice (keys per metre).
KEY_PER_M = 100


@dataclass(frozen=True)
class StaleGoalSettings:
    """How near (m) and for how long (s) robots must have been for a goal to count as stale."""

    near_m: float = 1.5
    stale_after_s: float = 20.0


class StaleGoalFilter:
    """Accumulates, per candidate goal, the time some robot spent near it."""

    def __init__(
        self, near_m: float = StaleGoalSettings.near_m, stale_after_s: float = StaleGoalSettings.stale_after_s
    ) -> None:
        self.near_m = near_m
        self.stale_after_s = stale_after_s
        self._near_s: dict[tuple[int, int, int], float] = {}
        self._last_s: float | None = None

    def update(
        self, goals: np.ndarray, robots_xy: list[tuple[float, float]], now_s: float, unreachable: GoalSet
    ) -> int:
        """Account the time since the last call to goals with a robot near; mark stale ones unreachable.
        Return how many goals were marked."""
        dt = 0.0 if self._last_s is None else max(0.0, now_s - self._last_s)
        self._last_s = now_s
        if len(goals) == 0 or not robots_xy or dt == 0.0:
            return 0
        xy = np.asarray(robots_xy, dtype=float)
        d = np.hypot(goals[:, None, 0] - xy[None, :, 0], goals[:, None, 1] - xy[None, :, 1]).min(axis=1)
        marked = 0
        for goal, near in zip(goals, d <= self.near_m, strict=True):
            if not near:
                continue
            key = tuple(int(round(v * KEY_PER_M)) for v in goal[:3])
            self._near_s[key] = self._near_s.get(key, 0.0) + dt
            if self._near_s[key] >= self.stale_after_s:
                marked += int(unreachable.add(goal))
        return marked
