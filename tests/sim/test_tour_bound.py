"""The tour bound on toy worlds: tighter than the earliest-see quantile where the robot must go two ways,
never above a path that sees everything, and its seeing sets hold every pose that really sees their voxel."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shared.geometry import Aabb
from shared.lower_bound import ramp_time_s
from shared.world import Arena, Box, World
from sim.lower_bound import SIM, BoundInputs, cached_lower_bound, lower_bound, tour_bound_of
from sim.truth import TruthSettings, cached_explorable_volume, reachable_floor
from sim.world_knowledge import TrueWorldKnowledge

RANGE = TruthSettings().sensor.max_range_m
MOUNT = TruthSettings().sensor.mount_forward_m


@pytest.fixture(autouse=True)
def _private_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("OCTOFLEET_CACHE", str(tmp_path))


def _world(name: str, size: tuple[float, float], start: tuple, obstacles=()) -> World:
    """A walled floor scored in one band at the sensor's height."""
    return World(
        name=name,
        description="",
        arena=Arena((0.0, 0.0), size),
        evaluation=Aabb((0.0, 0.0, 0.3), (size[0], size[1], 0.4)),
        obstacles=tuple(obstacles),
        starts=(start,),
    )


def test_a_robot_in_the_middle_of_a_corridor_must_go_both_ways():
    """From the middle of a 12 m corridor the robot sees neither end: each end's voxels are seen only from
    within about the range of it, so seeing both takes a drive to one end and back past the start. The
    tour bound (the drive to the nearer end's set, and to the other's) is above the earliest-see quantile
    (the drive to one end only), and below the shortest drive that sees both ends."""
    world = _world("corridor-12", (12.0, 1.0), (6.0, 0.5, 0.0))
    tour = tour_bound_of(world, BoundInputs())
    quantile_s = float(lower_bound(world).times_s[-1])
    assert len(tour.sets) >= 2
    assert tour.time_s > 1.3 * quantile_s
    assert tour.longest_path_m > 1.4 * tour.spanning_tree_m  # one robot pays for the way back
    # The sensor must come within the range of each end's first voxel: the centre within RANGE + MOUNT.
    one_way_m = 6.0 - (RANGE + MOUNT + 0.05)
    assert tour.time_s <= ramp_time_s(3.0 * one_way_m, SIM.max_speed_mps, SIM.max_accel_mps2)


def test_two_robots_share_the_tour():
    world = World(
        name="corridor-12-two", description="", arena=Arena((0.0, 0.0), (12.0, 1.0)),
        evaluation=Aabb((0.0, 0.0, 0.3), (12.0, 1.0, 0.4)), obstacles=(),
        starts=((6.0, 0.3, 0.0), (6.0, 0.7, math.pi)),
    )
    one, two = tour_bound_of(world, BoundInputs(robots=1)), tour_bound_of(world, BoundInputs(robots=2))
    assert two.spanning_tree_m == pytest.approx(one.spanning_tree_m, abs=0.2)
    assert two.time_s < one.time_s


def test_every_pose_that_sees_a_chosen_voxel_stands_in_its_seeing_set():
    """Brute force: noise-free frames from a lattice of poses on the true floor, 8 yaws each; a pose whose
    frame observes a chosen voxel must have its centre in that voxel's set."""
    wall = Box((5.0, 1.1, 0.5), (0.1, 2.2, 1.0))  # two rooms, a 0.8 m doorway at the top
    crate = Box((8.0, 0.8, 0.25), (0.5, 0.5, 0.5))
    world = _world("two-rooms", (10.0, 3.0), (2.5, 1.5, 0.0), [wall, crate])
    tour = tour_bound_of(world, BoundInputs())
    assert len(tour.sets) >= 2
    floor, corner = reachable_floor(world, TruthSettings())
    cell = TruthSettings().floor_cell_m
    ii, jj = np.nonzero(floor)
    keep = (ii % 4 == 2) & (jj % 4 == 2)  # every 0.2 m
    xy = corner + (np.column_stack([ii[keep], jj[keep]]) + 0.5) * cell
    yaws = np.arange(8) * (math.pi / 4)
    poses = np.array([(x, y, a) for x, y in xy for a in yaws])
    indptr, indices = TrueWorldKnowledge(world).observed(poses)
    vol = cached_explorable_volume(world, TruthSettings())
    res, lo = vol.resolution_m, np.asarray(vol.lo_index)
    checked = 0
    for xyz, cells in zip(tour.voxels_xyz, tour.sets, strict=True):
        flat = np.ravel_multi_index(tuple(np.floor(xyz / res).astype(int) - lo), vol.mask.shape)
        seers = [k for k in range(len(poses)) if flat in indices[indptr[k] : indptr[k + 1]]]
        inside = {tuple(c) for c in cells}
        for k in seers:
            c = tuple(np.floor((poses[k, :2] - corner) / cell).astype(int))
            assert c in inside, (xyz, poses[k])
        checked += len(seers)
    assert checked > 0  # the lattice saw the chosen voxels from somewhere


def test_the_bound_to_all_of_it_takes_the_tour_and_the_cache_keeps_it():
    world = _world("corridor-12-cache", (12.0, 1.0), (6.0, 0.5, 0.0))
    bound = cached_lower_bound(world)
    assert bound.tour_sets >= 2
    assert bound.lower_bound_s(1.0) == pytest.approx(max(float(bound.times_s[-1]), bound.tour_s))
    assert bound.lower_bound_s(0.95) <= float(bound.times_s[-1])  # below all of it, the quantile alone
    again = cached_lower_bound(world)
    assert again.tour_s == pytest.approx(bound.tour_s)
    assert again.tour_sets == bound.tour_sets
