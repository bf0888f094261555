"""The sim's join at a requested pose (a robot joining anywhere at runtime) and its unknown-pose replies."""

from __future__ import annotations

import math

import pytest

from services.sim.service import POSED_SLOT, SimService
from services.sim.settings import SimServiceSettings
from services.worlds import load_world
from shared.bus.keys import Keys, key_kind
from shared.bus.memory import InMemoryNetwork
from shared.messages import JoinReply, JoinRequest
from sim.pybullet_sim import PyBulletSim


@pytest.fixture(scope="module")
def world():
    return load_world("thesis-multi")


def _sim(world, mode: str = "known") -> SimService:
    net = InMemoryNetwork()
    backend = PyBulletSim(world, seed=0)
    settings = SimServiceSettings(fleet="t", world=world.name, initial_poses=mode)
    return SimService(settings, net.endpoint("sim"), backend, world)


@pytest.mark.parametrize(
    "pose, why",
    [
        ((math.nan, 0.0, 0.0), "finite"),
        ((0.0, math.inf, 0.0), "finite"),
        ((7.0, 0.0, 0.0), "outside the world"),
        ((-2.5, -1.5, 0.0), "obstacle"),  # the box at (-2.5, -1.5)
        ((4.95, 0.0, 0.0), "walls"),  # inside the arena, but the footprint crosses the wall
    ],
)
def test_a_bad_pose_is_refused_with_a_clear_reason_and_counted(world, pose, why) -> None:
    sim = _sim(world)
    try:
        reply = sim.join("r7", pose)
        assert not reply.ok and why in reply.reason, reply.reason
        assert sim.joins_refused == 1 and "r7" not in sim.slots
        assert sum(sim.shell.rejects.snapshot()[key_kind(Keys("t").sim_join)].values()) == 1
        assert sim.join("r7", (0.0, 0.0, 0.0)).ok  # nothing lost: a good pose still joins
    finally:
        sim.close()
        sim.backend.close()


def test_a_pose_on_another_robot_is_refused_and_a_free_one_joins_there(world) -> None:
    sim = _sim(world)
    try:
        assert sim.join("r1").ok
        start = world.start_pose(0)
        assert "robot" in sim.join("r2", (start.x + 0.05, start.y, 0.0)).reason
        reply = sim.join("r2", (2.0, 2.0, 1.0))
        assert reply.ok and reply.start_index == POSED_SLOT and reply.initial_pose == (2.0, 2.0, 1.0)
        t = sim.backend.truth("r2").pose
        assert math.hypot(t.x - 2.0, t.y - 2.0) < 1e-6
        # Over the bus: the query handler passes the pose through.
        decoded = JoinReply.decode(sim._on_join("k", JoinRequest("r3", (-2.0, 1.0, 0.0)).encode()))
        assert decoded.ok and decoded.initial_pose == (-2.0, 1.0, 0.0)
    finally:
        sim.close()
        sim.backend.close()


def test_unknown_initial_poses_tell_only_the_root_its_start(world) -> None:
    sim = _sim(world, "unknown")
    try:
        root, other = sim.join("r1"), sim.join("r2", (1.5, 1.0, 2.0))
        assert root.pose_known is not False and root.initial_pose == world.start_pose(0).as_tuple()
        assert other.pose_known is False and other.initial_pose == (0.0, 0.0, 0.0)
        # Its area is centred on itself and holds the operator's wherever it stands.
        half = math.hypot(10.0, 10.0)
        assert other.area_min[:2] == (-half, -half) and other.area_max[:2] == (half, half)
        starts = sim.truth_msg().starts
        assert starts == {"r1": world.start_pose(0).as_tuple(), "r2": (1.5, 1.0, 2.0)}
    finally:
        sim.close()
        sim.backend.close()


def test_known_initial_poses_send_no_starts_on_the_truth(world) -> None:
    sim = _sim(world)
    try:
        sim.join("r1")
        assert sim.truth_msg().starts is None
    finally:
        sim.close()
        sim.backend.close()
