"""The stall watch: a robot that pushes without moving has met an obstacle it never saw (too low, too thin,
or too close for the sensor); it backs off, away from what it pushes."""

from __future__ import annotations

import math
from dataclasses import dataclass

from shared.control.waypoint_follower import Route
from shared.geometry import Pose2D


@dataclass(frozen=True)
class StallSettings:
    """What counts as a stall and how far to back off; metres and metres per second."""

    min_speed_mps: float = 0.1  # slower commands are not pushing
    max_move_m: float = 0.03  # moving less than this since pushing began is not moving
    back_off_m: float = 0.2


class StallWatch:
    """Detects ``stall_s`` of pushing without moving."""

    def __init__(self, stall_s: float, settings: StallSettings = StallSettings()) -> None:
        self.stall_s = stall_s
        self.settings = settings
        self._ref: tuple[float, float, float] | None = None  # (time, x, y) when pushing began here

    def update(self, now_s: float, pose: Pose2D, v_mps: float) -> bool:
        """Take this step's pose and speed command; return True once the robot has stalled."""
        s, p = self.settings, pose
        if abs(v_mps) < s.min_speed_mps:
            self._ref = None
            return False
        if self._ref is None or math.hypot(p.x - self._ref[1], p.y - self._ref[2]) > s.max_move_m:
            self._ref = (now_s, p.x, p.y)
            return False
        if now_s - self._ref[0] >= self.stall_s:
            self._ref = None
            return True
        return False

    def back_off(self, pose: Pose2D, v_mps: float) -> Route:
        """Return the move of ``back_off_m`` against the direction of the speed command ``v_mps``."""
        p = pose
        sign = -1.0 if v_mps > 0 else 1.0
        d = self.settings.back_off_m
        target = (p.x + sign * d * math.cos(p.yaw), p.y + sign * d * math.sin(p.yaw))
        return Route([target], reverse=v_mps > 0)
