"""The lower bound on toy worlds whose earliest-see times are known by hand: a straight corridor, a robot
that must turn round, a wall that hides what is behind it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shared.geometry import Aabb
from shared.world import Arena, Box, World
from sim.lower_bound import SIM, BoundInputs, cache_path, cached_lower_bound, earliest_see_times, lower_bound
from sim.truth import TruthSettings, cached_explorable_volume

SPEED, ACCEL = SIM.max_speed_mps, SIM.max_accel_mps2
YAW_RATE, YAW_ACCEL = SIM.max_yaw_rate_radps, SIM.max_yaw_accel_radps2
RANGE = TruthSettings().sensor.max_range_m
MOUNT = TruthSettings().sensor.mount_forward_m
HALF_HFOV = math.radians(TruthSettings().sensor.hfov_deg) / 2


@pytest.fixture(autouse=True)
def _private_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("OCTOFLEET_CACHE", str(tmp_path))


def _ramp(x: float, top: float, accel: float) -> float:
    """The least time to cover x from rest (the kernel's formula, written again)."""
    return x / top + top / (2 * accel) if x >= top * top / (2 * accel) else math.sqrt(2 * x / accel)


def _corridor(length_m: float, start: tuple, obstacles=(), width_m: float = 1.0) -> World:
    """A corridor along x, scored in one band at the sensor's height."""
    return World(
        name="corridor",
        description="",
        arena=Arena((0.0, 0.0), (length_m, width_m)),
        evaluation=Aabb((0.0, 0.0, 0.3), (length_m, width_m, 0.4)),
        obstacles=tuple(obstacles),
        starts=(start,),
    )


def _times(world: World) -> tuple[np.ndarray, tuple[int, int, int], float]:
    vol = cached_explorable_volume(world, TruthSettings())
    return earliest_see_times(world, BoundInputs(), vol), vol.lo_index, vol.resolution_m


def _column(lo, res, x: float, y: float) -> tuple[int, int]:
    return int(math.floor(x / res)) - lo[0], int(math.floor(y / res)) - lo[1]


def test_the_far_end_of_a_corridor_is_seen_no_sooner_than_length_less_range_over_speed():
    """The far end's earliest-see time is (length - start - mount - range) / speed (+ the ramp from rest);
    the bound is at most that, and not much less."""
    length = 7.0
    times, lo, res = _times(_corridor(length, (0.5, 0.5, 0.0)))
    i, j = _column(lo, res, length - res / 2, 0.5)
    far = np.nanmin(np.where(np.isfinite(times[i, j]), times[i, j], np.nan))
    drive_m = (length - res) - RANGE - MOUNT - 0.5  # the voxel's near face within range of the sensor
    by_hand = _ramp(drive_m, SPEED, ACCEL)
    assert far <= by_hand
    assert far >= 0.85 * by_hand  # the generous sampling and grid metric lose little on a straight path


def test_a_robot_must_turn_round_to_see_behind_it():
    """A voxel 1 m behind the start in a corridor too narrow to step aside: the time to turn until it
    enters the field of view (in a wider one, driving aside while turning is quicker, and the bound knows)."""
    times, lo, res = _times(_corridor(3.0, (2.0, 0.25, 0.0), width_m=0.5))
    i, j = _column(lo, res, 1.0, 0.25)
    behind = float(np.min(times[i, j]))
    by_hand = _ramp(math.pi - HALF_HFOV, YAW_RATE, YAW_ACCEL)
    assert behind <= by_hand
    # Not much less: the sampling lets the sensor stand up to ~0.2 m off the floor it can reach (see
    # docs/lower-bound.md), so a place beside the voxel, where a smaller turn suffices, is nearly free.
    assert behind >= 0.65 * by_hand
    ahead = float(np.min(times[_column(lo, res, 2.9, 0.25)]))
    assert ahead == 0.0  # in view from the start


def test_a_wall_hides_what_is_behind_it_until_the_robot_can_look_round_it():
    """A full-height wall across the corridor with no gap at x in [3, 3.1] except beyond y = 0.6: the
    voxels just behind the wall at the far side (y ~ 0.1) are hidden from the start, so seeing them
    takes at least the drive to where the gap opens the view; without the wall they are in view at once."""
    wall = Box((3.05, 0.3, 0.5), (0.1, 0.6, 1.0))
    open_times, lo, res = _times(_corridor(4.5, (1.0, 0.25, 0.0)))
    walled, lo2, _ = _times(_corridor(4.5, (1.0, 0.25, 0.0), [wall]))
    i, j = _column(lo, res, 3.4, 0.1)
    assert float(np.min(open_times[i, j])) < 0.5
    hidden = float(np.min(walled[_column(lo2, res, 3.4, 0.1)]))
    assert hidden > 1.0  # the robot has to move before it can see past the wall's end


def test_lower_bound_quantiles_rise_and_the_cache_returns_them(tmp_path):
    world = _corridor(3.0, (0.5, 0.5, 0.0))
    bound = lower_bound(world)
    assert bound.unwitnessed == 0
    assert 0.0 <= bound.lower_bound_s(0.5) <= bound.lower_bound_s(0.95) <= bound.lower_bound_s(1.0)
    assert not cache_path(world, BoundInputs()).exists()
    first = cached_lower_bound(world)
    assert cache_path(world, BoundInputs()).exists()
    again = cached_lower_bound(world)
    np.testing.assert_array_equal(first.times_s, again.times_s)
    assert again.lower_bound_s(0.95) == pytest.approx(bound.lower_bound_s(0.95))
