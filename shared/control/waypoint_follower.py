"""The control module's motion primitives (rotate, forward, backward) and waypoint following."""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum

from shared.geometry import Pose2D, wrap_angle

# A heading tolerance for robots that drive arcs toward a waypoint up to this far off their heading (75
# degrees) and turn in place only beyond (tour, oracle): a stop and a turn at every corner of many short
# legs cost tour a quarter of its time (thesis-single, seed 1: 35.5 of 149 s turning in place on its paths
# at the robots' default 0.35 rad). The follower's law (speed v cos(e), yaw rate min(2e, w_max)) keeps the
# arc's sideways drift below v_max / w_max * max cos(e)(1 - cos(e)) = 0.33 m * 0.25 = 0.08 m for any e
# below 90 degrees, inside the planner's 0.1 m inflation margin; 15 degrees short of 90 keeps some speed.
TURN_WHILE_DRIVING_RAD = math.radians(75.0)


@dataclass(frozen=True)
class ControlLimits:
    """Speed and acceleration bounds of the (v, ω) command."""

    max_speed_mps: float = 0.4
    max_yaw_rate_radps: float = 1.2
    max_accel_mps2: float = 0.6
    max_yaw_accel_radps2: float = 2.5


class Mode(StrEnum):
    """The primitive the follower is running."""

    IDLE = "idle"
    ROTATE = "rotate"
    FORWARD = "forward"
    BACKWARD = "backward"

    @property
    def direction(self) -> int:
        """Return +1 driving forward, -1 driving backward, 0 turning in place or idle."""
        return 1 if self is Mode.FORWARD else -1 if self is Mode.BACKWARD else 0


@dataclass(frozen=True)
class Route:
    """Waypoints (x, y) to follow in order, driving backwards when ``reverse``."""

    waypoints: list[tuple[float, float]]
    reverse: bool = False


def _clamp(v: float, lo: float, hi: float) -> float:
    """Return v limited to [lo, hi]."""
    return min(max(v, lo), hi)


def _ramp(target: float, last: float, max_step: float, bound: float) -> float:
    """Return the command nearest target reachable from last by at most max_step, within ±bound."""
    return _clamp(last + _clamp(target - last, -max_step, max_step), -bound, bound)


