"""VoronoiCoordinator: Algorithms 2 and 3 plus goal keeping, empty-cell filling and near goals last."""

from __future__ import annotations

import numpy as np
import pytest

from shared.coordination.coordinator import make_coordinator
from shared.coordination.voronoi_coordinator import VoronoiCoordinator, VoronoiSettings


def _vc(*args, **kwargs) -> VoronoiCoordinator:
    """Return a Voronoi coordinator with these settings."""
    return VoronoiCoordinator(VoronoiSettings(*args, **kwargs))


def _g(*xy: tuple[float, float]) -> np.ndarray:
    return np.array([[x, y, 0.25] for x, y in xy])


def test_registered_by_name():
    assert isinstance(make_coordinator("voronoi"), VoronoiCoordinator)


def test_settings_by_key_and_unknown_keys_refused():
    c = make_coordinator("voronoi", {"exclusive_m": "2.5", "keep_goals": "false"})
    assert c.exclusive_m == 2.5 and c.keep_goals is False
    with pytest.raises(KeyError, match="unknown setting 'nope'"):
        make_coordinator("voronoi", {"nope": "1"})


def test_each_robot_gets_the_nearest_goal_of_its_own_cell():
    c = _vc(min_goal_distance_m=0.0)
    goals = _g((1.0, 0.0), (3.0, 0.0), (9.0, 0.0), (6.5, 0.0))
    out = c.assign(goals, {"a": (0.0, 0.0), "b": (10.0, 0.0)})
    np.testing.assert_allclose(out["a"], goals[0])
    np.testing.assert_allclose(out["b"], goals[2])


def test_no_goals_or_no_robots():
    c = VoronoiCoordinator()
    assert c.assign(np.zeros((0, 3)), {"a": (0.0, 0.0)}) == {"a": None}
    assert c.assign(_g((1.0, 1.0)), {}) == {}


def test_a_robot_keeps_its_goal_while_it_is_still_a_candidate():
    c = _vc(min_goal_distance_m=0.0)
    goals = _g((2.0, 0.0), (5.0, 0.0))
    first = c.assign(goals, {"a": (0.0, 0.0)})
    np.testing.assert_allclose(first["a"], goals[0])
    # The robot has moved on; the other goal is now nearer, but its goal is still a candidate.
    moved = c.assign(goals, {"a": (4.4, 0.0)})
    np.testing.assert_allclose(moved["a"], goals[0])
    # Once that goal is gone it takes the nearest one.
    gone = c.assign(goals[1:], {"a": (4.4, 0.0)})
    np.testing.assert_allclose(gone["a"], goals[1])


def test_without_keep_goals_the_nearest_goal_wins_every_time():
    c = _vc(min_goal_distance_m=0.0, keep_goals=False)
    goals = _g((2.0, 0.0), (5.0, 0.0))
    c.assign(goals, {"a": (0.0, 0.0)})
    np.testing.assert_allclose(c.assign(goals, {"a": (4.4, 0.0)})["a"], goals[1])


def test_a_kept_goal_is_not_given_to_another_robot():
    c = _vc(min_goal_distance_m=0.0, fill_empty_cells=False)
    goals = _g((2.0, 0.0), (8.0, 0.0))
    c.assign(goals, {"a": (0.0, 0.0), "b": (10.0, 0.0)})
    # Robot b now stands right next to a's goal: by Voronoi it is in b's cell, but a keeps it.
    out = c.assign(goals, {"a": (0.0, 0.0), "b": (2.5, 0.0)})
    np.testing.assert_allclose(out["a"], goals[0])
    np.testing.assert_allclose(out["b"], goals[1])


def test_an_empty_cell_is_filled_with_the_nearest_unassigned_goal():
    goals = _g((1.5, 0.0), (2.0, 0.0), (2.5, 0.0))  # all in a's cell
    robots = {"a": (0.0, 0.0), "b": (10.0, 0.0)}
    out = _vc(min_goal_distance_m=0.0, exclusive_m=0.0).assign(goals, robots)
    np.testing.assert_allclose(out["a"], goals[0])
    np.testing.assert_allclose(out["b"], goals[2])
    idle = _vc(min_goal_distance_m=0.0, fill_empty_cells=False).assign(goals, robots)
    assert idle["b"] is None


