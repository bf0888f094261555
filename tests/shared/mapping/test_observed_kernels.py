"""mark_scans and pack_rays: they mark observed exactly the voxels VoxelMap.insert_scan makes known."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shared.mapping.observed_kernels import mark_scans, pack_rays
from shared.mapping.voxel_map import VoxelMap
from shared.sensor import SensorSpec, ray_directions

RES = 0.05
SENSOR = SensorSpec(width_px=16, height_px=12, min_range_m=0.45, max_range_m=3.0)


def _frames(seed: int, n_poses: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Random poses and ranges: hits, returns closer than the minimum range, no returns, max-range returns."""
    rng = np.random.default_rng(seed)
    n = SENSOR.n_rays
    yaw = rng.uniform(-math.pi, math.pi, n_poses)
    yaw[:2] = (0.0, math.pi / 2)  # axis-aligned rays too
    origins = np.column_stack(
        [rng.uniform(-1.0, 1.0, n_poses), rng.uniform(-1.0, 1.0, n_poses), np.full(n_poses, 0.35)]
    )
    origins[1, :2] = (0.2, -0.3)  # on voxel borders
    t = rng.uniform(0.0, 3.5, (n_poses, n)).astype(np.float32)
    t[rng.random((n_poses, n)) < 0.2] = np.inf
    t[:, :3] = (0.3, 3.0, 1.0)  # too close, exactly max range, a hit
    return origins, np.cos(yaw), np.sin(yaw), t


def _voxel_map_known(origins, c, s, t, lo, shape) -> np.ndarray:
    """Integrate each frame into a VoxelMap as the truth sweep did; return its known mask over the box."""
    dirs = ray_directions(SENSOR)
    vmap = VoxelMap(resolution_m=RES)
    for k in range(len(origins)):
        wd = np.column_stack([c[k] * dirs[:, 0] - s[k] * dirs[:, 1], s[k] * dirs[:, 0] + c[k] * dirs[:, 1],
                              dirs[:, 2]])
        r = t[k].astype(np.float64)
        hit = (r >= SENSOR.min_range_m) & (r < SENSOR.max_range_m)
        miss = r >= SENSOR.max_range_m
        vmap.insert_scan(origins[k], origins[k] + wd[hit] * r[hit, None],
                         origins[k] + wd[miss] * SENSOR.max_range_m)
    return vmap.known_mask(lo, shape)


@pytest.mark.parametrize(
    ("lo", "shape"),
    [
        ((-70, -70, -4), (140, 140, 40)),  # everything the rays reach, the map's whole height
        ((-20, -10, 8), (30, 25, 6)),  # a small box above the sensors (z 0.40 .. 0.70 m)
        ((5, -40, 0), (20, 80, 10)),  # a slab most sensors sit outside of
    ],
    ids=["all", "above", "slab"],
)
@pytest.mark.parametrize("seed", [1, 2])
def test_mark_scans_marks_what_a_voxel_map_knows(seed: int, lo, shape) -> None:
    origins, c, s, t = _frames(seed, 12)
    expected = _voxel_map_known(origins, c, s, t, lo, shape)
    known = np.zeros(shape, dtype=bool)
    box_lo = np.array(lo, dtype=np.int64)
    mark_scans(known, box_lo, box_lo + shape, RES, origins, c, s, ray_directions(SENSOR), t,
               SENSOR.min_range_m, SENSOR.max_range_m)
    assert expected.any() and not expected.all()
    np.testing.assert_array_equal(known, expected)


def test_mark_scans_adds_to_what_is_marked() -> None:
    origins, c, s, t = _frames(3, 6)
    lo, shape = np.array([-70, -70, -4]), (140, 140, 40)
    dirs = ray_directions(SENSOR)
    both = np.zeros(shape, dtype=bool)
    for part in (slice(0, 3), slice(3, 6)):
        mark_scans(both, lo, lo + shape, RES, origins[part], c[part], s[part], dirs, t[part], 0.45, 3.0)
    at_once = np.zeros(shape, dtype=bool)
    mark_scans(at_once, lo, lo + shape, RES, origins, c, s, dirs, t, 0.45, 3.0)
    np.testing.assert_array_equal(both, at_once)


def test_pack_rays_turns_each_pose_s_rays_by_its_yaw() -> None:
    dirs = ray_directions(SENSOR)
    origins = np.array([[1.0, 2.0, 0.35], [-1.0, 0.5, 0.35]])
    yaw = np.array([0.0, math.pi / 2])
    rays = np.empty((2 * len(dirs), 6), dtype=np.float32)
    pack_rays(origins, np.cos(yaw), np.sin(yaw), dirs, rays)
    np.testing.assert_array_equal(rays[: len(dirs), :3], np.float32(origins[0]) + np.zeros((len(dirs), 3)))
    np.testing.assert_allclose(rays[: len(dirs), 3:], dirs, atol=1e-7)
    turned = np.column_stack([-dirs[:, 1], dirs[:, 0], dirs[:, 2]])
    np.testing.assert_allclose(rays[len(dirs) :, 3:], turned, atol=1e-7)
    np.testing.assert_array_equal(rays[len(dirs) :, :3], np.float32(origins[1]) + np.zeros((len(dirs), 3)))