class WaypointFollower:
    """Follow planar waypoints with rotate-in-place, forward and backward primitives under ControlLimits."""

    SPEED_GAIN_PER_S = 1.0
    MIN_SPEED_MPS = 0.05
    YAW_GAIN_PER_S = 2.0
    MIN_YAW_RATE_RADPS = 0.15
    ROTATION_TOLERANCE_RAD = 0.03

    def __init__(
        self,
        limits: ControlLimits | None = None,
        waypoint_tolerance_m: float = 0.1,
        heading_tolerance_rad: float = 0.35,
    ) -> None:
        self.limits = limits or ControlLimits()
        self.waypoint_tolerance_m = waypoint_tolerance_m
        self.heading_tolerance_rad = heading_tolerance_rad
        self._waypoints: list[tuple[float, float]] = []
        self._reverse = False
        self._rotation_left_rad: float | None = None
        self._last_yaw: float | None = None
        self._align = False  # turn in place to face the next waypoint exactly before driving on (align)
        self._mode = Mode.IDLE
        self._v = 0.0
        self._w = 0.0

    @property
    def mode(self) -> Mode:
        """Return the primitive chosen by the last update."""
        return self._mode

    @property
    def done(self) -> bool:
        """Return True when no path and no rotation is left (the robot may still be braking)."""
        return not self._waypoints and self._rotation_left_rad is None

    @property
    def remaining_waypoints(self) -> list[tuple[float, float]]:
        """Return the waypoints not reached yet."""
        return list(self._waypoints)

    def next_waypoint(self, pose: Pose2D) -> tuple[float, float] | None:
        """Return the waypoint the robot drives toward from ``pose``: the first one not yet within the
        tolerance (the next update pops those), None when none is left."""
        for w in self._waypoints:
            if pose.distance_to(*w) > self.waypoint_tolerance_m:
                return w
        return None

    @property
    def last_command(self) -> tuple[float, float]:
        """Return the last (v, ω) output."""
        return self._v, self._w

    def set_path(self, waypoints: list[tuple[float, float]], reverse: bool = False) -> None:
        """Follow waypoints in order, driving backwards when reverse; replaces any task."""
        self._waypoints = [(float(x), float(y)) for x, y in waypoints]
        self._reverse = reverse
        self._rotation_left_rad = None
        self._align = False

    @property
    def reversing(self) -> bool:
        """Return True while the path is driven backwards."""
        return self._reverse and bool(self._waypoints)

    def aligned(self, pose: Pose2D) -> bool:
        """Return True when ``pose`` faces the next waypoint within twice the rotation tolerance (``align``
        turns to within it once; driving may drift a little off) or there is no waypoint."""
        w = self.next_waypoint(pose)
        if w is None:
            return True
        facing = pose.yaw + (math.pi if self._reverse else 0.0)
        error = wrap_angle(math.atan2(w[1] - pose.y, w[0] - pose.x) - facing)
        return abs(error) <= 2.0 * self.ROTATION_TOLERANCE_RAD

    def align(self) -> None:
        """Turn in place to face the next waypoint within the rotation tolerance, then drive the path on."""
        self._align = True

    def face_forward(self) -> None:
        """Drive the rest of the path forwards: the next update turns in place to face it."""
        self._reverse = False

    def follow(self, route: Route) -> None:
        """Follow ``route``; replaces any task."""
        self.set_path(route.waypoints, reverse=route.reverse)

    def rotate_by(self, angle_rad: float) -> None:
        """Turn in place by angle_rad (counter-clockwise positive, may exceed 2π); replaces any task."""
        self._waypoints = []
        self._rotation_left_rad = float(angle_rad)
        self._last_yaw = None
        self._align = False

    def clear(self) -> None:
        """Drop the task; later updates brake to a stop."""
        self._waypoints = []
        self._rotation_left_rad = None
        self._align = False

    def update(
        self, pose: Pose2D, dt_s: float, blocked_ahead: bool = False, blocked_behind: bool = False
    ) -> tuple[float, float]:
        """Return the (v, ω) command for this step, ramped from the last one within the limits.

        ``blocked_ahead`` forbids forward speed (the robot brakes at max_accel to a stop) while rotation and
        backward motion stay allowed; ``blocked_behind`` likewise forbids backward speed.
        """
        if self._rotation_left_rad is not None:
            v_target, w_target = self._rotation_step(pose)
        elif self._waypoints:
            v_target, w_target = self._path_step(pose)
        else:
            self._mode, v_target, w_target = Mode.IDLE, 0.0, 0.0
        if blocked_ahead:
            v_target = min(v_target, 0.0)
        if blocked_behind:
            v_target = max(v_target, 0.0)
        lim, dt_s = self.limits, max(dt_s, 0.0)
        self._v = _ramp(v_target, self._v, lim.max_accel_mps2 * dt_s, lim.max_speed_mps)
        self._w = _ramp(w_target, self._w, lim.max_yaw_accel_radps2 * dt_s, lim.max_yaw_rate_radps)
        return self._v, self._w

    def _turn_rate(self, error_rad: float) -> float:
        """Return the yaw rate that turns through error_rad and can still stop at its end."""
        lim = self.limits
        e = abs(error_rad)
        rate = min(
            lim.max_yaw_rate_radps, self.YAW_GAIN_PER_S * e, math.sqrt(2.0 * lim.max_yaw_accel_radps2 * e)
        )
        return math.copysign(max(rate, self.MIN_YAW_RATE_RADPS), error_rad)

    def _rotation_step(self, pose: Pose2D) -> tuple[float, float]:
        """Advance the in-place rotation by the yaw turned since the last update."""
        if self._last_yaw is not None:
            self._rotation_left_rad -= wrap_angle(pose.yaw - self._last_yaw)
        self._last_yaw = pose.yaw
        if abs(self._rotation_left_rad) <= self.ROTATION_TOLERANCE_RAD:
            self._rotation_left_rad = None
            self._mode = Mode.IDLE
            return 0.0, 0.0
        self._mode = Mode.ROTATE
        return 0.0, self._turn_rate(self._rotation_left_rad)

    def _path_step(self, pose: Pose2D) -> tuple[float, float]:
        """Pop reached waypoints, then rotate toward the next one or drive to it."""
        while self._waypoints and pose.distance_to(*self._waypoints[0]) <= self.waypoint_tolerance_m:
            self._waypoints.pop(0)
        if not self._waypoints:
            self._mode = Mode.IDLE
            return 0.0, 0.0
        tx, ty = self._waypoints[0]
        facing = pose.yaw + (math.pi if self._reverse else 0.0)
        error = wrap_angle(math.atan2(ty - pose.y, tx - pose.x) - facing)
        # Hysteresis: once turning in place, keep turning until the error is half the tolerance.
        tolerance = self.heading_tolerance_rad * (0.5 if self._mode == Mode.ROTATE else 1.0)
        if self._align:
            tolerance = self.ROTATION_TOLERANCE_RAD
        if abs(error) > tolerance:
            self._mode = Mode.ROTATE
            return 0.0, self._turn_rate(error)
        self._align = False
        self._mode = Mode.BACKWARD if self._reverse else Mode.FORWARD
        speed = self._approach_speed(self._stop_distance_m(pose)) * math.cos(error)
        w_max = self.limits.max_yaw_rate_radps
        w = _clamp(self.YAW_GAIN_PER_S * error, -w_max, w_max)
        return (-speed if self._reverse else speed), w

    def _approach_speed(self, distance_m: float) -> float:
        """Return the speed that can brake to a stop within distance_m, never below MIN_SPEED_MPS."""
        lim = self.limits
        v = min(
            lim.max_speed_mps,
            self.SPEED_GAIN_PER_S * distance_m,
            math.sqrt(2.0 * lim.max_accel_mps2 * distance_m),
        )
        return max(v, self.MIN_SPEED_MPS)

    def _stop_distance_m(self, pose: Pose2D) -> float:
        """Return the path length to the next waypoint where the robot must stop (sharp turn or the end)."""
        pts = self._waypoints
        d = pose.distance_to(*pts[0])
        heading_in = math.atan2(pts[0][1] - pose.y, pts[0][0] - pose.x)
        for a, b in zip(pts[:-1], pts[1:], strict=True):
            heading_out = math.atan2(b[1] - a[1], b[0] - a[0])
            if abs(wrap_angle(heading_out - heading_in)) > self.heading_tolerance_rad:
                break
            d += math.hypot(b[0] - a[0], b[1] - a[1])
            heading_in = heading_out
        return d
