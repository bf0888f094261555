"""The robot service shell: bus wiring around shared.robot.RobotSystem."""

from __future__ import annotations

from collections import deque
from dataclasses import replace

import numpy as np

from services.common import FaultBarrier, ServiceShell
from services.robot.settings import RobotSettings
from shared.bus.base import Bus
from shared.bus.keys import Keys
from shared.control.waypoint_follower import ControlLimits
from shared.exploration.goal_set import ReportReason
from shared.geometry import Aabb, Pose2D
from shared.knowledge import WorldKnowledge
from shared.messages import (
    BoundaryMsg,
    CloudMsg,
    CmdVelMsg,
    DepthMsg,
    FramesMsg,
    GoalsMsg,
    JoinReply,
    OdomMsg,
    SlamMsg,
    StateMsg,
    UnreachableMsg,
)
from shared.robot.peer_trail import PeerTrail
from shared.robot.robot_system import RobotConfig, RobotSystem
from shared.strategies import make_strategy, strategy_class
from shared.strategies.base import STRATEGIES


def build_robot_system(
    settings: RobotSettings, join: JoinReply, knowledge: WorldKnowledge | None = None
) -> RobotSystem:
    """Return the robot's logic for the start pose and area the sim granted it; ``knowledge`` is the ground
    truth, for a strategy that needs the world (the oracle)."""
    cfg = RobotConfig(
        name=settings.name,
        initial_pose_fleet=Pose2D(*join.initial_pose),
        area_fleet=Aabb(tuple(join.area_min), tuple(join.area_max)),
        limits=ControlLimits(
            max_speed_mps=settings.max_speed_mps, max_yaw_rate_radps=settings.max_yaw_rate_radps
        ),
        replan_period_s=settings.replan_period_s,
        server_timeout_s=settings.server_timeout_s,
    )
    strategy_settings = STRATEGIES.settings(settings.strategy, settings.strategy_settings)
    extra = {}
    if strategy_class(settings.strategy).needs_world:  # the oracle: the truth, and its start in the world
        extra = {"knowledge": knowledge, "initial_pose_world": tuple(join.initial_pose)}
    return RobotSystem(cfg, make_strategy(settings.strategy, strategy_settings, **extra), seed=settings.seed)


# Resync: while the server's goals are absent (it died, or a partition cut this robot off) the robot keeps
# the cloud frames it publishes, plus those of a window before (a restarted server's snapshot may be that
# old), and publishes them again once goals resume, so the merged map gets no hole. Bounded: ~2 min at 5 Hz.
# (Before the first goals nothing is re-sent: that is a server starting after the robots.)
RESYNC_WINDOW_S = 10.0
RESYNC_MAX_FRAMES = 600

_OWN_SIM_KEYS = {"odom": "sim_odom", "slam": "sim_slam", "depth": "sim_depth"}  # kind -> Keys method


