"""The stuck watch: while the look-ahead keeps the robot stopped, replan now and then, and give the goal up
at last; another robot in the way is waited on longer, since it will move or yield. The progress watch: a
robot that has not got anywhere for a minute while goals are left backs out the way it came and picks another
goal."""

from __future__ import annotations

import enum
import math
from collections import deque
from dataclasses import dataclass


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
        self._last_s: float | None = None  # the previous update's time
        self.held_s = 0.0  # time held up in all (for the measures of why a fleet slows down)
        self.held_by_robot_s = 0.0  # of which another robot was in the way

    def update(
        self,
        now_s: float,
        held: bool,
        by_robot: bool,
        has_goal: bool,
        last_plan_s: float,
        turning: bool = False,
    ) -> StuckAction:
        """Take this step's look-ahead result (``held``; ``by_robot``: another robot holds it up) and return
        the action: abandon the goal, replan (at most once per ``replan_s`` of planning), or none.
        ``turning``: the robot turns in place on its way, where the look-ahead has no corridor to check; that
        tells nothing about the block, so the timer neither starts nor restarts."""
        dt_s = 0.0 if self._last_s is None else max(0.0, now_s - self._last_s)
        self._last_s = now_s
        if turning:
            return StuckAction.NONE
        if held:
            self.held_s += dt_s
            self.held_by_robot_s += dt_s if by_robot else 0.0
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

    def held_for_s(self, now_s: float) -> float:
        """Return how long the robot has been held up without a break, 0 when it is not."""
        return 0.0 if self._since_s is None else now_s - self._since_s


@dataclass(frozen=True)
class ProgressSettings:
    """What counts as no progress and how the robot recovers; seconds and metres."""

    window_s: float = 60.0  # longer than any wait that resolves itself (a robot wait gives up at 30 s)
    min_move_m: float = 0.5  # staying within this of where the window began is no progress
    trail_step_m: float = 0.1  # the way the robot came, kept as points this far apart
    trail_points: int = 40  # of which the last 4 m are kept
    back_out_m: float = 1.0  # the recovery drives back this far along the way it came


class ProgressWatch:
    """Notices a robot that makes no progress while goals are left (wedged in a gap, or looping between a
    stall's back-off and the same goal), and plans its way out: back along the way it came."""

    def __init__(self, settings: ProgressSettings = ProgressSettings()) -> None:
        self.settings = settings
        self._anchor: tuple[float, float, float] | None = None  # (time, x, y) where the window began
        self._paused_since_s: float | None = None  # when the robot last stopped working, standing still
        self.trail: deque[tuple[float, float]] = deque(maxlen=settings.trail_points)

    def update(self, now_s: float, x: float, y: float, working: bool) -> bool:
        """Take this step's position; ``working``: the robot has goals left (not done, not told to wait).
        Return True once it has stayed within ``min_move_m`` for ``window_s`` of working time. Time not
        working is left out of the window, but does not restart it: a robot wedged in a gap that the server
        sent no goal for a few seconds now and then stayed there for 110 s (office, 3 robots, seed 3)."""
        s = self.settings
        if not self.trail or math.hypot(x - self.trail[-1][0], y - self.trail[-1][1]) >= s.trail_step_m:
            self.trail.append((x, y))
        a = self._anchor
        if a is None or math.hypot(x - a[1], y - a[2]) > s.min_move_m:
            self._anchor, self._paused_since_s = (now_s, x, y), None
            return False
        if not working:
            self._paused_since_s = now_s if self._paused_since_s is None else self._paused_since_s
            return False
        if self._paused_since_s is not None:  # the pause is not counted
            a = self._anchor = (a[0] + now_s - self._paused_since_s, a[1], a[2])
            self._paused_since_s = None
        if now_s - a[0] >= s.window_s:
            self._anchor = (now_s, x, y)
            return True
        return False

    def way_back(self, x: float, y: float) -> list[tuple[float, float]]:
        """Return waypoints back along the trail, until ``back_out_m`` from (x, y) (empty with no trail)."""
        out = []
        for px, py in reversed(self.trail):
            if math.hypot(px - x, py - y) < self.settings.trail_step_m and not out:
                continue  # the points under the robot
            out.append((px, py))
            if math.hypot(px - x, py - y) >= self.settings.back_out_m:
                break
        return out
