"""The sim service shell: publishes every robot's sensor frames, odometry, SLAM pose and the clock, takes
``cmd_vel``, and spawns a body when a robot asks to join (at the next free start of the world)."""

from __future__ import annotations

from services.common import ServiceShell
from services.sim.settings import SimServiceSettings
from shared.bus.base import Bus
from shared.bus.keys import Keys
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
        self.slots: dict[str, int] = {}  # robot name -> start index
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

    def join(self, name: str) -> JoinReply:
        """Spawn robot ``name`` at the next free start (idempotent for a robot already present)."""
        if name in self.slots:
            return self._reply(name, self.slots[name])
        used = set(self.slots.values())
        free = [i for i in range(len(self.world.starts)) if i not in used]
        if not free or len(self.slots) >= self.settings.max_robots:
            return JoinReply(name, False, -1, (0.0, 0.0, 0.0), reason="no free start")
        index = free[0]
        try:
            self.backend.add_robot(name, self.world.start_pose(index))
        except ValueError as exc:
            return JoinReply(name, False, -1, (0.0, 0.0, 0.0), reason=str(exc))
        self.slots[name] = index
        self.last_cmd_s[name] = self.time_s
        return self._reply(name, index)

    def _reply(self, name: str, index: int) -> JoinReply:
        ev = self.world.evaluation
        return JoinReply(name, True, index, self.world.start_pose(index).as_tuple(), ev.lo, ev.hi)

    def _on_join(self, key: str, payload: bytes) -> bytes | None:
        try:
            req = JoinRequest.decode(payload)
        except MessageError as exc:
            self.shell.rejects.record(key, exc.reason)
            return None
        return self.join(req.robot).encode()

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
        return TruthMsg(self.time_s, robots)

    def close(self) -> None:
        """Withdraw from the bus (the backend is closed by its owner)."""
        self.shell.close()
