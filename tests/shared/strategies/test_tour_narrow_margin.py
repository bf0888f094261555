"""A `tour` robot alone plans again at the planner's narrow margin when nothing is planned at the full one,
as the server does for a fleet: a room behind a gap only the narrow margin opens is not taken for
explored."""

from __future__ import annotations

import numpy as np

from shared.boundary import Boundary
from shared.exploration.goal_set import GoalSet
from shared.geometry import Aabb, Pose2D
from shared.planning.planning_module import PlanningModule, PlanningSettings
from shared.robot.map_planner import MapPlanner
from shared.robot.obstacle_memory import ObstacleMemory
from shared.robot.safety import SweptArea
from shared.strategies.base import ExplorationContext
from shared.strategies.tour import Tour
from tests.shared.robot.map_builders import BAND_M, RADIUS_M, RES, room_behind_a_gap

AREA = Aabb((0.0, -2.0, 0.0), (5.5, 2.0, 0.5))
POSE = Pose2D(0.6, 0.0, 0.0)


def _context(gap_m: float, planner: PlanningModule | None = None) -> ExplorationContext:
    vmap = room_behind_a_gap(gap_m)
    boundary = Boundary(AREA, Pose2D())
    plan_grid = None
    if planner is not None:  # the robot's own maps, as its pursuit asks them (GoalPursuit.context)
        maps = MapPlanner(planner, vmap, ObstacleMemory(RES, *BAND_M), SweptArea(RES, RADIUS_M), boundary)

        def plan_grid(narrow: bool = False):
            grid = maps.grid([(POSE.x, POSE.y)])
            return grid, maps.blocked(grid, [], narrow)

    return ExplorationContext(vmap, POSE, boundary, GoalSet(0.15), 0.0, np.random.default_rng(0), plan_grid)


def test_a_room_behind_a_gap_only_the_narrow_margin_opens_is_still_a_goal():
    tour = Tour()
    goals = tour.candidates(_context(0.5))
    assert len(goals) > 0 and tour.narrow and tour.narrow_rounds == 1
    assert goals[0][0] > 2.0 - 0.5  # at the gap or beyond it, in reach of the room
    assert tour.goal_yaw(goals[0]) is not None


def test_without_a_narrow_margin_the_same_room_is_taken_for_explored():
    tour = Tour(planning=PlanningSettings(narrow_margin_m=None))
    assert len(tour.candidates(_context(0.5))) == 0 and tour.narrow_rounds == 0


def test_the_robot_planner_grid_is_asked_at_the_narrow_margin():
    planner = PlanningModule(PlanningSettings())
    tour = Tour()
    assert len(tour.candidates(_context(0.5, planner))) > 0 and tour.narrow


def test_a_wide_gap_is_planned_at_the_full_margin():
    tour = Tour()
    assert len(tour.candidates(_context(1.0))) > 0 and not tour.narrow and tour.narrow_rounds == 0
