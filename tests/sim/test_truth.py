"""Ground truth: the reachable floor and the explorable volume of small worlds."""

from __future__ import annotations

import numpy as np
import pytest

from shared.evaluation import ExplorableVolume
from shared.geometry import Aabb
from shared.mapping.voxel_map import VoxelMap
from shared.sensor import ray_directions
from shared.world import Arena, Box, Cylinder, Sphere, World
from sim import truth
from sim.raycast import Open3dRaycaster
from sim.truth import (
    TruthReport,
    TruthSettings,
    cached_explorable_volume,
    evaluation_index_box,
    explorable_volume,
    reachable_floor,
    sweep_poses,
)

SETTINGS = TruthSettings()


@pytest.fixture(autouse=True)
def _private_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("OCTOFLEET_CACHE", str(tmp_path))


def _room(obstacles=(), evaluation=None, starts=((1.5, 1.5, 0.0),), name="room") -> World:
    """A 3 x 3 m arena."""
    return World(
        name=name,
        description="",
        arena=Arena((0.0, 0.0), (3.0, 3.0)),
        evaluation=evaluation or Aabb((0.0, 0.0, 0.0), (3.0, 3.0, 0.5)),
        obstacles=tuple(obstacles),
        starts=starts,
    )


def _divided(gap_m: float) -> World:
    """A wall across x = 1.5 (0.1 m thick) with a centred doorway of ``gap_m``."""
    half = (3.0 - gap_m) / 2
    return _room(
        [
            Box((1.5, half / 2, 0.5), (0.1, half, 1.0)),
            Box((1.5, 3.0 - half / 2, 0.5), (0.1, half, 1.0)),
        ],
        starts=((0.6, 1.5, 0.0),),
    )


def test_empty_room_explorable_volume_is_about_the_evaluation_box():
    w = _room()
    vol = explorable_volume(w, SETTINGS)
    _, shape = evaluation_index_box(w, SETTINGS.resolution_m)
    assert tuple(shape) == (60, 60, 10)
    assert vol.mask.shape == tuple(shape)
    assert vol.count >= 0.97 * vol.mask.size
    assert vol.volume_m3 == pytest.approx(vol.count * 0.05**3)
    assert vol.volume_m3 >= 0.97 * 3.0 * 3.0 * 0.5


def test_sealed_room_inside_counts_zero():
    walls = [
        Box((1.5, 1.0, 0.5), (1.2, 0.1, 1.0)),
        Box((1.5, 2.0, 0.5), (1.2, 0.1, 1.0)),
        Box((1.0, 1.5, 0.5), (0.1, 1.2, 1.0)),
        Box((2.0, 1.5, 0.5), (0.1, 1.2, 1.0)),
    ]
    inside = Aabb((1.1, 1.1, 0.0), (1.9, 1.9, 0.5))
    w = _room(walls, evaluation=inside, starts=((0.4, 0.4, 45.0),))
    vol = explorable_volume(w, SETTINGS)
    assert vol.mask.size > 0
    assert vol.count == 0
    # The same box is explorable once a start lies inside the sealed room.
    w_in = _room(walls, evaluation=inside, starts=((1.5, 1.5, 0.0),))
    assert explorable_volume(w_in, SETTINGS).count > 0.5 * vol.mask.size


def test_reachable_floor_keeps_the_robot_radius_from_the_walls():
    mask, corner = reachable_floor(_room(), SETTINGS)
    assert corner.tolist() == [0.0, 0.0]
    assert mask.shape == (60, 60)
    # Cell centres 0.025 + 0.05 k more than 0.18 m from every wall: k = 4 .. 55.
    expected = np.zeros((60, 60), dtype=bool)
    expected[4:56, 4:56] = True
    np.testing.assert_array_equal(mask, expected)
    big, _ = reachable_floor(_room(), TruthSettings(robot_radius_m=0.3))
    assert big.sum() < mask.sum()


def test_reachable_floor_keeps_the_radius_from_obstacles():
    w = _room([Box((2.0, 1.5, 0.2), (0.4, 0.4, 0.4))])
    mask, corner = reachable_floor(w, SETTINGS)
    xs = corner[0] + (np.arange(60) + 0.5) * 0.05
    ys = corner[1] + (np.arange(60) + 0.5) * 0.05
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    gap = np.hypot(np.maximum(np.abs(gx - 2.0) - 0.2, 0.0), np.maximum(np.abs(gy - 1.5) - 0.2, 0.0))
    assert not mask[gap < 0.18 - 0.05].any()
    assert mask[(gap > 0.18 + 0.05) & (gx > 0.25) & (gx < 2.75) & (gy > 0.25) & (gy < 2.75)].all()


def test_a_doorway_narrower_than_the_robot_closes_off_the_far_side():
    narrow, _ = reachable_floor(_divided(0.3), SETTINGS)
    wide, _ = reachable_floor(_divided(0.6), SETTINGS)
    far = slice(32, 60)  # x > 1.6
    assert narrow[:28].any() and not narrow[far].any()
    assert wide[far].any()


def test_an_overhang_above_the_robot_does_not_block_the_floor():
    # A shelf from 0.6 m up: the 0.45 m robot drives under it.
    w = _room([Box((2.0, 1.5, 0.8), (0.6, 0.6, 0.4))])
    mask, _ = reachable_floor(w, SETTINGS)
    assert mask[40, 30]  # (2.025, 1.525): right under the shelf


