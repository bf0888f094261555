"""The look-ahead guard: before the robot drives on, the corridor it is about to sweep must hold no other
robot and no obstacle, and be known free (the depth sensor cannot see it up close: see safety.py)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from shared.control.waypoint_follower import ControlLimits
from shared.geometry import Pose2D
from shared.robot.neighbours import Neighbour
from shared.robot.safety import Corridor, CorridorProbe, robot_in_corridor


@dataclass(frozen=True)
class LookAheadSettings:
    """How far the look-ahead reaches; metres."""

    stop_extra_m: float = 0.1  # beyond the braking distance at full speed
    waypoint_slack_m: float = 0.05  # beyond the next waypoint, when that is nearer than the braking distance
    robot_clearance_extra_m: float = 0.1  # another robot closer to the corridor's axis than 2 radii + this


@dataclass(frozen=True)
class Verdict:
    """What the corridor ahead holds; ``robot`` names the robot in the way, if one is."""

    state: Corridor
    robot: str | None = None


class LookAhead:
    """Checks the corridor a body of ``radius_m`` sweeps along its heading and toward its next waypoint."""

    def __init__(
        self,
        probe: CorridorProbe,
        radius_m: float,
        limits: ControlLimits,
        settings: LookAheadSettings = LookAheadSettings(),
    ) -> None:
        self.probe = probe
        self.radius_m = radius_m
        self.limits = limits
        self.settings = settings

    def length_m(self, pose: Pose2D, waypoint: tuple[float, float] | None) -> float:
        """Return how far from the body's centre the corridor reaches: the braking distance, or less when
        the next waypoint is nearer."""
        lim, s = self.limits, self.settings
        stop_m = lim.max_speed_mps**2 / (2.0 * lim.max_accel_mps2)
        to_wp = pose.distance_to(*waypoint) if waypoint is not None else 0.0
        return self.radius_m + min(stop_m + s.stop_extra_m, to_wp + s.waypoint_slack_m)

    def check(
        self,
        pose: Pose2D,
        direction: int,
        waypoint: tuple[float, float] | None,
        others: list[tuple[str, Neighbour]],
    ) -> Verdict:
        """Return what lies ahead (``direction`` +1) or behind (-1) of the body on its way to ``waypoint``:
        the nearest robot in the way first, else the corridor's state on the maps."""
        r = self.radius_m
        length = self.length_m(pose, waypoint)
        clearance = 2.0 * r + self.settings.robot_clearance_extra_m
        k = robot_in_corridor(pose, direction, [n.xy for _, n in others], length + r, clearance)
        if k is not None:
            return Verdict(Corridor.BLOCKED, others[k][0])
        return Verdict(self.probe.state(self.swept_corridor(pose, direction, length, waypoint)))

    def swept_corridor(
        self, pose: Pose2D, direction: int, length_m: float, waypoint: tuple[float, float] | None
    ) -> np.ndarray:
        """Return sample points of the corridor along the heading and, while the robot still turns toward
        it, along the bearing to the next waypoint (the arc it drives lies between the two)."""
        pts = self.probe.points(pose, direction, length_m)
        if waypoint is None:
            return pts
        back = 0.0 if direction == 1 else math.pi
        bearing = math.atan2(waypoint[1] - pose.y, waypoint[0] - pose.x) + back
        towards = Pose2D(pose.x, pose.y, bearing)
        return np.concatenate([pts, self.probe.points(towards, 1, length_m)])
