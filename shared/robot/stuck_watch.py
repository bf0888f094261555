"""The stuck watch: while the look-ahead keeps the robot stopped, replan now and then, and give the goal up
at last; another robot in the way is waited on longer, since it will move or yield."""

from __future__ import annotations

import enum


class StuckAction(enum.Enum):
    """What to do about being held up."""

    NONE = "none"
    REPLAN = "replan"
    ABANDON = "abandon"


class StuckWatch:
    """Times how long the robot has been held up; durations in seconds."""

    def __init__(self, replan_s: float, abandon_s: float, robot_wait_abandon_s: float) -> None:
        self.replan_s = replan_s
        self.abandon_s = abandon_s
        self.robot_wait_abandon_s = robot_wait_abandon_s
        self._since_s: float | None = None  # when the robot was first held up

    def update(
        self, now_s: float, held: bool, by_robot: bool, has_goal: bool, last_plan_s: float
    ) -> StuckAction:
        """Take this step's look-ahead result (``held``; ``by_robot``: another robot holds it up) and return
        the action: abandon the goal, replan (at most once per ``replan_s`` of planning), or none."""
        if not held:
            self._since_s = None
            return StuckAction.NONE
        if self._since_s is None:
            self._since_s = now_s
        waited = now_s - self._since_s
        abandon_s = self.robot_wait_abandon_s if by_robot else self.abandon_s
        if waited >= abandon_s and has_goal:
            self._since_s = None
            return StuckAction.ABANDON
        if waited >= self.replan_s and now_s - last_plan_s >= self.replan_s:
            return StuckAction.REPLAN
        return StuckAction.NONE
