"""The sim service shell: publishes every robot's sensor frames, odometry, SLAM pose and the clock, takes
``cmd_vel``, and spawns a body when a robot asks to join (at the next free start of the world, or at the
pose it asks for: a robot joining anywhere at runtime).

With ``initial_poses = unknown`` only the root robot learns its start pose; every other robot is told
nothing but its own frame (initial pose zero, ``pose_known`` False, an exploration area centred on itself
that covers the operator's area wherever it stands), and the true starts go to the evaluator on sim/truth.
"""

from __future__ import annotations

import math

from services.common import ServiceShell
from services.sim.settings import SimServiceSettings
from shared.bus.base import Bus
from shared.bus.keys import Keys
from shared.geometry import Pose2D
from shared.messages import (
    ClockMsg,
    CmdVelMsg,
    DepthMsg,
    JoinReply,
    JoinRequest,
    MessageError,
    OdomMsg,
    SlamMsg,
    TruthMsg,
)
from shared.world import World
from sim.backend import SimBackend

POSED_SLOT = -1  # the start index of a robot that joined at a pose of its own


class SimService:
    """Steps the simulator and publishes on the bus at the configured rates (all in sim time)."""

    def __init__(self, settings: SimServiceSettings, bus: Bus, backend: SimBackend, world: World) -> None:
        self.settings = settings
        self.backend = backend
        self.world = world
        self.keys = Keys(settings.fleet)
        self.shell = ServiceShell(bus, "sim")
        self.shell.listen(self.keys.robot_cmd_vel("*"), CmdVelMsg, "cmd")
        self.shell.serve(self.keys.sim_join, self._on_join)
        self.shell.alive(self.keys.alive_sim)
        self.slots: dict[str, int] = {}  # robot name -> start index (POSED_SLOT: joined at its own pose)
        self.starts: dict[str, Pose2D] = {}  # robot name -> true start pose (world frame)
        self.joins_refused = 0  # joins refused for a bad pose (NaN/Inf, outside the world, in collision)
        self.unknown_poses = settings.initial_poses == "unknown"
        self.last_cmd_s: dict[str, float] = {}
        self._step_count = 0
        self._periods = {
            "depth": self._steps(settings.depth_hz),
            "odom": self._steps(settings.odom_hz),
            "slam": self._steps(settings.slam_hz),
            "truth": self._steps(settings.truth_hz),
            "clock": self._steps(settings.clock_hz),
        }

    @property
    def time_s(self) -> float:
        """Return the simulated time."""
        return self.backend.time_s

    def _steps(self, hz: float) -> int:
        return max(1, round(1.0 / (hz * self.backend.dt_s)))

    def join(self, name: str, pose: tuple[float, float, float] | None = None) -> JoinReply:
        """Spawn robot ``name`` at the next free start, or at ``pose`` (world frame, yaw in radians) when
        given (idempotent for a robot already present); a bad pose is refused with the reason, counted."""
        if name in self.slots:
            return self._reply(name, self.slots[name])
        if len(self.slots) >= self.settings.max_robots:
            return JoinReply(name, False, -1, (0.0, 0.0, 0.0), reason="no free start")
        if pose is not None:
            return self._join_at(name, pose)
        used = set(self.slots.values())
        free = [i for i in range(len(self.world.starts)) if i not in used]
        if not free:
            return JoinReply(name, False, -1, (0.0, 0.0, 0.0), reason="no free start")
        index = free[0]
        return self._spawn(name, index, self.world.start_pose(index))

    def _join_at(self, name: str, pose: tuple[float, float, float]) -> JoinReply:
        """Spawn at a requested pose once it is checked: finite, inside the world, free of collision."""
        why = pose_problem(self.world, pose)
        if why:
            self.joins_refused += 1
            self.shell.rejects.record(self.keys.sim_join, "join: bad pose", f"{name}: {why}")
            return JoinReply(name, False, -1, (0.0, 0.0, 0.0), reason=why)
        reply = self._spawn(name, POSED_SLOT, Pose2D(*pose))
        if not reply.ok:
            self.joins_refused += 1
            self.shell.rejects.record(self.keys.sim_join, "join: bad pose", f"{name}: {reply.reason}")
        return reply

    def _spawn(self, name: str, index: int, start: Pose2D) -> JoinReply:
        try:
            self.backend.add_robot(name, start)
        except ValueError as exc:
            return JoinReply(name, False, -1, (0.0, 0.0, 0.0), reason=str(exc))
        self.slots[name], self.starts[name] = index, start
        self.last_cmd_s[name] = self.time_s
        return self._reply(name, index)

    def _reply(self, name: str, index: int) -> JoinReply:
        ev = self.world.evaluation
        start = self.starts[name]
        if not self.unknown_poses or name == self._root():
            return JoinReply(name, True, index, start.as_tuple(), ev.lo, ev.hi)
        # Its own frame alone: an area centred on itself that holds the operator's wherever it stands.
        half = math.hypot(ev.hi[0] - ev.lo[0], ev.hi[1] - ev.lo[1])
        lo, hi = (-half, -half, ev.lo[2]), (half, half, ev.hi[2])
        return JoinReply(name, True, index, (0.0, 0.0, 0.0), lo, hi, pose_known=False)

    def _root(self) -> str | None:
        """Return the robot whose start is known with unknown initial poses (the root of the fleet frame)."""
        if self.settings.root_robot is not None:
            return self.settings.root_robot
        return next(iter(self.starts), None)  # the first to join

    def _on_join(self, key: str, payload: bytes) -> bytes | None:
        try:
            req = JoinRequest.decode(payload)
        except MessageError as exc:
            self.shell.rejects.record(key, exc.reason)
            return None
        return self.join(req.robot, req.pose).encode()

    def step(self) -> None:
        """Apply the commands that arrived, advance one physics step, and publish what is due."""
        for _, msg in self.shell.drain():
            self._apply_cmd(msg)
        self._stop_silent_robots()
        self.backend.step(1)
        self._step_count += 1
        self._publish_due()

    def _apply_cmd(self, msg: CmdVelMsg) -> None:
        if msg.robot not in self.slots:
            self.shell.rejects.record(self.keys.robot_cmd_vel(msg.robot), "unknown robot")
            return
        self.backend.set_cmd_vel(msg.robot, msg.v_mps, msg.w_radps)
        self.last_cmd_s[msg.robot] = self.time_s

    def _stop_silent_robots(self) -> None:
        """A robot whose commands stopped (dead or cut off) halts: a dead man's switch."""
        for name, t in self.last_cmd_s.items():
            if self.time_s - t > self.settings.cmd_timeout_s:
                self.backend.set_cmd_vel(name, 0.0, 0.0)

    def _due(self, kind: str, offset: int = 0) -> bool:
        return (self._step_count + offset) % self._periods[kind] == 0

    def _publish_due(self) -> None:
        names = self.backend.robot_names()
        for i, name in enumerate(names):
            # Stagger the robots' depth frames across the period to spread the work.
            if self._due("depth", i * self._periods["depth"] // max(1, len(names))):
                self._publish_depth(name)
            if self._due("odom"):
                self._publish_odom(name)
            if self._due("slam"):
                s = self.backend.slam_pose(name)
                self.shell.put(
                    self.keys.sim_slam(name), SlamMsg(name, s.stamp_s, s.pose.x, s.pose.y, s.pose.yaw)
                )
        if self._due("truth"):
            self.shell.put(self.keys.sim_truth, self.truth_msg())
        if self._due("clock"):
            self.shell.put(self.keys.sim_clock, ClockMsg(self.time_s))

    def _publish_depth(self, name: str) -> None:
        f = self.backend.depth_frame(name)
        h, w = f.ranges_m.shape
        self.shell.put(self.keys.sim_depth(name), DepthMsg(name, f.stamp_s, w, h, f.ranges_m))

    def _publish_odom(self, name: str) -> None:
        o = self.backend.odometry(name)
        self.shell.put(
            self.keys.sim_odom(name),
            OdomMsg(name, o.stamp_s, o.pose.x, o.pose.y, o.pose.yaw, o.v_mps, o.w_radps),
        )

    def truth_msg(self) -> TruthMsg:
        """Return every robot's true state."""
        robots = {}
        for name in self.backend.robot_names():
            t = self.backend.truth(name)
            robots[name] = (t.pose.x, t.pose.y, t.pose.yaw, t.v_mps, t.w_radps, t.a_mps2, t.collisions)
        starts = None
        if self.unknown_poses:  # the truth the evaluator scores the registration with
            starts = {n: p.as_tuple() for n, p in self.starts.items() if n in robots}
        return TruthMsg(self.time_s, robots, starts)

    def close(self) -> None:
        """Withdraw from the bus (the backend is closed by its owner)."""
        self.shell.close()


def pose_problem(world: World, pose: tuple[float, float, float]) -> str:
    """Return why a requested start pose is refused (not finite, outside the world), or "" (the backend
    then refuses one in collision)."""
    if len(pose) != 3 or not all(math.isfinite(v) for v in pose):
        return f"pose must be three finite numbers, got {tuple(pose)}"
    a = world.arena
    if not (a.min_xy[0] <= pose[0] <= a.max_xy[0] and a.min_xy[1] <= pose[1] <= a.max_xy[1]):
        return f"pose ({pose[0]:.3f}, {pose[1]:.3f}) is outside the world {a.min_xy}..{a.max_xy}"
    return ""
