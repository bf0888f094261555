"""Right of way: who yields, and where to (hand-made grids)."""

from __future__ import annotations

import numpy as np
import pytest

from shared.mapping import FREE, OCCUPIED
from shared.planning.grid import OccupancyGrid2D, blocked_mask
from shared.planning.planning_module import mark_discs
from shared.robot.right_of_way import RightOfWaySettings, must_yield, polyline_points, yield_spot

RES = 0.05
ROW = RightOfWaySettings()


def test_only_the_robot_waited_on_yields():
    assert must_yield("r2", "", "r1", "r2")
    assert not must_yield("r2", "", "r1", "")
    assert not must_yield("r2", "", "r1", "r3")


def test_in_a_mutual_wait_the_first_name_keeps_the_right_of_way():
    assert must_yield("r2", "r1", "r1", "r2")
    assert not must_yield("r1", "r2", "r2", "r1")


def test_in_a_mutual_wait_a_robot_without_a_goal_keeps_the_right_of_way():
    assert must_yield("r1", "r2", "r2", "r1", me_has_goal=True, other_has_goal=False)
    assert not must_yield("r2", "r1", "r1", "r2", me_has_goal=False, other_has_goal=True)
    assert not must_yield("r1", "r2", "r2", "r1", me_has_goal=False, other_has_goal=False)  # names decide


def test_a_robot_with_the_right_of_way_still_yields_when_it_waits_on_someone_else():
    assert must_yield("r1", "r3", "r2", "r1")


def test_polyline_points_are_evenly_spaced_and_stop_at_the_horizon():
    pts = polyline_points([(0.0, 0.0), (1.0, 0.0), (1.0, 5.0)], 0.1, 2.0)
    assert pts[0] == pytest.approx([0.0, 0.0])
    assert pts[-1] == pytest.approx([1.0, 1.0])
    steps = np.hypot(*np.diff(pts, axis=0).T)
    assert steps.max() <= 0.1 + 1e-9


def corridor_grid(width_m: float, alcove: tuple[float, float] | None = None) -> OccupancyGrid2D:
    """A corridor along x from 0 to 8 m, ``width_m`` wide, walls around it; an optional alcove (x0, x1)
    of 1 m depth in the north wall."""
    nx, ny = int(8.0 / RES), int(4.0 / RES)
    cells = np.full((nx, ny), OCCUPIED, dtype=np.int8)
    y0, y1 = 2.0 - width_m / 2, 2.0 + width_m / 2
    cells[2:-2, int(y0 / RES) : int(y1 / RES)] = FREE
    if alcove is not None:
        cells[int(alcove[0] / RES) : int(alcove[1] / RES), int(y1 / RES) : int((y1 + 1.0) / RES)] = FREE
    return OccupancyGrid2D(cells, (0.0, 0.0), RES)


def _blocked(grid: OccupancyGrid2D, robots=()) -> np.ndarray:
    """The planner's mask: walls inflated, other robots' discs added."""
    return mark_discs(blocked_mask(grid, 0.28, unknown_is_free=True), grid, list(robots), 0.58)


def _head_on(grid: OccupancyGrid2D, me=(4.0, 2.0), other=(3.0, 2.0)):
    path = polyline_points([other, (7.5, 2.0)], RES, ROW.path_horizon_m)
    return yield_spot(grid, _blocked(grid, [other]), me, other, path, ROW), path


def test_in_a_wide_corridor_the_yielding_robot_steps_aside():
    grid = corridor_grid(1.5)
    spot, path = _head_on(grid)
    assert spot is not None
    assert abs(spot[1] - 2.0) >= ROW.clear_of_path_m - RES
    assert not _blocked(grid)[grid.world_to_cell(*spot)]
    assert np.hypot(spot[0] - 4.0, spot[1] - 2.0) < 1.0


def test_in_a_narrow_corridor_it_backs_into_an_alcove():
    grid = corridor_grid(0.9, alcove=(5.0, 6.0))
    spot, path = _head_on(grid)
    assert spot is not None
    assert 5.0 <= spot[0] <= 6.0 and spot[1] > 2.45
    assert np.hypot(*(path - np.asarray(spot)).T).min() >= ROW.clear_of_path_m


def test_no_spot_when_the_corridor_offers_no_room():
    spot, _ = _head_on(corridor_grid(0.9))
    assert spot is None


def test_a_spot_behind_the_other_robot_is_not_offered():
    """The way past the waiting robot is through it: only the far side counts as reachable."""
    grid = corridor_grid(0.9, alcove=(1.5, 2.5))  # the only alcove lies behind the other robot
    assert _head_on(grid)[0] is None
    assert _head_on(grid, me=(1.0, 2.0), other=(4.0, 2.0))[0] is not None  # from this side it is in reach