class RobotService:
    """Feeds sim and server messages into the robot's logic and publishes its commands and data."""

    def __init__(
        self, settings: RobotSettings, bus: Bus, system: RobotSystem, frame_known: bool = True
    ) -> None:
        self.settings = settings
        self.system = system
        # Initial poses unknown (issue 15): a robot that does not know its start learns where the server
        # placed it (and the others) from server/frames; until then it has no place for peers or boundary.
        self.frame_known = frame_known
        self.frame_starts: dict[str, tuple[float, float, float] | None] = {}
        self.trails: dict[str, PeerTrail] = {}  # peers heard while they (or this robot) were unplaced
        self.keys = Keys(settings.fleet)
        self.shell = ServiceShell(bus, f"robot-{settings.name}", settings.input_workers)
        name, k = settings.name, self.keys
        self.shell.listen(k.sim_odom(name), OdomMsg, "odom")
        self.shell.listen(k.sim_slam(name), SlamMsg, "slam")
        self.shell.listen(k.sim_depth(name), DepthMsg, "depth")
        self.shell.listen(k.server_goals, GoalsMsg, "goals")
        self.shell.listen(k.robot_state("*"), StateMsg, "peer")
        self.shell.listen(k.server_boundary, BoundaryMsg, "boundary")
        self.shell.listen(k.server_frames, FramesMsg, "frames")
        self.shell.listen_liveliness(k.alive_robot("*"), "peer_alive")
        self.shell.alive(k.alive_robot(name))
        self._next_control_s = 0.0
        self._next_state_s = 0.0
        self.now_s = 0.0
        self._sent: deque[tuple[float, bytes]] = deque(maxlen=RESYNC_MAX_FRAMES)  # (stamp, CloudMsg payload)
        self._server_was_alive = False
        self._last_goals_s: float | None = None  # the server's last goals while it was alive
        self.resynced_frames = 0
        self.barrier = FaultBarrier(f"robot-{settings.name}")

    def step(self, now_s: float) -> None:
        """Handle what arrived, and run one control period when it is due (sim time ``now_s``)."""
        self.now_s = now_s
        for kind, msg in self.shell.drain():
            self.barrier.run(f"handling {kind}", lambda k=kind, m=msg: self._handle(k, m))
        self._resync(now_s)
        if now_s + 1e-9 >= self._next_control_s:
            dt = 1.0 / self.settings.control_hz
            self._next_control_s = now_s + dt
            cmd = [0.0, 0.0]  # a faulted tick stops the robot
            self.barrier.run("tick", lambda: cmd.__setitem__(slice(None), self.system.tick(now_s, dt)),
                             recover=self.system.recover)
            v, w = cmd
            self.shell.put(
                self.keys.robot_cmd_vel(self.settings.name), CmdVelMsg(self.settings.name, now_s, v, w)
            )
            self._publish_unreachable(now_s)
        if now_s + 1e-9 >= self._next_state_s:
            self._next_state_s = now_s + 1.0 / self.settings.state_hz
            self.shell.put(self.keys.robot_state(self.settings.name), self.state_msg(now_s))

    def state_msg(self, now_s: float) -> StateMsg:
        """Return this robot's state message."""
        s, p = self.system, self.system.pose
        goal = None if s.goal is None else tuple(float(v) for v in s.goal[:3])
        return StateMsg(
            robot=self.settings.name,
            stamp_s=now_s,
            initial_pose=s.cfg.initial_pose_fleet.as_tuple(),
            pose=p.as_tuple(),
            v_mps=float(s.follower.last_command[0]),
            mode=s.mode,
            goal=goal,
            last_cloud_seq=s.frames_integrated,
            waiting_on=s.waiting_on,
            frame_known=None if self.frame_known else False,
        )

    def close(self) -> None:
        """Withdraw this robot from the bus."""
        self.shell.close()

    def _handle(self, kind: str, msg) -> None:
        s = self.system
        if kind in _OWN_SIM_KEYS and not self._own_sim_msg(kind, msg):
            return
        if kind == "odom":
            s.on_odometry(Pose2D(msg.x, msg.y, msg.yaw), msg.stamp_s, msg.v_mps, msg.w_radps)
        elif kind == "slam":
            s.on_slam(Pose2D(msg.x, msg.y, msg.yaw))
        elif kind == "depth":
            self._on_depth(msg)
        elif kind == "goals":
            if self._own_start() is None:  # not placed by the server yet: it explores alone (stage 1)
                return
            s.on_goals(self.now_s, msg.goals, list(msg.manual), msg.done, msg.goal_yaw_rad, msg.goal_route,
                       msg.goal_route_narrow or ())
        elif kind == "peer" and msg.robot != self.settings.name:
            self._on_peer(msg)
        elif kind == "frames":
            self.frame_starts = dict(msg.starts)
        elif kind == "peer_alive":
            key, alive = msg
            if not alive:
                s.forget_neighbour(key.rsplit("/", 1)[-1])
        elif kind == "boundary":
            frame = self._in_own_fleet_frame(Pose2D(*msg.frame_pose))
            if frame is not None:
                s.set_area(Aabb(tuple(msg.min), tuple(msg.max)), frame)

    def _on_peer(self, msg: StateMsg) -> None:
        """Take a peer's state: a peer nobody has placed yet is nowhere in this robot's frame, so only its
        trail is kept; once placed, the memory along that trail is forgotten (its body was no wall)."""
        initial = self._peer_initial(msg)
        if initial is None:
            self.trails.setdefault(msg.robot, PeerTrail()).add(msg.pose[0], msg.pose[1])
            return
        trail = self.trails.pop(msg.robot, None)
        if trail is not None:
            self.system.forget_peer_trail(initial, trail.points())
        self.system.on_neighbour(msg.robot, initial, Pose2D(*msg.pose), self.now_s, msg.goal, msg.waiting_on)

    def _own_start(self) -> Pose2D | None:
        """Return this robot's start in the fleet frame: known, or as the server placed it (else None)."""
        if self.frame_known:
            return self.system.cfg.initial_pose_fleet
        est = self.frame_starts.get(self.settings.name)
        return None if est is None else Pose2D(*est)

    def _in_own_fleet_frame(self, pose_fleet: Pose2D) -> Pose2D | None:
        """Return a fleet-frame pose as the robot's logic expects it (C · E^-1 · pose, with C the start it
        was built with and E its start as known or placed; identity when known), None while unplaced."""
        own = self._own_start()
        if own is None:
            return None
        if self.frame_known:
            return pose_fleet
        return self.system.cfg.initial_pose_fleet.compose(own.inverse()).compose(pose_fleet)

    def _peer_initial(self, msg: StateMsg) -> Pose2D | None:
        """Return a peer's start for the neighbour table: its own when known, else where the server placed
        it; None while it (or this robot) is unplaced."""
        if msg.frame_known is not False:
            start = Pose2D(*msg.initial_pose)
        else:
            est = self.frame_starts.get(msg.robot)
            if est is None:
                return None
            start = Pose2D(*est)
        return self._in_own_fleet_frame(start)

    def _own_sim_msg(self, kind: str, msg) -> bool:
        """Count and drop a sim message naming another robot, or a depth frame not of this robot's sensor
        (it decodes, but would fail inside the robot's step)."""
        name, spec = self.settings.name, self.system.cfg.sensor
        key = getattr(self.keys, _OWN_SIM_KEYS[kind])(name)
        if msg.robot != name:
            self.shell.rejects.record(key, "unknown robot", f"{msg.robot!r} on {name}'s key")
            return False
        if kind == "depth" and msg.ranges_m.shape != (spec.height_px, spec.width_px):
            self.shell.rejects.record(key, "depth: size does not match the sensor", str(msg.ranges_m.shape))
            return False
        return True

    def _on_depth(self, msg: DepthMsg) -> None:
        frame = self.system.on_depth(msg.stamp_s, msg.ranges_m)
        cloud = CloudMsg(
            robot=frame.robot,
            seq=frame.seq,
            stamp_s=frame.stamp_s,
            origin=np.asarray(frame.origin, dtype=np.float32),
            hits=frame.hits,
            ends=frame.ends,
            pose=frame.pose.as_tuple(),
        )
        payload = cloud.encode()
        self._sent.append((frame.stamp_s, payload))
        self.shell.bus.put(self.keys.robot_cloud(self.settings.name), payload)

    def _resync(self, now_s: float) -> None:
        """Re-publish the frames kept while the server was silent once its goals resume; trim the rest."""
        client = self.system.client
        alive = client.server_alive(now_s)
        if alive and not self._server_was_alive and self._last_goals_s is not None:  # back after a loss
            key = self.keys.robot_cloud(self.settings.name)
            for stamp, payload in list(self._sent):
                if stamp >= self._last_goals_s - RESYNC_WINDOW_S:
                    self.shell.bus.put(key, replace(CloudMsg.decode(payload), resent=True).encode())
                    self.resynced_frames += 1
        self._server_was_alive = alive
        if alive:
            self._last_goals_s = client.last_goals_s
            while self._sent and self._sent[0][0] < now_s - RESYNC_WINDOW_S:
                self._sent.popleft()

    def _publish_unreachable(self, now_s: float) -> None:
        for goal, reason in self.system.take_unreachable_reports():
            said = None if reason is ReportReason.UNREACHABLE else reason.value  # absent: unreachable
            msg = UnreachableMsg(self.settings.name, now_s, tuple(float(v) for v in goal[:3]), said)
            self.shell.put(self.keys.robot_unreachable(self.settings.name), msg)
