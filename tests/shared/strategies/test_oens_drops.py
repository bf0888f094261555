"""oens's drop rule (issue 13): a goal reached and scanned a full circle there and still unexplored was
looked at from its own viewpoint and is dropped (observed-unexplorable); one explored meanwhile is not
counted; driving past without looking drops nothing."""

from __future__ import annotations

import math

import numpy as np

from shared.boundary import Boundary
from shared.exploration.goal_set import GoalSet
from shared.geometry import Aabb, Pose2D
from shared.mapping.voxel_map import VoxelMap
from shared.strategies.base import ExplorationContext
from shared.strategies.oens import Oens

RES = 0.05


def _map() -> VoxelMap:
    """Known free for x in [0, 1.5) (|y| < 1 m, z 0 .. 0.5 m); unknown beyond: a frontier at x = 1.5 m."""
    vmap = VoxelMap(resolution_m=RES)
    for y in (np.arange(-20, 20) + 0.5) * RES:
        for z in (np.arange(0, 10) + 0.5) * RES:
            vmap.insert_scan(np.array([0.0, y, z]), np.zeros((0, 3)), np.array([[1.525, y, z]]))
    return vmap


def _ctx(vmap: VoxelMap, pose: Pose2D, unreachable: GoalSet, now_s: float = 0.0) -> ExplorationContext:
    boundary = Boundary(Aabb((-0.5, -1.0, 0.0), (3.0, 1.0, 0.5)), Pose2D())
    return ExplorationContext(vmap, pose, boundary, unreachable, now_s, np.random.default_rng(0))


def _frontier_goal(oens: Oens, vmap: VoxelMap) -> np.ndarray:
    goals = oens._goals(_ctx(vmap, Pose2D(), GoalSet(0.15)))
    goals = goals[goals[:, 0] > 1.4]  # on the frontier ahead (not the unknown behind the scans' origin)
    assert len(goals) > 0
    return goals[np.argmin(np.abs(goals[:, 1]) + np.abs(goals[:, 2] - 0.125))]


def test_a_goal_reached_and_scanned_and_still_unexplored_goes_as_observed_unexplorable():
    oens, vmap, unreachable = Oens(), _map(), GoalSet(0.15)
    goal = _frontier_goal(oens, vmap)
    on_it = Pose2D(float(goal[0]), float(goal[1]), 0.0)  # the arrival scan turned a full circle here
    oens.on_finished(goal, _ctx(vmap, on_it, unreachable))
    assert unreachable.contains(goal)
    assert unreachable.dropped_counts() == {"unreachable": 0, "observed_unexplorable": 1, "other": 0}


def test_a_reached_goal_explored_meanwhile_is_not_dropped():
    oens, vmap, unreachable = Oens(), _map(), GoalSet(0.15)
    goal = _frontier_goal(oens, vmap)
    for y in (np.arange(-20, 20) + 0.5) * RES:  # the scan saw on to x = 3 m: the frontier moved away
        for z in (np.arange(0, 10) + 0.5) * RES:
            vmap.insert_scan(np.array([0.0, y, z]), np.zeros((0, 3)), np.array([[2.975, y, z]]))
    oens.on_finished(goal, _ctx(vmap, Pose2D(float(goal[0]), float(goal[1]), 0.0), unreachable))
    assert len(unreachable) == 0


def test_a_goal_the_sensor_looked_at_goes_at_the_first_visit_as_observed_unexplorable():
    oens, vmap, unreachable = Oens(), _map(), GoalSet(0.15)
    goal = _frontier_goal(oens, vmap)
    looking = Pose2D(float(goal[0]) - 1.0, float(goal[1]), 0.0)  # 1 m before it, facing it
    assert oens.still_useful(goal, _ctx(vmap, looking, unreachable, now_s=1.0))  # the approach looks at it
    oens.on_finished(goal, _ctx(vmap, Pose2D(float(goal[0]), float(goal[1]), math.pi), unreachable))
    assert unreachable.contains(goal)
    assert unreachable.dropped_counts()["observed_unexplorable"] == 1


def test_driving_past_without_looking_drops_nothing():
    oens, vmap, unreachable = Oens(), _map(), GoalSet(0.15)
    goal = _frontier_goal(oens, vmap)
    beside = Pose2D(float(goal[0]) - 0.6, float(goal[1]), math.pi / 2)  # 0.6 m away, looking sideways
    for t in range(60):
        oens.candidates(_ctx(vmap, beside, unreachable, now_s=float(t)))
    assert len(unreachable) == 0
