"""MergedMapPlanning: with no viewpoint reachable at the full inflation margin, the search is made again at
the planner's narrow one (a robot's planner falls back to it too), so a room behind a narrow gap is not
taken for explored."""

from __future__ import annotations

import numpy as np

from shared.boundary import Boundary
from shared.coordination.goal_routes import GoalRoutes
from shared.coordination.merged_map_planning import MergedMapPlanning, MergedMapPlanningSettings
from shared.exploration.goal_set import GoalSet
from shared.geometry import Aabb, Pose2D
from shared.mapping.voxel_map import VoxelMap
from shared.planning.planning_module import PlanningSettings
from tests.shared.robot.map_builders import room_behind_a_gap

AREA = Aabb((0.0, -2.0, 0.0), (5.5, 2.0, 0.5))
ROBOT_XY = (0.6, 0.0)


def _find(vmap: VoxelMap, narrow_margin_m: float | None) -> tuple[MergedMapPlanning, int]:
    planning = MergedMapPlanning(MergedMapPlanningSettings(PlanningSettings(narrow_margin_m=narrow_margin_m)))
    vps = planning.find_viewpoints(vmap, Boundary(AREA, Pose2D()), GoalSet(0.15), [ROBOT_XY])
    return planning, len(vps)


def test_a_room_behind_a_gap_only_the_narrow_margin_passes_keeps_its_viewpoints():
    vmap = room_behind_a_gap(0.5)
    planning, found = _find(vmap, PlanningSettings().narrow_margin_m)
    assert found > 0 and planning.narrow_finds == 1
    assert (planning.viewpoints.xyz[:, 0] > 2.0).any()  # beyond the gap
    beyond = planning.viewpoints.xyz[:1, :2]
    assert np.isfinite(planning.travel_times(np.array([ROBOT_XY]), None, beyond, None)).all()  # narrow grid
    _, without = _find(vmap, None)  # no narrow margin: nothing reachable, the test can fail
    assert without == 0


def test_a_way_planned_on_the_narrow_search_s_grid_is_marked_narrow():
    planning, _ = _find(room_behind_a_gap(0.5), PlanningSettings().narrow_margin_m)
    routes = GoalRoutes()
    goal = planning.viewpoints.xyz[int(np.argmax(planning.viewpoints.xyz[:, 0]))]
    assert routes.route("r1", ROBOT_XY, goal, planning) is not None and routes.narrow("r1")
    wide, _ = _find(room_behind_a_gap(1.0), PlanningSettings().narrow_margin_m)
    assert routes.route("r2", ROBOT_XY, wide.viewpoints.xyz[0], wide) is not None and not routes.narrow("r2")


def test_a_wide_gap_needs_no_second_search():
    planning, found = _find(room_behind_a_gap(1.0), PlanningSettings().narrow_margin_m)
    assert found > 0 and planning.narrow_finds == 0
