"""Stale candidate goals (stale_goals.py): time with a robot near accumulates; at the limit, unreachable."""

from __future__ import annotations

import inspect

import numpy as np
import pytest

from shared.exploration.goal_set import GoalSet
from shared.exploration.stale_goals import KEY_PER_M, StaleGoalFilter, StaleGoalSettings

GOAL = np.array([[1.0, 2.0, 0.3]])
NEAR = [(1.5, 2.0)]  # 0.5 m away
FAR = [(10.0, 10.0)]


def _unreachable() -> GoalSet:
    return GoalSet(0.01)


def test_settings_defaults_equal_the_filter_defaults():
    s = StaleGoalSettings()
    f = StaleGoalFilter()
    assert (f.near_m, f.stale_after_s) == (s.near_m, s.stale_after_s)
    params = inspect.signature(StaleGoalFilter).parameters
    assert params["near_m"].default == s.near_m
    assert params["stale_after_s"].default == s.stale_after_s
    assert (s.near_m, s.stale_after_s) == (1.5, 20.0)


def test_first_call_accounts_no_time():
    f = StaleGoalFilter(near_m=1.0, stale_after_s=5.0)
    unreachable = _unreachable()
    assert f.update(GOAL, NEAR, 100.0, unreachable) == 0  # 100 s since the epoch do not count
    assert f.update(GOAL, NEAR, 104.0, unreachable) == 0  # 4 s
    assert len(unreachable) == 0
    assert f.update(GOAL, NEAR, 105.0, unreachable) == 1  # 5 s >= 5 s
    assert unreachable.contains(GOAL[0])


def test_marks_once_accumulated_time_reaches_the_limit_exactly():
    f = StaleGoalFilter(near_m=1.0, stale_after_s=2.0)
    unreachable = _unreachable()
    f.update(GOAL, NEAR, 0.0, unreachable)
    assert f.update(GOAL, NEAR, 1.0, unreachable) == 0
    assert f.update(GOAL, NEAR, 2.0, unreachable) == 1
    np.testing.assert_allclose(unreachable.to_list(), GOAL)


def test_far_robot_accumulates_nothing():
    f = StaleGoalFilter(near_m=1.0, stale_after_s=5.0)
    unreachable = _unreachable()
    for t in (0.0, 10.0, 20.0, 30.0):
        assert f.update(GOAL, FAR, t, unreachable) == 0
    # Near from now on: only the time since the last call counts.
    assert f.update(GOAL, NEAR, 34.0, unreachable) == 0
    assert f.update(GOAL, NEAR, 35.0, unreachable) == 1


def test_time_accumulates_only_while_near():
    f = StaleGoalFilter(near_m=1.0, stale_after_s=3.0)
    unreachable = _unreachable()
    f.update(GOAL, NEAR, 0.0, unreachable)
    assert f.update(GOAL, NEAR, 2.0, unreachable) == 0  # 2 s
    assert f.update(GOAL, FAR, 100.0, unreachable) == 0  # away: 98 s do not count
    assert f.update(GOAL, NEAR, 100.5, unreachable) == 0  # 2.5 s
    assert f.update(GOAL, NEAR, 101.0, unreachable) == 1  # 3 s


def test_near_is_inclusive_and_planar():
    f = StaleGoalFilter(near_m=1.5, stale_after_s=1.0)
    goals = np.array([[0.0, 0.0, 5.0], [0.0, 3.0, 0.0]])
    unreachable = _unreachable()
    f.update(goals, [(1.5, 0.0)], 0.0, unreachable)
    assert f.update(goals, [(1.5, 0.0)], 1.0, unreachable) == 1  # exactly 1.5 m away in the plane; z ignored
    assert unreachable.contains(goals[0]) and not unreachable.contains(goals[1])


