"""The look-ahead guard: before the robot drives on, the corridor it is about to sweep must hold no other
robot and no obstacle, and be known free (the depth sensor cannot see it up close: see safety.py)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from shared.control.waypoint_follower import ControlLimits
from shared.geometry import Pose2D
from shared.robot.neighbours import Neighbour, TrackSettings
from shared.robot.safety import Corridor, CorridorProbe, robot_in_corridor, robot_too_close


@dataclass(frozen=True)
class LookAheadSettings:
    """How far the look-ahead reaches; metres."""

    stop_extra_m: float = 0.1  # beyond the braking distance at full speed
    waypoint_slack_m: float = 0.05  # beyond the next waypoint, when that is nearer than the braking distance
    robot_clearance_extra_m: float = 0.1  # another robot closer to the corridor's axis than 2 radii + this
    # Another robot's centre within 2 radii + this, toward the motion (bearing within ~75 degrees of it),
    # stops the robot whatever the corridor: a curving path may swing into a robot beside the straight one.
    robot_bubble_extra_m: float = 0.15
    robot_bubble_cos: float = 0.25
    track: TrackSettings = TrackSettings()  # how far another robot's motion is predicted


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
        r, st = self.radius_m, self.settings
        length = self.length_m(pose, waypoint)
        clearance = 2.0 * r + st.robot_clearance_extra_m
        tracks = [n.track_xy(st.track) for _, n in others]  # where each may drive before it could stop
        k = robot_in_corridor(pose, direction, tracks, length + r, clearance)
        if k is None and waypoint is not None:  # the arc toward the next waypoint, as for the map below
            towards = Pose2D(pose.x, pose.y, self._bearing(pose, waypoint))
            k = robot_in_corridor(towards, 1, tracks, length + r, clearance)
        if k is None:
            k = robot_too_close(pose, direction, [n.xy for _, n in others], 2.0 * r + st.robot_bubble_extra_m,
                                st.robot_bubble_cos)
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
        towards = Pose2D(pose.x, pose.y, self._bearing(pose, waypoint))
        return np.concatenate([pts, self.probe.points(towards, 1, length_m)])

    @staticmethod
    def _bearing(pose: Pose2D, waypoint: tuple[float, float]) -> float:
        """Return the heading of the straight line from the body to ``waypoint``: the way it travels there,
        forward or backing up."""
        return math.atan2(waypoint[1] - pose.y, waypoint[0] - pose.x)
