"""The peek: when the corridor ahead is unknown (too close for the depth sensor to see), the robot moves a
short way to where that corridor comes into the sensor's range, straight back if that way is known free,
else forward along the clearest known-free heading."""

from __future__ import annotations

import math
from dataclasses import dataclass

from shared.control.waypoint_follower import Route
from shared.geometry import Pose2D
from shared.robot.safety import CorridorProbe


@dataclass(frozen=True)
class PeekSettings:
    """Where the robot looks from; metres and radians."""

    min_move_m: float = 0.15  # it peeks again only this far from where it last peeked...
    # ...unless that peek was cut short: the robot got less than this fraction of the peek's way from where it
    # peeked (another robot stopped it), so the floor it meant to look at may never have come into view.
    done_fraction: float = 0.5
    # Headings tried, relative to the robot's, when straight back is not known free: about-turn first.
    turns_rad: tuple[float, ...] = (math.pi, 0.75 * math.pi, -0.75 * math.pi, 0.5 * math.pi, -0.5 * math.pi)


class Peek:
    """Chooses the peek move of ``back_m``, at most once per ``interval_s`` and place."""

    def __init__(
        self, probe: CorridorProbe, back_m: float, interval_s: float, settings: PeekSettings = PeekSettings()
    ) -> None:
        self.probe = probe
        self.back_m = back_m
        self.interval_s = interval_s
        self.settings = settings
        self._last: tuple[float, float, float] | None = None  # (time, x, y) of the last peek
        self._moved_m = 0.0  # the furthest the robot has been from where it last peeked (m)

    def track(self, pose: Pose2D) -> None:
        """Note how far the robot is from where it last peeked (called every tick)."""
        if self._last is not None:
            self._moved_m = max(self._moved_m, math.hypot(pose.x - self._last[1], pose.y - self._last[2]))

    def may_peek(self, now_s: float, pose: Pose2D) -> bool:
        """Return True unless the robot peeked just now, here (a peek cut short does not count as here).

        workshop-unseen, 2 robots, seed 1: a robot's peek was stopped 0.13 m on by the other robot; back
        where it had peeked it could never peek again, and held for 55 s while that robot waited on it."""
        if self._last is None:
            return True
        t, x, y = self._last
        if now_s - t < self.interval_s:
            return False
        if self._moved_m < self.settings.done_fraction * self.back_m:
            return True
        return math.hypot(pose.x - x, pose.y - y) >= self.settings.min_move_m

    def move(self, now_s: float, pose: Pose2D) -> Route | None:
        """Return the peek move from ``pose`` (and remember it), None if no way is known free."""
        p, d = pose, self.back_m
        if self.probe.is_clear(p, -1, d):
            self._remember(now_s, p)
            return Route([(p.x - d * math.cos(p.yaw), p.y - d * math.sin(p.yaw))], reverse=True)
        for turn in self.settings.turns_rad:
            heading = Pose2D(p.x, p.y, p.yaw + turn)
            if self.probe.is_clear(heading, 1, d):
                self._remember(now_s, p)
                return Route([(p.x + d * math.cos(heading.yaw), p.y + d * math.sin(heading.yaw))])
        return None

    def _remember(self, now_s: float, pose: Pose2D) -> None:
        """Remember a peek from ``pose`` at ``now_s``."""
        self._last = (now_s, pose.x, pose.y)
        self._moved_m = 0.0
