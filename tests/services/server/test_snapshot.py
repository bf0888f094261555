"""The server's snapshot: a restored core equals the captured one, and keeps merging and serving robots."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from services.server.snapshot import capture, encode, restore
from shared.coordination.voronoi_coordinator import VoronoiCoordinator, VoronoiSettings
from shared.exploration.goal_set import DropReason
from shared.geometry import Aabb, Pose2D
from shared.merging import CloudFrame
from shared.server.server_core import ServerConfig, ServerCore

AREA = Aabb((-2.5, -2.5, 0.0), (2.5, 2.5, 0.5))
STARTS = {"r1": Pose2D(-1.0, 0.0, 0.0), "r2": Pose2D(1.0, 0.5, 1.2)}
KEPT = ("name", "initial_pose_fleet", "T_root_robot", "pose_own", "frames_merged", "last_seq", "mode")


def _core() -> ServerCore:
    return ServerCore(ServerConfig(area_fleet=AREA, root_robot="r1"),
                      VoronoiCoordinator(VoronoiSettings(min_goal_distance_m=0.0)))


def _frame(robot: str, seq: int, stamp_s: float, x_m: float) -> CloudFrame:
    """A frame from the robot's origin: a wall hit at ``x_m`` and one free ray to the side."""
    return CloudFrame(robot, seq, stamp_s, np.array([0.0, 0.0, 0.3]), np.array([[x_m, 0.0, 0.3]]),
                      np.array([[0.0, 1.0, 0.3]]), Pose2D())


def _running_core() -> ServerCore:
    core = _core()
    for seq in range(1, 4):
        for name, start in STARTS.items():
            core.on_state(name, start, Pose2D(0.1 * seq, 0.0, 0.0), float(seq), "server", stamp_s=float(seq))
            core.on_cloud(_frame(name, seq, float(seq), 1.0 + 0.1 * seq))
        core.cycle(float(seq))
    return core


def test_a_restored_core_has_the_captured_map_and_robot_records():
    before = _running_core()
    after = _core()
    assert restore(after, encode(capture(before, 3.0))) == 3.0
    assert after.map.count_known() == before.map.count_known() > 0
    assert set(after.robots) == set(before.robots)
    for name, rec in before.robots.items():
        back = after.robots[name]
        for f in KEPT:
            assert getattr(back, f) == getattr(rec, f), f
        for f in dataclasses.fields(back):  # every field has its declared type, whatever the order
            value = getattr(back, f.name)
            assert not isinstance(value, str) or f.name in ("name", "mode"), (f.name, value)


def test_a_restored_core_keeps_taking_states_and_clouds():
    """The restart fault: a restored record must accept its robot's next messages (a positional restore
    once put the mode string into the state stamp, and every message then faulted)."""
    core = _core()
    restore(core, encode(capture(_running_core(), 3.0)))
    known = core.map.count_known()
    for name, start in STARTS.items():
        core.on_state(name, start, Pose2D(0.4, 0.0, 0.0), 4.0, "server", stamp_s=4.0)
        assert core.on_cloud(_frame(name, 10, 4.0, 2.0))
    assert core.robots["r1"].state_stamp_s == pytest.approx(4.0)
    assert core.merge_pending() == 2 and core.map.count_known() > known
    assert set(core.cycle(4.0).goals) == set(STARTS)


def test_re_sent_frames_the_snapshot_holds_are_skipped_and_the_rest_merged():
    core = _core()
    restore(core, encode(capture(_running_core(), 3.0)))
    assert core.robots["r1"].restored_seq == 3
    for seq in range(1, 7):  # the resync: 3 frames the snapshot holds, 3 of the outage
        core.on_cloud(_frame("r1", seq, float(seq), 2.5), resent=True)
    assert core.frames_known == 3 and [f.seq for f in core.pending] == [4, 5, 6]
    core.on_cloud(_frame("r2", 1, 5.0, 2.5))  # unflagged (a robot process restarted, seqs from 0): merged
    assert core.frames_known == 3 and len(core.pending) == 4
    core.merge_pending()
    assert core.robots["r1"].merged_seq == 6


def test_the_unreachable_sets_drop_counts_survive_a_restore_and_bad_counts_are_refused():
    """A reached goal (counted under no reason) stays uncounted after a restart; an older snapshot without
    the counts counts its goals as unreachable; counts that are not non-negative integers are refused."""
    before = _running_core()
    before.unreachable.add((2.0, 2.0, 0.3), DropReason.OTHER)
    before.unreachable.retire((-2.0, 2.0, 0.3))
    state = capture(before, 3.0)
    after = _core()
    restore(after, encode(state))
    assert after.unreachable.dropped_counts() == before.unreachable.dropped_counts()
    assert len(after.unreachable) == len(before.unreachable) and after.unreachable.contains((-2.0, 2.0, 0.3))
    old = {k: v for k, v in state.items() if k != "unreachable_dropped"}
    restore(after := _core(), encode(old))
    assert after.unreachable.dropped_counts()["unreachable"] == len(before.unreachable)
    for bad in ({"unreachable": -1}, {"lost": 1}, {"other": 1.5}, {"other": True}, [1, 2]):
        with pytest.raises(ValueError, match="drop"):
            restore(_core(), encode({**state, "unreachable_dropped": bad}))
