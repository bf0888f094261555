"""The evaluator service: frames of a robot that never reports its state are bounded and counted; the
first sim time the fleet is done is kept."""

from __future__ import annotations

import numpy as np

from services.evaluator.service import MAX_QUEUED_FRAMES, EvaluatorService
from services.evaluator.settings import EvaluatorSettings
from shared.bus.keys import Keys, key_kind
from shared.bus.memory import InMemoryNetwork
from shared.evaluation import ExplorableVolume
from shared.messages import CloudMsg, GoalsMsg, StateMsg

K = Keys("ev")


def _cloud(robot: str, seq: int) -> CloudMsg:
    hits = np.array([[1.0, 0.0, 0.2]], dtype=np.float32)
    ends = np.zeros((0, 3), np.float32)
    return CloudMsg(robot, seq, 0.1 * seq, (0.0, 0.0, 0.35), hits, ends, (0.0, 0.0, 0.0))


def _service():
    net = InMemoryNetwork()
    truth = ExplorableVolume((0, 0, 0), np.ones((40, 4, 10), dtype=bool), 0.05)
    svc = EvaluatorService(EvaluatorSettings(fleet="ev"), net.endpoint("evaluator"), truth)
    return svc, net.endpoint("robot")


def test_frames_of_a_robot_without_state_are_bounded_and_counted():
    svc, bus = _service()
    for seq in range(MAX_QUEUED_FRAMES + 5):
        bus.put(K.robot_cloud("ghost"), _cloud("ghost", seq).encode())
    svc.step(1.0)
    assert svc.tracker.queued("ghost") == MAX_QUEUED_FRAMES
    assert svc.shell.rejects.snapshot()[key_kind(K.robot_cloud("ghost"))]["unknown robot"] == 5


def test_queued_frames_are_merged_once_the_robots_state_arrives():
    svc, bus = _service()
    bus.put(K.robot_cloud("r1"), _cloud("r1", 1).encode())
    svc.step(0.5)
    assert svc.tracker.explored_voxels() == 0
    state = StateMsg("r1", 0.5, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.0, "local", None, 1)
    bus.put(K.robot_state("r1"), state.encode())
    svc.step(1.0)
    assert svc.tracker.queued("r1") == 0
    assert svc.tracker.explored_voxels() > 0


def test_the_first_time_the_fleet_is_done_is_kept():
    svc, bus = _service()
    svc.step(100.0)
    assert svc.metrics()["done_at_s"] is None and not svc.metrics()["fleet_done"]
    bus.put(K.server_goals, GoalsMsg(1, 199.0, {"r1": None}, done=True).encode())
    svc.step(200.0)
    assert svc.metrics()["fleet_done"] and svc.metrics()["done_at_s"] == 200.0
    bus.put(K.server_goals, GoalsMsg(2, 249.0, {"r1": (1.0, 1.0, 0.2)}).encode())  # new goals (a boundary)
    svc.step(250.0)
    bus.put(K.server_goals, GoalsMsg(3, 299.0, {"r1": None}, done=True).encode())
    svc.step(300.0)
    assert svc.metrics()["done_at_s"] == 200.0