def test_nearest_of_several_robots_counts():
    f = StaleGoalFilter(near_m=1.0, stale_after_s=1.0)
    goals = np.array([[0.0, 0.0, 0.0], [5.0, 0.0, 0.0], [20.0, 0.0, 0.0]])
    unreachable = _unreachable()
    robots = [(9.0, 9.0), (0.5, 0.0), (5.0, 0.9)]
    f.update(goals, robots, 0.0, unreachable)
    assert f.update(goals, robots, 1.0, unreachable) == 2
    assert unreachable.contains(goals[0]) and unreachable.contains(goals[1])
    assert not unreachable.contains(goals[2])


def test_returns_how_many_were_newly_marked():
    f = StaleGoalFilter(near_m=2.0, stale_after_s=1.0)
    goals = np.array([[0.0, 0.0, 0.0], [0.5, 0.0, 0.0], [1.0, 0.0, 0.0]])
    unreachable = _unreachable()
    unreachable.add(goals[2])  # already unreachable: not counted again
    f.update(goals, [(0.0, 0.0)], 0.0, unreachable)
    assert f.update(goals, [(0.0, 0.0)], 1.0, unreachable) == 2
    assert len(unreachable) == 3
    assert f.update(goals, [(0.0, 0.0)], 2.0, unreachable) == 0  # all held already


def test_goals_match_across_calls_at_one_centimetre():
    assert KEY_PER_M == 100
    f = StaleGoalFilter(near_m=1.0, stale_after_s=2.0)
    unreachable = _unreachable()
    f.update(np.array([[1.0, 2.0, 0.3]]), NEAR, 0.0, unreachable)
    assert f.update(np.array([[1.0, 2.0, 0.3]]), NEAR, 1.0, unreachable) == 0
    # Moved by 4 mm: the same goal on the 1 cm lattice, so its second second counts.
    assert f.update(np.array([[1.004, 1.996, 0.3]]), NEAR, 2.0, unreachable) == 1


def test_a_goal_moved_by_more_than_a_centimetre_starts_afresh():
    f = StaleGoalFilter(near_m=1.0, stale_after_s=2.0)
    unreachable = _unreachable()
    f.update(np.array([[1.0, 2.0, 0.3]]), NEAR, 0.0, unreachable)
    assert f.update(np.array([[1.0, 2.0, 0.3]]), NEAR, 1.0, unreachable) == 0
    assert f.update(np.array([[1.02, 2.0, 0.3]]), NEAR, 2.0, unreachable) == 0  # a new key: 1 s
    assert f.update(np.array([[1.0, 2.0, 0.32]]), NEAR, 3.0, unreachable) == 0  # z is in the key too


def test_time_going_backwards_accounts_nothing():
    f = StaleGoalFilter(near_m=1.0, stale_after_s=2.0)
    unreachable = _unreachable()
    f.update(GOAL, NEAR, 10.0, unreachable)
    assert f.update(GOAL, NEAR, 5.0, unreachable) == 0  # backwards: 0 s
    assert f.update(GOAL, NEAR, 6.5, unreachable) == 0  # 1.5 s since 5.0
    assert f.update(GOAL, NEAR, 7.0, unreachable) == 1  # 2 s


def test_calls_without_goals_or_robots_still_advance_the_clock():
    f = StaleGoalFilter(near_m=1.0, stale_after_s=2.0)
    unreachable = _unreachable()
    f.update(GOAL, NEAR, 0.0, unreachable)
    assert f.update(np.zeros((0, 3)), NEAR, 10.0, unreachable) == 0
    assert f.update(GOAL, [], 20.0, unreachable) == 0
    assert f.update(GOAL, NEAR, 21.0, unreachable) == 0  # 1 s since the last call, not 21 s
    assert f.update(GOAL, NEAR, 22.0, unreachable) == 1


@pytest.mark.parametrize("stale_after_s", [0.5, 3.0])
def test_marked_goal_is_the_goal_itself(stale_after_s):
    f = StaleGoalFilter(near_m=1.0, stale_after_s=stale_after_s)
    goals = np.array([[1.0, 2.0, 0.3], [8.0, 8.0, 0.3]])
    unreachable = _unreachable()
    f.update(goals, NEAR, 0.0, unreachable)
    f.update(goals, NEAR, 3.0, unreachable)
    assert unreachable.to_list() == [[1.0, 2.0, 0.3]]
