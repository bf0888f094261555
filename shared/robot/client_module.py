"""The client module (thesis §4.3.5): this robot's side of the server link.

It picks this robot's goal out of the server's one-message-for-all goals, decides whether the server is
alive (a goals message within ``server_timeout_s``), and is the goal multiplexer's input: a manual goal
beats a server goal, which beats the exploration module's own goal (§4.3.3). While the server is silent,
the robot explores alone with stage 1, and takes the server's goals again when they return.
"""

from __future__ import annotations

from collections.abc import Collection
from enum import StrEnum

import numpy as np

from shared.exploration.goal_set import GoalSet
from shared.geometry import Pose2D


class GoalSource(StrEnum):
    """Where a goal comes from, in the multiplexer's order of precedence; the values are the wire strings."""

    MANUAL = "manual"
    SERVER = "server"
    LOCAL = "local"


class ClientModule:
    """Server goals, liveness and the goal multiplexer for one robot."""

    def __init__(self, name: str, initial_pose_fleet: Pose2D, server_timeout_s: float) -> None:
        self.name = name
        self.initial_pose_fleet = initial_pose_fleet
        self.server_timeout_s = server_timeout_s
        self.server_goal: np.ndarray | None = None
        self.server_goal_yaw_rad: float | None = None  # the yaw to face at the server goal (own frame)
        self.server_goal_route: np.ndarray | None = None  # the server's way to it, (N, 2) m (own frame)
        self.server_goal_route_narrow = False  # that way was planned at the planner's narrow margin
        self.goal_is_manual = False
        self.server_done = False
        self.last_goals_s: float | None = None
        self.goals_received = 0
        self._rejected = GoalSet(0.05)

    def on_goals(
        self, now_s: float, goals: dict, manual: list[str], done: bool, yaws: dict | None = None,
        routes: dict | None = None, narrow_routes: Collection[str] = (),
    ) -> np.ndarray | None:
        """Take a goals message (``yaws``, ``routes``: the optional goal yaws and ways by robot;
        ``narrow_routes``: the robots whose way was planned at the narrow margin); return this robot's goal
        (own frame) or None."""
        self.last_goals_s = now_s
        self.goals_received += 1
        self.server_done = bool(done)
        g = goals.get(self.name)
        self.goal_is_manual = self.name in manual
        if g is None or (not self.goal_is_manual and self._rejected.contains(np.asarray(g, dtype=float))):
            self.server_goal = None
        else:
            self.server_goal = np.asarray(g, dtype=float)
        self.server_goal_yaw_rad = None if self.server_goal is None else (yaws or {}).get(self.name)
        route = None if self.server_goal is None else (routes or {}).get(self.name)
        self.server_goal_route = None if route is None else np.asarray(route, dtype=float).reshape(-1, 2)
        self.server_goal_route_narrow = route is not None and self.name in narrow_routes
        return self.server_goal

    def server_alive(self, now_s: float) -> bool:
        """Return True while goals messages keep arriving within the timeout."""
        return self.last_goals_s is not None and now_s - self.last_goals_s <= self.server_timeout_s

    def multiplex(self, now_s: float) -> tuple[GoalSource, np.ndarray | None]:
        """Return (source, goal): a manual or server goal while the server has one, else (LOCAL, None)."""
        if self.server_goal is not None and self.server_alive(now_s):
            return (GoalSource.MANUAL if self.goal_is_manual else GoalSource.SERVER), self.server_goal
        return GoalSource.LOCAL, None

    def reject(self, goal: np.ndarray) -> None:
        """Stop taking ``goal`` from the server while it keeps sending it (it has been reported)."""
        self._rejected.add(np.asarray(goal, dtype=float))
        if self.server_goal is not None and self._rejected.contains(self.server_goal):
            self.server_goal = None
