"""The wire messages: one frozen dataclass per kind, each field declared with its spec from ``spec``.

``ALL_MESSAGES`` lists every kind. Field order is the wire order, so reordering fields changes the
encoding; add new fields last, declared optional (``_f(spec, optional=True)``): absent on the wire reads
as None, so payloads without the field stay valid.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from shared.bus.keys import is_valid_name
from shared.exploration.goal_set import ReportReason
from shared.geometry import Aabb
from shared.messages.spec import (
    _NAME,
    _NUM,
    _OPT_VEC3,
    _POSE,
    _STAMP,
    _VEC3,
    MAX_CLOUD_POINTS,
    MAX_DEPTH_PIXELS,
    MAX_DEPTH_SIDE_PX,
    MAX_METRICS_CHARS,
    MAX_ROUTE_POINTS,
    MODES,
    Message,
    MessageError,
    RobotTruth,
    Vec3,
    _Array,
    _Bool,
    _f,
    _Int,
    _NameList,
    _NameMap,
    _Str,
    _Truth,
)


@dataclass(frozen=True, eq=False)
class DepthMsg(Message):
    """A depth image: ranges in metres (>= 0, finite), float32, shape (height_px, width_px)."""

    KIND: ClassVar[str] = "depth"
    robot: str = _f(_NAME)
    stamp_s: float = _f(_STAMP)
    width_px: int = _f(_Int(min_value=1))
    height_px: int = _f(_Int(min_value=1))
    ranges_m: np.ndarray = _f(_Array(2, nonneg=True, max_side=MAX_DEPTH_SIDE_PX))

    def _validate(self) -> None:
        """Image size within limits and matching the array."""
        if self.width_px > MAX_DEPTH_SIDE_PX or self.height_px > MAX_DEPTH_SIDE_PX:
            raise MessageError("depth: image side too large")
        if self.width_px * self.height_px > MAX_DEPTH_PIXELS:
            raise MessageError("depth: too many pixels")
        if self.ranges_m.shape != (self.height_px, self.width_px):
            raise MessageError("depth.ranges_m: shape does not match width_px/height_px")


@dataclass(frozen=True, eq=False)
class OdomMsg(Message):
    """Wheel odometry: pose in the robot's odometry frame and measured velocities."""

    KIND: ClassVar[str] = "odom"
    robot: str = _f(_NAME)
    stamp_s: float = _f(_STAMP)
    x: float = _f(_NUM)
    y: float = _f(_NUM)
    yaw: float = _f(_NUM)
    v_mps: float = _f(_NUM)
    w_radps: float = _f(_NUM)


@dataclass(frozen=True, eq=False)
class SlamMsg(Message):
    """A SLAM pose estimate in the robot's own map frame."""

    KIND: ClassVar[str] = "slam"
    robot: str = _f(_NAME)
    stamp_s: float = _f(_STAMP)
    x: float = _f(_NUM)
    y: float = _f(_NUM)
    yaw: float = _f(_NUM)


@dataclass(frozen=True, eq=False)
class CmdVelMsg(Message):
    """A velocity command from a robot to the simulator."""

    KIND: ClassVar[str] = "cmd_vel"
    robot: str = _f(_NAME)
    stamp_s: float = _f(_STAMP)
    v_mps: float = _f(_NUM)
    w_radps: float = _f(_NUM)


@dataclass(frozen=True, eq=False)
class ClockMsg(Message):
    """The simulation clock."""

    KIND: ClassVar[str] = "clock"
    sim_s: float = _f(_STAMP)


@dataclass(frozen=True, eq=False)
class CloudMsg(Message):
    """Hits and free-ray ends (float32, (N,3)/(M,3)) from ``origin``, in the robot's own map frame."""

    KIND: ClassVar[str] = "cloud"
    robot: str = _f(_NAME)
    seq: int = _f(_Int())
    stamp_s: float = _f(_STAMP)
    origin: Vec3 = _f(_VEC3)
    hits: np.ndarray = _f(_Array(2, cols=3, max_side=MAX_CLOUD_POINTS))
    ends: np.ndarray = _f(_Array(2, cols=3, max_side=MAX_CLOUD_POINTS))
    pose: Vec3 = _f(_POSE)
    # True: re-published after a server outage (the robot's resync); a server behind never sheds it.
    # None (absent) means live, so a live cloud keeps its bytes.
    resent: bool | None = _f(_Bool(), optional=True)

    def _validate(self) -> None:
        """At most MAX_CLOUD_POINTS points in all."""
        if len(self.hits) + len(self.ends) > MAX_CLOUD_POINTS:
            raise MessageError("cloud: too many points")


