"""Optional wire fields: the goals' yaw. Old payloads without it decode, new ones round-trip, and a bad
yaw is rejected and counted."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from shared.bus.base import Sample
from shared.bus.keys import Keys
from shared.exploration.goal_set import ReportReason
from shared.geometry import Pose2D
from shared.messages import CloudMsg, GoalsMsg, MessageError, RejectCounter, UnreachableMsg, decode_or_count
from shared.robot.client_module import ClientModule

from .samples import SAMPLES, mutated, pack, raw, reject

OLD_GOALS = SAMPLES[10]  # a goals message as it was before the yaw existed


def test_old_message_without_yaw_decodes_and_keeps_its_bytes():
    wire = raw(OLD_GOALS)
    assert "goal_yaw_rad" not in wire  # None is left off the wire: old decoders still accept it
    msg = GoalsMsg.decode(pack(wire))
    assert msg.goal_yaw_rad is None
    assert msg == OLD_GOALS


def test_new_message_with_yaw_round_trips():
    msg = GoalsMsg(4, 6.0, {"r1": (1.0, 2.0, 0.3), "r2": None}, goal_yaw_rad={"r1": -1.25})
    back = GoalsMsg.decode(msg.encode())
    assert back == msg
    assert back.goal_yaw_rad == {"r1": -1.25}
    assert GoalsMsg.decode(pack(mutated(OLD_GOALS, goal_yaw_rad=None))).goal_yaw_rad is None


@pytest.mark.parametrize(
    ("yaws", "reason"),
    [
        ({"r1": math.nan}, "not finite"),
        ({"r1": math.inf}, "not finite"),
        ({"r1": "north"}, "not a number"),
        ({"r1": True}, "not a number"),
        ([1.0], "not a map"),
        (1.0, "not a map"),
        ({"R1": 1.0}, "robot name"),
        ({"r2": 1.0}, "robot without a goal"),  # r2's goal is None
        ({"r9": 1.0}, "robot without a goal"),
    ],
)
def test_bad_yaw_is_rejected(yaws, reason):
    reject(GoalsMsg, mutated(OLD_GOALS, goal_yaw_rad=yaws), reason)
    with pytest.raises(MessageError):
        GoalsMsg(3, 5.0, {"r1": (1.0, 2.0, 0.0), "r2": None}, goal_yaw_rad=yaws)


def test_bad_yaw_is_counted():
    counter = RejectCounter()
    key = Keys("f").server_goals
    bad = Sample(key, pack(mutated(OLD_GOALS, goal_yaw_rad={"r1": math.nan})))
    assert decode_or_count(GoalsMsg, bad, counter) is None
    assert counter.total == 1
    assert any("not finite" in reason for reasons in counter.snapshot().values() for reason in reasons)


def test_required_fields_are_still_required():
    wire = raw(OLD_GOALS)
    del wire["goals"]
    reject(GoalsMsg, wire, "missing field")


def test_the_robot_client_keeps_its_goal_yaw():
    client = ClientModule("r1", Pose2D(), server_timeout_s=5.0)
    msg = GoalsMsg.decode(GoalsMsg(1, 1.0, {"r1": (1.0, 0.0, 0.3)}, goal_yaw_rad={"r1": 0.5}).encode())
    client.on_goals(1.0, msg.goals, list(msg.manual), msg.done, msg.goal_yaw_rad)
    assert client.server_goal_yaw_rad == 0.5
    client.on_goals(2.0, OLD_GOALS.goals, list(OLD_GOALS.manual), OLD_GOALS.done, OLD_GOALS.goal_yaw_rad)
    assert client.server_goal_yaw_rad is None


def _old_cloud() -> CloudMsg:
    """Return a cloud message as it was before the resent flag existed."""
    return next(m for m in SAMPLES if isinstance(m, CloudMsg))


def test_a_live_cloud_keeps_its_bytes_and_a_resent_one_round_trips():
    old = _old_cloud()
    assert "resent" not in raw(old) and CloudMsg.decode(pack(raw(old))).resent is None
    back = CloudMsg.decode(replace(old, resent=True).encode())
    assert back.resent is True and back.seq == old.seq


@pytest.mark.parametrize("flag", ["yes", 1, 0.0])
def test_a_bad_resent_flag_is_rejected(flag):
    reject(CloudMsg, mutated(_old_cloud(), resent=flag), "resent: not a bool")


OLD_UNREACHABLE = next(m for m in SAMPLES if m.KIND == "unreachable")  # a report as it was before reasons


def test_an_unreachable_report_without_a_reason_keeps_its_bytes_and_means_unreachable():
    wire = raw(OLD_UNREACHABLE)
    assert "reason" not in wire
    msg = UnreachableMsg.decode(pack(wire))
    assert msg.reason is None and msg.report_reason is ReportReason.UNREACHABLE and msg == OLD_UNREACHABLE


@pytest.mark.parametrize("reason", [r for r in ReportReason if r is not ReportReason.UNREACHABLE])
def test_an_unreachable_report_with_a_reason_round_trips(reason):
    msg = UnreachableMsg("r1", 4.0, (1.0, 1.0, 0.0), reason.value)
    back = UnreachableMsg.decode(msg.encode())
    assert back == msg and back.report_reason is reason


@pytest.mark.parametrize(
    ("value", "why"), [("lost", "not one of"), (3, "not a string"), ("x" * 500, "too long")]
)
def test_a_bad_report_reason_is_rejected(value, why):
    reject(UnreachableMsg, mutated(OLD_UNREACHABLE, reason=value), why)


def _route_wire(points) -> dict:
    """The wire form of an (N, 2) route."""
    arr = np.asarray(points, dtype="<f4")
    return {"shape": list(arr.shape), "data": arr.tobytes()}


def test_goals_without_a_route_keep_their_bytes_and_one_with_a_route_round_trips():
    assert "goal_route" not in raw(OLD_GOALS) and GoalsMsg.decode(pack(raw(OLD_GOALS))).goal_route is None
    way = np.array([[0.0, 0.0], [0.5, 1.5], [1.0, 2.0]])
    msg = GoalsMsg(4, 6.0, {"r1": (1.0, 2.0, 0.3), "r2": None}, goal_route={"r1": way})
    back = GoalsMsg.decode(msg.encode())
    assert set(back.goal_route) == {"r1"} and np.allclose(back.goal_route["r1"], way)


@pytest.mark.parametrize(
    ("route", "reason"),
    [
        ({"r1": _route_wire([[0.0, math.nan], [1.0, 2.0]])}, "not finite"),
        ({"r1": _route_wire([[0.0, 0.0, 0.0], [1.0, 2.0, 0.0]])}, "wrong array shape"),
        ({"r1": _route_wire([[1.0, 2.0]])}, "fewer than 2 points"),
        ({"r1": _route_wire(np.zeros((257, 2)))}, "array too large"),
        ({"r1": {"shape": [2, 2], "data": b"\x00" * 12}}, "does not match shape"),  # truncated
        ({"r2": _route_wire([[0.0, 0.0], [1.0, 2.0]])}, "robot without a goal"),  # r2's goal is None
        ({"r9": _route_wire([[0.0, 0.0], [1.0, 2.0]])}, "robot without a goal"),
        ([[0.0, 0.0]], "not a map"),
    ],
)
def test_a_bad_route_is_rejected(route, reason):
    reject(GoalsMsg, mutated(OLD_GOALS, goal_route=route), reason)


def test_a_narrow_route_mark_round_trips_and_must_name_a_robot_with_a_route():
    assert "goal_route_narrow" not in raw(OLD_GOALS)
    assert GoalsMsg.decode(pack(raw(OLD_GOALS))).goal_route_narrow is None
    way = np.array([[0.0, 0.0], [1.0, 2.0]])
    goals = {"r1": (1.0, 2.0, 0.3), "r2": None}
    msg = GoalsMsg(4, 6.0, goals, goal_route={"r1": way}, goal_route_narrow=("r1",))
    assert GoalsMsg.decode(msg.encode()).goal_route_narrow == ("r1",)
    reject(GoalsMsg, mutated(OLD_GOALS, goal_route_narrow=["r1"]), "robot without a goal route")
    reject(GoalsMsg, mutated(OLD_GOALS, goal_route_narrow="r1"), "not a list")


def test_the_robot_client_marks_a_narrow_way_only_for_itself_and_with_a_way():
    client = ClientModule("r1", Pose2D(), server_timeout_s=5.0)
    way = np.array([[0.0, 0.0], [1.0, 0.0]])
    client.on_goals(1.0, {"r1": (1.0, 0.0, 0.3)}, [], False, None, {"r1": way}, ("r1",))
    assert client.server_goal_route_narrow
    client.on_goals(2.0, {"r1": (1.0, 0.0, 0.3)}, [], False, None, {"r1": way}, ("r2",))
    assert not client.server_goal_route_narrow
    client.on_goals(3.0, {"r1": (1.0, 0.0, 0.3)}, [], False, None, None, ("r1",))
    assert not client.server_goal_route_narrow


def test_the_robot_client_keeps_its_goal_s_route_and_drops_it_with_the_goal():
    client = ClientModule("r1", Pose2D(), server_timeout_s=5.0)
    way = np.array([[0.0, 0.0], [1.0, 0.0]])
    client.on_goals(1.0, {"r1": (1.0, 0.0, 0.3)}, [], False, None, {"r1": way})
    assert np.array_equal(client.server_goal_route, way)
    client.on_goals(2.0, {"r1": None}, [], False, None, {"r1": way})
    assert client.server_goal_route is None
    client.on_goals(3.0, {"r1": (1.0, 0.0, 0.3)}, [], False)
    assert client.server_goal_route is None
