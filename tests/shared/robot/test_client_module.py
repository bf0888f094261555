"""ClientModule: this robot's goal from the one goals message, the multiplexer, liveness and rejection."""

from __future__ import annotations

import numpy as np

from shared.geometry import Pose2D
from shared.robot.client_module import ClientModule, GoalSource

TIMEOUT_S = 5.0


def _client(name: str = "r2") -> ClientModule:
    return ClientModule(name, Pose2D(1.0, 0.0, 0.0), TIMEOUT_S)


def test_picks_this_robots_goal_from_the_message_for_all():
    c = _client("r2")
    goals = {"r1": (1.0, 1.0, 0.2), "r2": (2.0, -1.0, 0.3), "r3": None}
    g = c.on_goals(0.0, goals, [], False)
    np.testing.assert_allclose(g, [2.0, -1.0, 0.3])
    np.testing.assert_allclose(c.server_goal, [2.0, -1.0, 0.3])
    assert c.goals_received == 1


def test_a_message_without_this_robot_or_with_none_gives_no_goal():
    c = _client("r2")
    assert c.on_goals(0.0, {"r1": (1.0, 1.0, 0.2)}, [], False) is None
    assert c.on_goals(0.1, {"r1": (1.0, 1.0, 0.2), "r2": None}, [], False) is None
    assert c.multiplex(0.2) == ("local", None)


def test_multiplexer_before_any_message_is_local():
    c = _client()
    assert not c.server_alive(0.0)
    assert c.multiplex(0.0) == ("local", None)


def test_multiplexer_server_goal_beats_local():
    c = _client()
    c.on_goals(1.0, {"r2": (2.0, 0.0, 0.2)}, [], False)
    source, goal = c.multiplex(1.5)
    assert source is GoalSource.SERVER and source == "server"  # the wire string
    np.testing.assert_allclose(goal, [2.0, 0.0, 0.2])


def test_multiplexer_manual_goal_beats_server_goal():
    c = _client()
    c.on_goals(1.0, {"r2": (2.0, 0.0, 0.2)}, [], False)
    assert c.multiplex(1.0)[0] == "server"
    c.on_goals(1.2, {"r2": (-3.0, 1.0, 0.0)}, ["r2"], False)
    source, goal = c.multiplex(1.3)
    assert source is GoalSource.MANUAL and source == "manual"
    np.testing.assert_allclose(goal, [-3.0, 1.0, 0.0])
    # Manual status applies only to the robot named in ``manual``.
    other = _client("r3")
    other.on_goals(1.2, {"r3": (0.5, 0.5, 0.0)}, ["r2"], False)
    assert other.multiplex(1.3)[0] == "server"


def test_server_timeout_falls_back_to_local_and_returns_to_server_goals():
    c = _client()
    c.on_goals(0.0, {"r2": (2.0, 0.0, 0.2)}, [], False)
    assert c.server_alive(TIMEOUT_S)
    assert c.multiplex(TIMEOUT_S)[0] == "server"
    assert not c.server_alive(TIMEOUT_S + 0.01)
    assert c.multiplex(TIMEOUT_S + 0.01) == ("local", None)
    assert c.multiplex(100.0) == ("local", None)
    # The server comes back.
    c.on_goals(100.0, {"r2": (0.0, 3.0, 0.2)}, [], False)
    assert c.server_alive(100.5)
    source, goal = c.multiplex(100.5)
    assert source == "server"
    np.testing.assert_allclose(goal, [0.0, 3.0, 0.2])


def test_done_flag_is_kept():
    c = _client()
    c.on_goals(0.0, {"r2": None}, [], True)
    assert c.server_done
    c.on_goals(0.5, {"r2": None}, [], False)
    assert not c.server_done


def test_reject_drops_the_current_goal_and_stops_a_resent_one():
    c = _client()
    c.on_goals(0.0, {"r2": (2.0, 0.0, 0.2)}, [], False)
    c.reject(np.array([2.0, 0.0, 0.2]))
    assert c.server_goal is None
    assert c.multiplex(0.1) == ("local", None)
    # The server has not processed the report yet and sends the same goal (within tolerance) again.
    assert c.on_goals(0.5, {"r2": (2.01, 0.02, 0.2)}, [], False) is None
    assert c.multiplex(0.6) == ("local", None)
    # A different goal is taken.
    g = c.on_goals(1.0, {"r2": (-1.0, 0.0, 0.2)}, [], False)
    np.testing.assert_allclose(g, [-1.0, 0.0, 0.2])
    assert c.multiplex(1.1)[0] == "server"


def test_reject_of_another_goal_keeps_the_current_one():
    c = _client()
    c.on_goals(0.0, {"r2": (2.0, 0.0, 0.2)}, [], False)
    c.reject(np.array([-1.0, -1.0, 0.2]))
    np.testing.assert_allclose(c.server_goal, [2.0, 0.0, 0.2])


def test_a_rejected_goal_is_still_taken_when_it_is_a_manual_goal():
    c = _client()
    c.reject(np.array([2.0, 0.0, 0.2]))
    g = c.on_goals(0.0, {"r2": (2.0, 0.0, 0.2)}, ["r2"], False)
    np.testing.assert_allclose(g, [2.0, 0.0, 0.2])
    assert c.multiplex(0.0)[0] == "manual"
