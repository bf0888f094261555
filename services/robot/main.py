"""One robot process: ask the sim to join, build the robot's logic, and step it on every new sim clock.

It needs no server: until goals come, the robot explores alone."""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass

from services.bus.zenoh_bus import ZenohBus, ZenohBusSettings
from services.process import SimClock, StopFlag, run_on_clock
from services.robot.service import RobotService, build_robot_system
from services.robot.settings import RobotSettings
from shared.bus.base import Bus
from shared.bus.keys import Keys
from shared.messages import JoinReply, JoinRequest, MessageError

log = logging.getLogger("octofleet.robot")

JOIN_QUERY_TIMEOUT_S = 2.0
JOIN_BACKOFF_S = (0.2, 2.0)  # first and longest wait between join attempts


@dataclass(frozen=True)
class RobotProcessConfig:
    """What one robot process runs: its settings and its bus."""

    settings: RobotSettings
    bus: ZenohBusSettings


def main(config: RobotProcessConfig) -> int:
    """Join the fleet and run the robot until SIGTERM/SIGINT; return the exit code."""
    stop = StopFlag().install()
    s = config.settings
    with ZenohBus(config.bus) as bus:
        clock = SimClock(bus, s.fleet)
        try:
            reply = request_join(bus, s, stop)
            if reply is None:
                return 0 if stop.stopped else 1
            log.info("robot %s joined at start %d, pose %s", s.name, reply.start_index, reply.initial_pose)
            known = reply.pose_known is not False
            svc = RobotService(s, bus, build_robot_system(s, reply), frame_known=known)
            try:
                run_on_clock(clock, stop, svc.step)
            finally:
                svc.close()
        finally:
            clock.close()
    return 0


def request_join(bus: Bus, s: RobotSettings, stop: StopFlag) -> JoinReply | None:
    """Ask ``sim/join`` until an ok reply arrives (with backoff); None on stop or after join_timeout_s."""
    key = Keys(s.fleet).sim_join
    deadline = time.monotonic() + s.join_timeout_s
    wait_s = JOIN_BACKOFF_S[0]
    while not stop.stopped:
        reply = _ask(bus, key, s.name, s.join_pose)
        if reply is not None and reply.ok:
            return reply
        if reply is not None:
            log.warning("robot %s: join refused: %s", s.name, reply.reason)
            if s.join_pose is not None:  # a pose the sim refused stays refused
                log.error("robot %s: the sim refused the pose %s: %s", s.name, s.join_pose, reply.reason)
                return None
        if time.monotonic() + wait_s > deadline:
            log.error("robot %s: no sim accepted the join within %.0f s", s.name, s.join_timeout_s)
            return None
        stop.wait(wait_s)
        wait_s = min(wait_s * 2, JOIN_BACKOFF_S[1])
    return None


def _ask(bus: Bus, key: str, name: str, pose: tuple[float, float, float] | None = None) -> JoinReply | None:
    """Send one JoinRequest; return the sim's reply for ``name``, if any."""
    for sample in bus.get(key, JoinRequest(name, pose).encode(), timeout_s=JOIN_QUERY_TIMEOUT_S):
        try:
            reply = JoinReply.decode(sample.payload)
        except MessageError as exc:
            log.warning("robot %s: bad join reply: %s", name, exc)
            continue
        if reply.robot == name:
            return reply
    return None
