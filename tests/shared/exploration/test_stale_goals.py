"""Stale candidate goals (stale_goals.py): a goal still a candidate stale_after_s after the sensor first
looked at it (in its field of view, in range, over known-free space) is dropped; being near is not enough
(issue 13)."""

from __future__ import annotations

import inspect
import math

import numpy as np
import pytest

from shared.exploration.goal_set import DropReason, GoalSet
from shared.exploration.stale_goals import (
    KEY_PER_M,
    StaleGoalFilter,
    StaleGoalSettings,
    _clear_lines,
    goals_in_view,
)
from shared.geometry import Pose2D
from shared.mapping import FREE
from shared.mapping.voxel_map import VoxelMap
from shared.sensor import SensorSpec

RES = 0.05
SENSOR = SensorSpec()
CLUSTER = (0.25, 0.25, 0.25)
GOAL = np.array([[1.225, 0.025, 0.125]])  # 1.17 m from the sensor of a robot at the origin facing +x
FACING = Pose2D(0.0, 0.0, 0.0)
AWAY = Pose2D(0.0, 0.0, math.pi / 2)  # the same place, looking 90 degrees off: near, not looking


def _free_map(x_end: float = 1.1) -> VoxelMap:
    """Known free from x = 0 to ``x_end`` (|y| <= 0.3 m, z 0 .. 0.5 m): max-range rays along +x."""
    vmap = VoxelMap(resolution_m=RES)
    for y in (np.arange(-6, 6) + 0.5) * RES:
        for z in (np.arange(0, 10) + 0.5) * RES:
            vmap.insert_scan(np.array([0.0, y, z]), np.zeros((0, 3)), np.array([[x_end, y, z]]))
    return vmap


def _in_view(goals, poses, vmap, near_m=1.5) -> list[bool]:
    return goals_in_view(np.asarray(goals, dtype=float), poses, vmap, SENSOR, near_m, CLUSTER).tolist()


def _unreachable() -> GoalSet:
    return GoalSet(0.01)


def test_settings_defaults_equal_the_filter_defaults():
    s = StaleGoalSettings()
    f = StaleGoalFilter()
    assert (f.near_m, f.stale_after_s) == (s.near_m, s.stale_after_s)
    params = inspect.signature(StaleGoalFilter).parameters
    assert params["near_m"].default == s.near_m
    assert params["stale_after_s"].default == s.stale_after_s


# -- goals_in_view -----------------------------------------------------------------------------------


def test_a_goal_ahead_over_free_space_is_in_view():
    assert _in_view(GOAL, [FACING], _free_map()) == [True]


def test_a_goal_beside_the_robot_is_not_in_view():
    """The doorway case: a robot right next to a goal but looking along the corridor does not see it."""
    assert _in_view(GOAL, [AWAY], _free_map()) == [False]
    assert _in_view(GOAL, [AWAY, FACING], _free_map()) == [True]  # any one pose looking counts


def test_a_line_of_sight_over_unknown_space_is_no_look():
    assert _in_view(GOAL, [FACING], VoxelMap(resolution_m=RES)) == [False]
    assert _in_view(GOAL, [FACING], _free_map(x_end=0.6)) == [False]  # known free only half the way


def test_a_line_of_sight_through_an_obstacle_is_no_look():
    vmap = _free_map()
    hit = np.array([[0.625, 0.025, 0.225]])  # on the line from the sensor (z 0.35) to the goal (z 0.125)
    for _ in range(3):
        vmap.insert_scan(np.array([0.0, 0.025, 0.225]), hit, np.zeros((0, 3)))
    assert _in_view(GOAL, [FACING], vmap) == [False]


def test_range_limits():
    vmap = _free_map(x_end=2.0)
    assert _in_view(GOAL, [FACING], vmap, near_m=1.0) == [False]  # beyond near_m
    too_close = np.array([[0.3, 0.025, 0.35]])  # 0.25 m from the sensor: under its minimum range
    assert _in_view(too_close, [FACING], vmap) == [False]
    far = np.array([[1.725, 0.025, 0.125]])
    assert _in_view(np.vstack([GOAL, far]), [FACING], vmap, near_m=1.5) == [True, False]


# -- StaleGoalFilter ---------------------------------------------------------------------------------


def test_a_goal_still_a_candidate_after_its_first_look_drops_as_observed_unexplorable():
    f = StaleGoalFilter(near_m=1.5, stale_after_s=1.0)
    vmap, unreachable = _free_map(), _unreachable()
    assert f.update(GOAL, [FACING], 100.0, unreachable, vmap) == 0  # the look: the frame is not yet mapped
    assert f.update(GOAL, [FACING], 100.5, unreachable, vmap) == 0  # 0.5 s after it
    assert len(unreachable) == 0
    assert f.update(GOAL, [AWAY], 101.0, unreachable, vmap) == 1  # 1 s after it, looking away or not
    assert unreachable.contains(GOAL[0])
    assert unreachable.dropped_counts() == {"unreachable": 0, "observed_unexplorable": 1, "other": 0}


def test_the_default_look_range_is_the_sensors_reach():
    assert StaleGoalSettings().near_m == SENSOR.max_range_m
    far = np.array([[2.725, 0.025, 0.125]])  # 2.67 m from the sensor, over free space
    f, vmap, unreachable = StaleGoalFilter(), _free_map(x_end=2.7), _unreachable()
    f.update(far, [FACING], 0.0, unreachable, vmap)
    assert f.was_seen(far[0])
    assert f.update(far, [FACING], StaleGoalSettings().stale_after_s, unreachable, vmap) == 1