def test_cache_returns_the_same_volume(tmp_path):
    w = _room(name="cached-room")
    first = cached_explorable_volume(w, SETTINGS)
    files = list((tmp_path / "truth").glob("cached-room-*.npz"))
    assert len(files) == 1
    assert truth.cache_dir() == tmp_path / "truth"
    again = cached_explorable_volume(w, SETTINGS)
    assert again.lo_index == first.lo_index
    np.testing.assert_array_equal(again.mask, first.mask)
    # Other settings are another entry.
    cached_explorable_volume(w, TruthSettings(headings=4))
    assert len(list((tmp_path / "truth").glob("cached-room-*.npz"))) == 2


def _reference_explorable_volume(world: World, s: TruthSettings) -> ExplorableVolume:
    """The sweep as it was before it was batched: every pose's frame integrated into a VoxelMap in turn."""
    vmap = VoxelMap(resolution_m=s.resolution_m)
    caster = Open3dRaycaster(world)
    dirs = ray_directions(s.sensor)
    sensor = s.sensor
    poses = sweep_poses(world, s)
    for b in range(0, len(poses), s.poses_per_batch):
        batch = poses[b : b + s.poses_per_batch]
        n = len(dirs)
        c, sn = np.cos(batch[:, 2]), np.sin(batch[:, 2])
        origins = np.stack(
            [batch[:, 0] + c * sensor.mount_forward_m, batch[:, 1] + sn * sensor.mount_forward_m,
             np.full(len(batch), sensor.mount_height_m)],
            axis=1,
        )
        wd = np.empty((len(batch), n, 3))
        wd[:, :, 0] = c[:, None] * dirs[None, :, 0] - sn[:, None] * dirs[None, :, 1]
        wd[:, :, 1] = sn[:, None] * dirs[None, :, 0] + c[:, None] * dirs[None, :, 1]
        wd[:, :, 2] = dirs[None, :, 2]
        t = caster.cast(np.repeat(origins, n, axis=0), wd.reshape(-1, 3)).reshape(len(batch), n)
        for k in range(len(batch)):
            r = t[k]
            hit = (r >= sensor.min_range_m) & (r < sensor.max_range_m)
            miss = r >= sensor.max_range_m
            vmap.insert_scan(origins[k], origins[k] + wd[k, hit] * r[hit, None],
                             origins[k] + wd[k, miss] * sensor.max_range_m)
    lo_index, shape = evaluation_index_box(world, s.resolution_m)
    return ExplorableVolume(tuple(lo_index), vmap.known_mask(tuple(lo_index), tuple(shape)), s.resolution_m)


_CLUTTER = [
    Box((1.5, 0.8, 0.5), (0.1, 1.6, 1.0)),  # a wall with a gap above y = 1.6
    Box((2.3, 2.2, 0.25), (0.5, 0.3, 0.5), 30.0),
    Cylinder((0.7, 2.3, 0.3), 0.2, 0.6),
    Sphere((2.4, 0.7, 0.4), 0.25),
    Box((0.8, 0.8, 0.9), (0.6, 0.6, 0.2)),  # a shelf above the sensor
]


@pytest.mark.parametrize(
    "evaluation",
    [
        Aabb((0.0, 0.0, 0.0), (3.0, 3.0, 0.5)),
        # A box the sensor sits outside of (x, y and z), reaching above the map's 1.8 m ceiling.
        Aabb((1.0, 0.4, 0.4), (2.6, 2.9, 2.2)),
    ],
    ids=["whole-floor", "part-above-the-sensor"],
)
def test_the_batched_sweep_gives_the_same_mask_as_a_voxel_map(evaluation: Aabb) -> None:
    w = _room(_CLUTTER, evaluation=evaluation, starts=((0.5, 0.4, 0.0), (2.6, 1.6, 90.0)))
    s = TruthSettings(pose_spacing_m=0.4, headings=6)
    fast = explorable_volume(w, s)
    ref = _reference_explorable_volume(w, s)
    assert fast.lo_index == ref.lo_index
    assert fast.mask.shape == ref.mask.shape
    assert 0 < ref.count < ref.mask.size
    np.testing.assert_array_equal(fast.mask, ref.mask)


class _Recorder(TruthReport):
    def __init__(self) -> None:
        self.events: list[tuple] = []

    def cached(self, world, path):
        self.events.append(("cached", world.name, path))

    def started(self, world, poses):
        self.events.append(("started", world.name, poses))

    def advanced(self, poses):
        self.events.append(("advanced", poses))

    def finished(self, world, volume, seconds):
        assert seconds > 0
        self.events.append(("finished", world.name, volume.count))


def test_the_report_hears_the_sweep_then_the_cache(tmp_path) -> None:
    w = _room(name="reported-room")
    s = TruthSettings(headings=4, poses_per_batch=25)
    first = _Recorder()
    vol = cached_explorable_volume(w, s, first)
    poses = len(sweep_poses(w, s))
    path = truth.cache_path(w, s)
    assert path.parent == tmp_path / "truth" and path.exists()
    assert first.events[0] == ("started", "reported-room", poses)
    steps = [e[1] for e in first.events[1:-1]]
    assert all(e[0] == "advanced" for e in first.events[1:-1]) and sum(steps) == poses
    assert max(steps) == 25 and len(steps) == -(-poses // 25)
    assert first.events[-1] == ("finished", "reported-room", vol.count)
    again = _Recorder()
    cached_explorable_volume(w, s, again)
    assert again.events == [("cached", "reported-room", path)]
