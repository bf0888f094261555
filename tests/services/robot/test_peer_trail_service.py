"""The robot service with initial poses unknown: a peer heard while unplaced leaves only a trail; once the
server places both robots, the sticky memory along that trail is forgotten (its body was no wall; office
seed 1 ended early at 94.3 % on such a phantom), and the peer enters the neighbour table."""

from __future__ import annotations

import math

import numpy as np

from services.robot.service import RobotService
from services.robot.settings import RobotSettings
from shared.bus.keys import Keys
from shared.bus.memory import InMemoryNetwork
from shared.geometry import Aabb, Pose2D
from shared.messages import FramesMsg, StateMsg
from shared.robot.robot_system import RobotConfig, RobotSystem
from shared.strategies.oens import Oens

FLEET = "t"
PEER_START_FLEET = (0.8, 0.0, math.pi / 2)  # 0.8 m ahead of r1, facing fleet +y
WALL_XY = (1.4, 0.0)  # a real wall column 0.6 m beyond the peer's start


def _ring(cx: float, cy: float, r_m: float = 0.19) -> np.ndarray:
    """Return depth returns on a robot body's surface around (cx, cy), in the height band."""
    a = np.linspace(0.0, 2 * math.pi, 48, endpoint=False)
    return np.column_stack([cx + r_m * np.cos(a), cy + r_m * np.sin(a), np.full_like(a, 0.3)])


def _state(stamp_s: float, pose_own: tuple[float, float, float]) -> StateMsg:
    return StateMsg("r2", stamp_s, (0.0, 0.0, 0.0), pose_own, 0.0, "local", None, 0, frame_known=False)


def _frames(r1_start, r2_start) -> FramesMsg:
    return FramesMsg(
        stamp_s=5.0,
        states={"r1": "known" if r1_start else "unmerged", "r2": "merged" if r2_start else "unmerged"},
        starts={"r1": r1_start, "r2": r2_start},
        accepted_s={"r1": 0.0, "r2": 5.0 if r2_start else -1.0},
        withdrawn={"r1": 0, "r2": 0},
    )


def _service() -> tuple[RobotService, object]:
    net = InMemoryNetwork()
    cfg = RobotConfig("r1", Pose2D(), Aabb((-3.0, -3.0, 0.0), (3.0, 3.0, 0.5)))
    svc = RobotService(RobotSettings(fleet=FLEET, name="r1"), net.endpoint("r1"), RobotSystem(cfg, Oens()),
                       frame_known=False)
    return svc, net.endpoint("other")


def _deliver(svc: RobotService, bus, key: str, msg, now_s: float) -> None:
    bus.put(key, msg.encode())
    svc.step(now_s)


def test_an_unplaced_peers_trail_is_forgotten_from_memory_once_both_are_placed():
    svc, bus = _service()
    keys, mem = Keys(FLEET), svc.system.memory
    # r2 spins at its start, then drives 0.6 m along its own +x (fleet +y); r1 sees its body at both places
    # and cannot cut it out (neither is placed yet).
    for _ in range(2):
        mem.add_hits(np.concatenate([_ring(0.8, 0.0), _ring(0.8, 0.6), np.array([[*WALL_XY, 0.3]])]))
    for i, x_own in enumerate(np.linspace(0.0, 0.6, 11)):
        _deliver(svc, bus, keys.robot_state("r2"), _state(0.2 * i, (float(x_own), 0.0, 0.0)), 0.2 * i)
    assert len(svc.trails["r2"]) == 6  # reports 0.06 m apart, kept 0.1 m or more apart
    assert svc.system.neighbours.get("r2") is None
    assert mem.obstacle_at(_ring(0.8, 0.0)[:, :2]).all()

    _deliver(svc, bus, keys.server_frames, _frames((0.0, 0.0, 0.0), PEER_START_FLEET), 3.0)
    _deliver(svc, bus, keys.robot_state("r2"), _state(3.2, (0.6, 0.0, 0.0)), 3.2)

    assert not mem.obstacle_at(_ring(0.8, 0.0)[:, :2]).any()
    assert not mem.obstacle_at(_ring(0.8, 0.6)[:, :2]).any()
    assert mem.obstacle_at(np.array([WALL_XY]))[0]
    assert svc.system.peer_trail_cells_cleared > 0
    assert "r2" not in svc.trails
    assert np.allclose(svc.system.neighbours.get("r2").xy, (0.8, 0.6))


def test_a_peer_placed_while_this_robot_is_not_keeps_its_trail():
    svc, bus = _service()
    keys = Keys(FLEET)
    _deliver(svc, bus, keys.server_frames, _frames(None, PEER_START_FLEET), 1.0)
    _deliver(svc, bus, keys.robot_state("r2"), _state(1.2, (0.0, 0.0, 0.0)), 1.2)
    assert len(svc.trails["r2"]) == 1
    assert svc.system.neighbours.get("r2") is None
