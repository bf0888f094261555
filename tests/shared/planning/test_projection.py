"""Algorithm 5's 2D projection: the grid's extent, the band, the memory and swept overlays, keep-out."""

from __future__ import annotations

import numpy as np
import pytest

from shared.boundary import Boundary
from shared.geometry import Aabb
from shared.mapping import FREE, OCCUPIED, UNKNOWN
from shared.mapping.voxel_map import VoxelMap
from shared.planning.projection import planning_extent, project_band
from shared.robot.obstacle_memory import ObstacleMemory
from shared.robot.safety import SweptArea
from tests.shared.robot.map_builders import BAND_M, RES, free_box, wall_x

AREA = Boundary(Aabb((0.0, 0.0, 0.0), (2.0, 1.0, 0.5)))
MARGIN_M = 0.6


def test_the_extent_is_the_area_grown_by_the_margin_and_holds_the_extra_points():
    lo, hi = planning_extent(AREA, [], MARGIN_M)
    assert lo == pytest.approx([-0.6, -0.6]) and hi == pytest.approx([2.6, 1.6])
    lo, hi = planning_extent(AREA, [(5.0, 0.5), (1.0, -3.0)], MARGIN_M)
    assert lo == pytest.approx([-0.6, -3.6]) and hi == pytest.approx([5.6, 1.6])


def test_walls_in_the_band_are_occupied_and_seen_floor_free():
    vmap = VoxelMap(RES)
    free_box(vmap, 0.0, 2.0, 0.0, 1.0)
    wall_x(vmap, 1.52, 0.0, 1.0, from_x=0.0)
    g = project_band(vmap, AREA, [], BAND_M, MARGIN_M)
    assert g.cells[g.world_to_cell(1.52, 0.5)] == OCCUPIED
    assert g.cells[g.world_to_cell(0.5, 0.5)] == FREE
    assert g.cells[g.world_to_cell(-0.3, 0.5)] == UNKNOWN


def test_a_wall_above_the_band_is_no_obstacle():
    vmap = VoxelMap(RES)
    free_box(vmap, 0.0, 2.0, 0.0, 1.0)
    wall_x(vmap, 1.52, 0.0, 1.0, from_x=0.0, z0=0.7, z1=1.0)  # a shelf the robot drives under
    g = project_band(vmap, AREA, [], BAND_M, MARGIN_M)
    assert g.cells[g.world_to_cell(1.52, 0.5)] == FREE


def test_memory_marks_obstacles_and_swept_floor_is_free():
    memory, swept = ObstacleMemory(RES, *BAND_M), SweptArea(RES, 0.18)
    for _ in range(memory.min_hits):
        memory.add_hits(np.array([[1.02, 0.52, 0.3]]))
    swept.add(0.5, 0.5)
    g = project_band(VoxelMap(RES), AREA, [], BAND_M, MARGIN_M, memory, swept)
    assert g.cells[g.world_to_cell(1.02, 0.52)] == OCCUPIED
    assert g.cells[g.world_to_cell(0.5, 0.5)] == FREE
    assert g.cells[g.world_to_cell(1.5, 0.5)] == UNKNOWN


def test_unknown_cells_outside_the_area_are_kept_out_of():
    vmap = VoxelMap(RES)
    free_box(vmap, -0.5, 2.0, 0.0, 1.0)  # seen free a little way outside the area, too
    g = project_band(vmap, AREA, [], BAND_M, MARGIN_M)
    assert g.keep_out[g.world_to_cell(2.3, 0.5)]  # outside, unknown
    assert not g.keep_out[g.world_to_cell(-0.3, 0.5)]  # outside, but seen free
    assert not g.keep_out[g.world_to_cell(1.0, 0.5)]  # inside
