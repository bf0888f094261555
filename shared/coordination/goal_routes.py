"""The way to each robot's goal on the merged map, sent with the goal (``GoalsMsg.goal_route``).

A robot plans on its own map, where the rooms that only the others have seen are unknown and count as
free: sent across the site, it plans through walls it has never seen and finds them on the way (campus,
8 robots: a drive the server estimated at 41.5 s took 67 s). The server knows those walls. It plans each
goal's way once over the floor the merged map knows (``MergedMapPlanning.route``), from where the robot
stands when the goal is given, and keeps it while the goal stays within ``same_goal_m``; the robot follows
it while its own map and the other robots leave it clear (PlanningModule.plan's ``hint``), and its
look-ahead takes that floor as seen (shared/robot/safety.py's ``SeenWay``).
"""

from __future__ import annotations

import math

import numpy as np

from shared.coordination.merged_map_planning import MergedMapPlanning

# A goal moved this little (m) is the same goal (the routing coordinator moves a kept viewpoint by up to
# its keep radius, 0.5 m): its way is kept, and the robot ends it at its own target.
SAME_GOAL_M = 0.5


class GoalRoutes:
    """Per robot: the goal (root frame) whose way was planned, that way ((N, 2), or None: no path), and
    whether it was planned at the planner's narrow margin."""

    def __init__(self, same_goal_m: float = SAME_GOAL_M, max_points: int | None = None) -> None:
        self.same_goal_m = same_goal_m
        self.max_points = max_points  # a longer way is not sent (the wire's limit)
        self._kept: dict[str, tuple[np.ndarray, np.ndarray | None, bool]] = {}
        self.planned = 0  # ways planned (one A* on the merged grid each)

    def route(
        self, name: str, start_xy: tuple[float, float], goal: np.ndarray, planning: MergedMapPlanning
    ) -> np.ndarray | None:
        """Return the way (N, 2), root frame, from ``start_xy`` to ``goal``: kept while the goal is the same,
        else planned on ``planning``'s last grid; None when there is no path or no grid."""
        goal = np.asarray(goal, dtype=float)
        kept = self._kept.get(name)
        if kept is not None and math.dist(kept[0][:2], goal[:2]) <= self.same_goal_m:
            return kept[1]
        way = planning.route(start_xy, (float(goal[0]), float(goal[1])))
        if way is not None and self.max_points is not None and len(way) > self.max_points:
            way = None
        self._kept[name] = (goal.copy(), way, way is not None and planning.narrow)
        self.planned += 1
        return way

    def narrow(self, name: str) -> bool:
        """Return True when ``name``'s kept way was planned at the narrow margin (nothing was reachable at
        the full one that cycle)."""
        kept = self._kept.get(name)
        return kept is not None and kept[2]

    def forget(self, name: str) -> None:
        """Drop a robot's way (it has no goal now)."""
        self._kept.pop(name, None)