def test_near_but_not_looking_never_drops():
    f = StaleGoalFilter(near_m=1.5, stale_after_s=1.0)
    vmap, unreachable = _free_map(), _unreachable()
    for t in np.arange(0.0, 100.0, 1.0):
        assert f.update(GOAL, [AWAY], float(t), unreachable, vmap) == 0
    assert len(unreachable) == 0 and not f.was_seen(GOAL[0])
    # Looking from now on: the wait starts at this look, not at the first call.
    assert f.update(GOAL, [FACING], 100.0, unreachable, vmap) == 0
    assert f.update(GOAL, [FACING], 100.9, unreachable, vmap) == 0
    assert f.update(GOAL, [FACING], 101.0, unreachable, vmap) == 1


def test_without_a_map_or_with_bare_positions_nothing_is_dropped():
    f = StaleGoalFilter(near_m=1.5, stale_after_s=1.0)
    vmap, unreachable = _free_map(), _unreachable()
    for t in (0.0, 10.0, 20.0):
        assert f.update(GOAL, [FACING], t, unreachable) == 0  # no map
        assert f.update(GOAL, [(0.0, 0.0)], t + 1.0, unreachable, vmap) == 0  # (x, y): no heading
    assert len(unreachable) == 0


def test_time_going_backwards_judges_nothing_and_keeps_the_clock():
    f = StaleGoalFilter(near_m=1.5, stale_after_s=1.5)
    vmap, unreachable = _free_map(), _unreachable()
    f.update(GOAL, [FACING], 10.0, unreachable, vmap)
    assert f.update(GOAL, [FACING], 0.0, unreachable, vmap) == 0  # a clockless caller (time 0)
    assert f.update(GOAL, [FACING], 11.0, unreachable, vmap) == 0  # 1 s after the look at 10 s
    assert f.update(GOAL, [FACING], 11.5, unreachable, vmap) == 1  # 1.5 s


def test_goals_match_across_calls_at_one_centimetre():
    assert KEY_PER_M == 100
    f = StaleGoalFilter(near_m=1.5, stale_after_s=2.0)
    vmap, unreachable = _free_map(), _unreachable()
    f.update(GOAL, [FACING], 0.0, unreachable, vmap)
    assert f.update(GOAL, [FACING], 1.0, unreachable, vmap) == 0
    assert f.update(GOAL + [0.004, -0.004, 0.0], [FACING], 2.0, unreachable, vmap) == 1
    assert f.update(GOAL + [0.02, 0.0, 0.0], [AWAY], 3.0, unreachable, vmap) == 0  # another goal


# -- GoalSet's drop counts ---------------------------------------------------------------------------


def test_goal_set_counts_each_added_goal_under_its_reason():
    s = GoalSet(0.1)
    assert s.add((0.0, 0.0, 0.0))  # default: unreachable
    assert not s.add((0.05, 0.0, 0.0))  # a match: not added, not counted
    assert s.add((1.0, 0.0, 0.0), DropReason.OBSERVED_UNEXPLORABLE)
    with s.dropping_as(DropReason.OTHER):
        assert s.add((2.0, 0.0, 0.0))
        assert s.add((3.0, 0.0, 0.0), DropReason.UNREACHABLE)  # an explicit reason wins
    assert s.add((4.0, 0.0, 0.0))  # the default is back after the block
    assert s.dropped_counts() == {"unreachable": 3, "observed_unexplorable": 1, "other": 1}


def test_dropping_as_restores_the_default_after_an_error():
    s = GoalSet(0.1)
    with pytest.raises(RuntimeError), s.dropping_as(DropReason.OTHER):
        raise RuntimeError("boom")
    s.add((0.0, 0.0))
    assert s.dropped_counts()["unreachable"] == 1


def _clear_line_one_by_one(origin, goal, half_box, step_m, vmap) -> bool:
    """The line test for one goal as first written: np.arange samples, one map lookup."""
    dist = float(np.linalg.norm(goal - origin))
    t = np.arange(step_m, dist, step_m) / dist
    pts = origin[None, :] + t[:, None] * (goal - origin)[None, :]
    pts = pts[np.any(np.abs(pts - goal[None, :]) > half_box[None, :], axis=1)]
    return bool(len(pts) == 0 or np.all(vmap.states_at(pts) == FREE))


def test_all_lines_at_once_equal_the_one_by_one_line_test():
    rng = np.random.default_rng(4)
    vmap = _free_map(2.0)
    walls = np.array([[1.5, 0.05, 0.3], [1.0, -0.1, 0.2]])
    vmap.insert_scan(np.array([0.0, 0.0, 0.3]), walls, np.zeros((0, 3)))
    origin = np.array([0.05, 0.0, 0.35])
    goals = rng.uniform([0.1, -0.4, 0.0], [2.5, 0.4, 0.6], size=(300, 3))
    goals[0] = origin + [0.01, 0.0, 0.0]  # shorter than one sample step: no sample, clear
    half_box, step_m = 0.5 * np.array(CLUSTER), RES / 2
    dist = np.linalg.norm(goals - origin, axis=1)
    got = _clear_lines(origin, goals, dist, half_box, step_m, vmap)
    want = [_clear_line_one_by_one(origin, g, half_box, step_m, vmap) for g in goals]
    assert got.tolist() == want
    assert 0 < sum(want) < len(want)
