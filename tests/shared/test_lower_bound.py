"""The lower bound's pure logic on toy geometry whose answers are known by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shared.lower_bound import (
    OCTILE_OVERESTIMATE,
    LowerBound,
    LowerBoundSettings,
    Motion,
    earliest_see_s,
    floor_distance_lb_m,
    layer_reach,
    obstacle_prisms,
    origin_distance_field,
)
from shared.sensor import SensorSpec
from shared.world import Box, Sphere

CELL = 0.05
SENSOR = SensorSpec()
FAST = Motion(1.0, 1e9, 1e9, 1e9)  # drive 1 m/s with no ramp, turn at once: times equal distances


def test_the_quantile_is_the_time_of_the_kth_earliest_voxel():
    b = LowerBound(np.array([0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0], dtype=np.float32))
    assert b.lower_bound_s(0.1) == 0.0
    assert b.lower_bound_s(0.95) == 9.0  # 95 % of 10 voxels is 9.5: the tenth must have been seen
    assert b.lower_bound_s(0.9) == 8.0
    assert b.lower_bound_s(1.0) == 9.0
    with pytest.raises(ValueError):
        b.lower_bound_s(0.0)


def test_floor_distance_never_exceeds_the_straight_line_in_the_open():
    free = np.ones((80, 40), dtype=bool)
    d = floor_distance_lb_m(free, CELL, [(0, 0)])
    ii, jj = np.mgrid[0:80, 0:40]
    euclid = np.hypot(ii, jj) * CELL
    assert np.all(d <= euclid + 1e-9)
    assert np.all(d >= euclid / OCTILE_OVERESTIMATE - 2 * math.sqrt(2) * CELL - 1e-9)


def test_floor_distance_goes_round_a_wall_but_no_longer_than_the_true_path():
    """A wall along y = 1 from x = 0 to 1.5; from (0.5, 0.5) to (0.5, 1.5) the shortest path passes
    the wall's end (1.5, 1): 2 * hypot(1, 0.5)."""
    free = np.ones((60, 60), dtype=bool)
    free[0:31, 19:21] = False  # the wall's cells: x < 1.55, 0.95 <= y < 1.05
    d = floor_distance_lb_m(free, CELL, [(10, 10)])
    true_m = 2 * math.hypot(1.55 - 0.525, 0.5)  # round the wall's corner cell
    assert d[10, 30] <= true_m
    assert d[10, 30] > 1.5  # far more than the straight 1 m through the wall


def test_the_origin_field_takes_the_least_distance_within_reach():
    d = np.full((11, 11), np.inf)
    d[5, 5] = 2.0
    f = origin_distance_field(d, CELL, 0.1)
    assert f[5, 7] == 2.0 and f[5, 8] == np.inf and f[6, 6] == 2.0


def test_obstacles_shrink_by_the_voxel_half_diagonal_and_spheres_only_where_their_chord_covers():
    box = obstacle_prisms([Box((0.0, 0.0, 0.5), (1.0, 0.1, 1.0))], [], 0.03, 1.0, 16)[0]
    assert np.allclose(np.abs(box.footprint).max(axis=0), [0.47, 0.02])
    assert obstacle_prisms([Box((0.0, 0.0, 0.5), (1.0, 0.05, 1.0))], [], 0.03, 1.0, 16) == []
    sphere = obstacle_prisms([Sphere((0.0, 0.0, 0.3), 0.3)], [(0.3, 0.35), (0.0, 0.6)], 0.0, 1.0, 16)
    assert len(sphere) == 1  # a ray from 0 to 0.6 m high may pass over or under the sphere
    assert np.hypot(*sphere[0].footprint[0]) == pytest.approx(math.sqrt(0.3**2 - 0.05**2))


def _one_column(prisms, origin, yaw=0.0, motion=FAST):
    """Return the earliest-see time of a voxel at (1.0, 1.0) at the sensor's height, for a floor raster
    of 2 x 2 m from (0, 0)."""
    s = LowerBoundSettings()
    h = SENSOR.mount_height_m
    layers = layer_reach(np.array([h - 0.025]), np.array([h + 0.025]), SENSOR, 0.036, s.range_slack_m)
    out = earliest_see_s(np.array([[1.0, 1.0]]), layers, prisms, origin[None], np.array([yaw]),
                         np.zeros(2), CELL, SENSOR, motion, 0.036, s)
    return float(out[0, 0])


def test_a_tall_wall_hides_the_voxel_from_the_places_behind_it():
    """Only places beyond a wall at x = 0.5 (x < 0.4, 0.5 < y < 1.5) are reachable, at distance 0: with
    the wall in between the voxel is hidden from all of them, without it it is seen at once. (Near the
    wall's ends the bound is generous: a sector holding a corner is hidden only beyond that corner.)"""
    origin = np.full((40, 40), np.inf)
    origin[:8, 10:30] = 0.0
    assert _one_column([], origin) == 0.0
    wall = obstacle_prisms([Box((0.5, 1.0, 0.5), (0.1, 2.2, 1.0))], [], 0.036, 1.0, 16)
    assert _one_column(wall, origin) == np.inf
    low = obstacle_prisms([Box((0.5, 1.0, 0.15), (0.1, 2.2, 0.3))], [], 0.036, 1.0, 16)
    assert _one_column(low, origin) == 0.0  # the ray may pass over a wall lower than the sensor


def test_out_of_range_places_do_not_see_and_facing_away_costs_the_turn():
    origin = np.full((40, 40), np.inf)
    origin[0, 20] = 0.0  # 0.975 m west of the voxel
    facing = _one_column([], origin, yaw=0.0)
    assert facing == 0.0
    turned = _one_column([], origin, yaw=math.pi, motion=Motion(1.0, 1e9, 1.0, 1e9))
    assert turned == pytest.approx(math.pi - math.radians(SENSOR.hfov_deg) / 2, abs=0.15)
    assert turned <= math.pi - math.radians(SENSOR.hfov_deg) / 2