@dataclass(frozen=True, eq=False)
class StateMsg(Message):
    """A robot's state: start pose in the fleet frame, pose in its own frame, mode and current goal."""

    KIND: ClassVar[str] = "state"
    robot: str = _f(_NAME)
    stamp_s: float = _f(_STAMP)
    initial_pose: Vec3 = _f(_POSE)
    pose: Vec3 = _f(_POSE)
    v_mps: float = _f(_NUM)
    mode: str = _f(_Str(MODES))
    goal: Vec3 | None = _f(_OPT_VEC3)
    last_cloud_seq: int = _f(_Int(min_value=-1))
    waiting_on: str = _f(_Str(max_chars=32), default="")  # the robot that blocks this one's way, if any
    # False: ``initial_pose`` is not known (initial poses unknown, issue 15); the server registers its map.
    # None (absent) means known, so a message of a known robot keeps its bytes.
    frame_known: bool | None = _f(_Bool(), optional=True)

    def _validate(self) -> None:
        """``waiting_on`` is empty or a robot name."""
        if self.waiting_on and not is_valid_name(self.waiting_on):
            raise MessageError("state.waiting_on: invalid robot name", repr(self.waiting_on)[:40])


@dataclass(frozen=True, eq=False)
class UnreachableMsg(Message):
    """A robot reports that the server should offer a goal (in its own frame) no more: it cannot be reached,
    or was given up, or was reached and looked from (``reason``, a ReportReason value other than
    unreachable; left off the wire for unreachable, so that such a report keeps the bytes it had before the
    field existed, and an old server still takes it)."""

    KIND: ClassVar[str] = "unreachable"
    robot: str = _f(_NAME)
    stamp_s: float = _f(_STAMP)
    goal: Vec3 = _f(_VEC3)
    reason: str | None = _f(_Str(tuple(r.value for r in ReportReason)), optional=True)

    @property
    def report_reason(self) -> ReportReason:
        """Return why the goal is reported (absent: unreachable)."""
        return ReportReason(self.reason or ReportReason.UNREACHABLE.value)


@dataclass(frozen=True, eq=False)
class GoalsMsg(Message):
    """All robots' goals, each in the robot's own frame (None: no goal); ``manual`` ⊆ goals' names."""

    KIND: ClassVar[str] = "goals"
    seq: int = _f(_Int())
    stamp_s: float = _f(_STAMP)
    goals: dict[str, Vec3 | None] = _f(_NameMap(_OPT_VEC3))
    manual: tuple[str, ...] = _f(_NameList(), default=())
    done: bool = _f(_Bool(), default=False)
    # Optional: the yaw (rad, the robot's own frame) to face at the goal, for robots whose goal has one.
    goal_yaw_rad: dict[str, float] | None = _f(_NameMap(_NUM), optional=True)
    # Optional: a way toward the goal over floor the merged map knows, (N, 2) points (m, the robot's own
    # frame) from where the robot stood, N <= MAX_ROUTE_POINTS: what the fleet has seen, which its own map
    # lacks. The robot's look-ahead takes that floor as seen (shared/robot/safety.py's SeenWay).
    goal_route: dict[str, np.ndarray] | None = _f(
        _NameMap(_Array(2, cols=2, max_side=MAX_ROUTE_POINTS)), optional=True
    )
    # Optional: the robots whose way was planned at the planner's narrow margin (nothing was reachable at the
    # full one); a robot takes such a way where only that margin leaves it clear.
    goal_route_narrow: tuple[str, ...] | None = _f(_NameList(), optional=True)

    def _validate(self) -> None:
        """Manual robots must be among the goals; a goal yaw or route belongs to a robot with a goal."""
        if not set(self.manual) <= set(self.goals):
            raise MessageError("goals.manual: robot without a goal entry")
        if self.goal_yaw_rad is not None and any(self.goals.get(n) is None for n in self.goal_yaw_rad):
            raise MessageError("goals.goal_yaw_rad: robot without a goal")
        if self.goal_route is not None:
            if any(self.goals.get(n) is None for n in self.goal_route):
                raise MessageError("goals.goal_route: robot without a goal")
            if any(len(r) < 2 for r in self.goal_route.values()):
                raise MessageError("goals.goal_route: fewer than 2 points")
        if not set(self.goal_route_narrow or ()) <= set(self.goal_route or {}):
            raise MessageError("goals.goal_route_narrow: robot without a goal route")