def test_filling_skips_goals_next_to_another_robots_goal():
    goals = _g((1.5, 0.0), (2.0, 0.0), (4.0, 0.0))  # all in a's cell; the second is 0.5 m from a's goal
    robots = {"a": (0.0, 0.0), "b": (10.0, 0.0)}
    out = _vc(min_goal_distance_m=0.0, exclusive_m=1.0).assign(goals, robots)
    np.testing.assert_allclose(out["a"], goals[0])
    np.testing.assert_allclose(out["b"], goals[2])
    crowded = _vc(min_goal_distance_m=0.0, exclusive_m=1.0).assign(goals[:2], robots)
    assert crowded["b"] is None


def test_filling_never_duplicates_a_goal():
    goals = _g((1.0, 0.0))
    out = _vc(min_goal_distance_m=0.0).assign(goals, {"a": (0.0, 0.0), "b": (9.0, 0.0)})
    np.testing.assert_allclose(out["a"], goals[0])
    assert out["b"] is None


def test_goals_closer_than_min_goal_distance_rank_last():
    c = _vc(min_goal_distance_m=0.8)
    goals = _g((0.3, 0.0), (2.0, 0.0))
    np.testing.assert_allclose(c.assign(goals, {"a": (0.0, 0.0)})["a"], goals[1])
    # Only a near goal left: it is still given.
    only_near = _g((0.3, 0.0))
    out = _vc(0.8).assign(only_near, {"a": (0.0, 0.0)})
    np.testing.assert_allclose(out["a"], only_near[0])
    # And among near goals the nearest wins.
    near = _g((0.6, 0.0), (0.2, 0.0))
    np.testing.assert_allclose(_vc(0.8).assign(near, {"a": (0.0, 0.0)})["a"], near[1])


def test_a_kept_goal_another_robot_now_stands_on_is_given_up():
    """Office, 2 robots, seed 3, unknown poses: r1 chose the goal under r2 before r2 was placed and kept
    it."""
    c = _vc(min_goal_distance_m=0.8, others_clear_m=0.5)
    goals = _g((0.875, 0.125), (0.375, 1.125), (3.0, -1.0))
    first = c.assign(goals, {"r1": (0.0, 0.0)})  # r2 not placed yet: the floor under it is a goal
    np.testing.assert_allclose(first["r1"], goals[0])
    out = c.assign(goals, {"r1": (0.0, 0.0), "r2": (0.8, 0.0)})
    np.testing.assert_allclose(out["r1"], goals[1])
    assert out["r2"] is not None and not np.allclose(out["r2"], goals[0])
    # Off (the default), r1 keeps the goal under r2.
    off = _vc(min_goal_distance_m=0.8)
    off.assign(goals, {"r1": (0.0, 0.0)})
    np.testing.assert_allclose(off.assign(goals, {"r1": (0.0, 0.0), "r2": (0.8, 0.0)})["r1"], goals[0])


def test_no_robot_fills_in_with_a_goal_under_another_robot():
    goals = _g((5.2, 0.0), (5.0, 3.0))  # both in b's cell; the first is under b
    robots = {"a": (0.0, 0.0), "b": (5.0, 0.0)}
    out = _vc(min_goal_distance_m=0.0, exclusive_m=0.0, others_clear_m=0.5).assign(goals, robots)
    np.testing.assert_allclose(out["a"], goals[1])
    alone = _vc(min_goal_distance_m=0.0, others_clear_m=0.5).assign(goals[:1], robots)
    assert alone["a"] is None  # the only goal is under b: a is given none rather than that one
    np.testing.assert_allclose(alone["b"], goals[0])  # b itself may still take it
