"""The other robots as this robot last heard of them, kept in this robot's own frame, with the velocity
their last two reports imply and the short track they may drive before they could stop."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from shared.geometry import Pose2D


@dataclass(frozen=True)
class TrackSettings:
    """How far ahead another robot's motion is predicted; seconds, metres per second squared, metres."""

    # Its report is up to one state period old (0.2 s at 5 Hz) when it arrives, and this robot reacts a
    # control period or two later: the other robot drives on for about this long before anyone brakes.
    lead_s: float = 0.4
    brake_mps2: float = 0.6  # the fleet's acceleration limit (ControlLimits.max_accel_mps2)
    step_m: float = 0.1  # spacing of the track's points


# A faster speed implied by two reports is a jump of the pose estimate (e.g. a SLAM correction), not motion.
MAX_PLAUSIBLE_SPEED_MPS = 1.0


@dataclass
class Neighbour:
    """Another robot's last report, in this robot's frame."""

    xy: tuple[float, float]
    stamp_s: float
    yaw: float = 0.0
    goal_xy: tuple[float, float] | None = None
    waiting_on: str = ""
    waiting_since_s: float | None = None  # when it began to wait on this robot
    velocity_xy: tuple[float, float] = (0.0, 0.0)  # m/s, from its last two reports

    def track_xy(self, settings: TrackSettings = TrackSettings()) -> np.ndarray:
        """Return (K, 2) points from where it was reported along its velocity, as far as it may drive
        before it could stop: the report's age and the reaction time, then its braking distance."""
        vx, vy = self.velocity_xy
        speed = math.hypot(vx, vy)
        here = np.asarray(self.xy, dtype=float)[None]
        if speed < 1e-3:
            return here
        reach_m = speed * settings.lead_s + speed**2 / (2.0 * settings.brake_mps2)
        steps = np.linspace(0.0, reach_m, max(2, int(math.ceil(reach_m / settings.step_m)) + 1))
        return here + steps[:, None] * np.array([vx / speed, vy / speed])[None]


class NeighbourTable:
    """Last reports of the other robots by name; those older than ``timeout_s`` count as gone."""

    def __init__(self, me: str, initial_pose_fleet: Pose2D, timeout_s: float) -> None:
        self.me = me
        self.initial_pose_fleet = initial_pose_fleet
        self.timeout_s = timeout_s
        self._by_name: dict[str, Neighbour] = {}

    def report(
        self,
        name: str,
        initial_pose_fleet: Pose2D,
        pose_own: Pose2D,
        stamp_s: float,
        goal_own: tuple | None = None,
        waiting_on: str = "",
    ) -> None:
        """Take a robot's report (pose and goal in its own frame) and keep it in this robot's frame."""
        if name == self.me:
            return
        T = self.from_peer(initial_pose_fleet)
        p = T.compose(pose_own)
        goal = None if goal_own is None else T.transform_point(goal_own[0], goal_own[1])
        old = self._by_name.get(name)
        since = None
        if waiting_on == self.me:
            since = stamp_s if old is None or old.waiting_since_s is None else old.waiting_since_s
        velocity = self._velocity(old, (p.x, p.y), stamp_s)
        self._by_name[name] = Neighbour((p.x, p.y), stamp_s, p.yaw, goal, waiting_on, since, velocity)

    def from_peer(self, initial_pose_fleet: Pose2D) -> Pose2D:
        """Return the transform from the own frame of a robot that started at ``initial_pose_fleet`` to this
        robot's own frame."""
        return self.initial_pose_fleet.inverse().compose(initial_pose_fleet)

    def _velocity(
        self, old: Neighbour | None, xy: tuple[float, float], stamp_s: float
    ) -> tuple[float, float]:
        """Return the velocity from the previous report to this one (kept when no time passed; zero after a
        gap longer than the timeout, or for a jump faster than any robot drives)."""
        if old is None or stamp_s - old.stamp_s > self.timeout_s:
            return (0.0, 0.0)
        dt = stamp_s - old.stamp_s
        if dt <= 1e-6:
            return old.velocity_xy
        v = ((xy[0] - old.xy[0]) / dt, (xy[1] - old.xy[1]) / dt)
        return v if math.hypot(*v) <= MAX_PLAUSIBLE_SPEED_MPS else (0.0, 0.0)

    def forget(self, name: str) -> None:
        """Drop a robot that left the fleet."""
        self._by_name.pop(name, None)

    def get(self, name: str) -> Neighbour | None:
        """Return robot ``name``'s last report, live or not."""
        return self._by_name.get(name)

    def is_gone(self, n: Neighbour | None, now_s: float) -> bool:
        """Return True when there is no report or it is older than the timeout."""
        return n is None or now_s - n.stamp_s > self.timeout_s

    def live(self, now_s: float) -> list[tuple[str, Neighbour]]:
        """Return (name, report) of the robots heard within the timeout, by name."""
        limit = self.timeout_s
        return [(k, n) for k, n in sorted(self._by_name.items()) if now_s - n.stamp_s <= limit]

    def xy(self, now_s: float) -> list[tuple[float, float]]:
        """Return the positions of the live robots, by name."""
        return [n.xy for _, n in self.live(now_s)]