@dataclass(frozen=True, eq=False)
class BoundaryMsg(Message):
    """The exploration boundary box in the root frame; ``max`` exceeds ``min`` on every axis."""

    KIND: ClassVar[str] = "boundary"
    min: Vec3 = _f(_VEC3)
    max: Vec3 = _f(_VEC3)
    # Pose (x, y, yaw) of the box's frame in the fleet frame: the server's re-publication to robots
    # (``server/boundary``) sets the root robot's initial pose here; the dashboard leaves it at 0.
    frame_pose: Vec3 = _f(_POSE, default=(0.0, 0.0, 0.0))

    def _validate(self) -> None:
        """max > min on every axis."""
        if any(hi <= lo for lo, hi in zip(self.min, self.max, strict=True)):
            raise MessageError("boundary: max must exceed min")

    def to_aabb(self) -> Aabb:
        """Return the boundary as a geometry.Aabb."""
        return Aabb(self.min, self.max)


@dataclass(frozen=True, eq=False)
class ManualGoalMsg(Message):
    """A manual goal for one robot from the dashboard (root frame); None clears it."""

    KIND: ClassVar[str] = "manual_goal"
    robot: str = _f(_NAME)
    goal: Vec3 | None = _f(_OPT_VEC3)


@dataclass(frozen=True, eq=False)
class TruthMsg(Message):
    """The simulator's true state of every robot, for the evaluator."""

    KIND: ClassVar[str] = "truth"
    stamp_s: float = _f(_STAMP)
    robots: dict[str, RobotTruth] = _f(_NameMap(_Truth()))
    starts: dict[str, Vec3] | None = _f(_NameMap(_POSE), optional=True)  # true start poses (the scoring's)


@dataclass(frozen=True, eq=False)
class JoinRequest(Message):
    """A robot asks the simulator to join the fleet."""

    KIND: ClassVar[str] = "join_request"
    robot: str = _f(_NAME)
    pose: Vec3 | None = _f(_POSE, optional=True)  # spawn here (fleet frame) instead of the next free start


@dataclass(frozen=True, eq=False)
class JoinReply(Message):
    """The simulator's answer to a JoinRequest: start slot and initial pose in the fleet frame."""

    KIND: ClassVar[str] = "join_reply"
    robot: str = _f(_NAME)
    ok: bool = _f(_Bool())
    start_index: int = _f(_Int(min_value=-1))
    initial_pose: Vec3 = _f(_POSE)
    area_min: Vec3 = _f(_VEC3, default=(0.0, 0.0, 0.0))  # the operator's exploration area, fleet frame
    area_max: Vec3 = _f(_VEC3, default=(1.0, 1.0, 1.0))
    reason: str = _f(_Str(), default="")
    # False: initial_pose is not the robot's pose (initial poses unknown): its own frame is all it knows.
    # None (absent) means known.
    pose_known: bool | None = _f(_Bool(), optional=True)


@dataclass(frozen=True, eq=False)
class MetricsMsg(Message):
    """The evaluator's live measures, as a JSON object text (for dashboards and logs)."""

    KIND: ClassVar[str] = "metrics"
    sim_s: float = _f(_STAMP)
    body_json: str = _f(_Str(max_chars=MAX_METRICS_CHARS))


MERGE_STATES = ("known", "unmerged", "merged", "withdrawn")


@dataclass(frozen=True, eq=False)
class FramesMsg(Message):
    """The server's placement of every robot's frame (initial poses unknown, issue 15): its merge state, the
    estimated start pose in the fleet frame (None while unplaced), when it was accepted (-1: not) and how
    many transforms of it were withdrawn."""

    KIND: ClassVar[str] = "frames"
    stamp_s: float = _f(_STAMP)
    states: dict[str, str] = _f(_NameMap(_Str(MERGE_STATES)))
    starts: dict[str, Vec3 | None] = _f(_NameMap(_OPT_VEC3))
    accepted_s: dict[str, float] = _f(_NameMap(_NUM))
    withdrawn: dict[str, int] = _f(_NameMap(_Int(min_value=0)))


ALL_MESSAGES: tuple[type[Message], ...] = (
    DepthMsg,
    OdomMsg,
    SlamMsg,
    CmdVelMsg,
    ClockMsg,
    CloudMsg,
    StateMsg,
    UnreachableMsg,
    GoalsMsg,
    BoundaryMsg,
    ManualGoalMsg,
    TruthMsg,
    JoinRequest,
    JoinReply,
    MetricsMsg,
    FramesMsg,
)
