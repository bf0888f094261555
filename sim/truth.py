"""Ground truth for scoring: the explorable volume of a world (docs/world-format.md).

The explorable volume is the set of evaluation-box voxels the sensor can observe from some pose the robot
can reach from its start. It is computed from the true geometry: the floor a robot's footprint can reach
from the starts (a flood fill over a 2D grid), then noise-free sensor sweeps in all headings from a dense
grid of those reachable poses, integrated exactly as the robots' maps integrate frames. Results are cached
per world and settings.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
from scipy import ndimage

from shared.body import DEFAULT_BODY, RobotBody
from shared.evaluation import ExplorableVolume
from shared.mapping.voxel_map import VoxelMap
from shared.sensor import SensorSpec, ray_directions
from shared.world import World, obstacle_aabb, obstacle_footprint_contains
from sim.raycast import Open3dRaycaster

TRUTH_VERSION = 1


@dataclass(frozen=True)
class TruthSettings:
    """How densely to sweep; lengths in metres.

    The robot's radius (the footprint's clearance) and height are stored flat, as the cache key has always
    held them, with the defaults of the one RobotBody; ``of_body`` builds the settings from a body."""

    sensor: SensorSpec = SensorSpec()
    robot_radius_m: float = DEFAULT_BODY.radius_m
    robot_height_m: float = DEFAULT_BODY.height_m
    resolution_m: float = 0.05
    floor_cell_m: float = 0.05
    pose_spacing_m: float = 0.3
    headings: int = 8
    poses_per_batch: int = 40

    @classmethod
    def of_body(cls, body: RobotBody, **kwargs) -> TruthSettings:
        """Return the settings for robots of ``body`` (the other fields from ``kwargs`` or defaults)."""
        return cls(robot_radius_m=body.radius_m, robot_height_m=body.height_m, **kwargs)

    @property
    def body(self) -> RobotBody:
        """Return the body whose footprint and height the truth assumes."""
        return RobotBody(radius_m=self.robot_radius_m, height_m=self.robot_height_m)


def reachable_floor(world: World, s: TruthSettings) -> tuple[np.ndarray, np.ndarray]:
    """Return (bool mask, lower-left corner xy) of floor cells a robot centre can reach from any start."""
    a = world.arena
    cell = s.floor_cell_m
    nx = int(math.ceil((a.max_xy[0] - a.min_xy[0]) / cell))
    ny = int(math.ceil((a.max_xy[1] - a.min_xy[1]) / cell))
    xs = a.min_xy[0] + (np.arange(nx) + 0.5) * cell
    ys = a.min_xy[1] + (np.arange(ny) + 0.5) * cell
    solid = np.zeros((nx, ny), dtype=bool)
    for ob in world.obstacles:
        lo, hi = obstacle_aabb(ob)
        ix = np.flatnonzero((xs >= lo[0] - cell) & (xs <= hi[0] + cell))
        iy = np.flatnonzero((ys >= lo[1] - cell) & (ys <= hi[1] + cell))
        for i in ix:
            for j in iy:
                if not solid[i, j] and obstacle_footprint_contains(ob, xs[i], ys[j], 0.0, s.robot_height_m):
                    solid[i, j] = True
    clearance_m = ndimage.distance_transform_edt(~solid) * cell
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    wall_m = np.minimum.reduce([gx - a.min_xy[0], a.max_xy[0] - gx, gy - a.min_xy[1], a.max_xy[1] - gy])
    free = (clearance_m > s.robot_radius_m) & (wall_m > s.robot_radius_m)
    labels, _ = ndimage.label(free)
    keep = set()
    for x, y, _yaw in world.starts:
        i, j = int((x - a.min_xy[0]) / cell), int((y - a.min_xy[1]) / cell)
        if 0 <= i < nx and 0 <= j < ny and labels[i, j]:
            keep.add(int(labels[i, j]))
    return np.isin(labels, list(keep)) & free, np.array([a.min_xy[0], a.min_xy[1]])


def sweep_poses(world: World, s: TruthSettings) -> np.ndarray:
    """Return (P, 3) poses (x, y, yaw) on a grid over the reachable floor, every heading at each."""
    mask, corner = reachable_floor(world, s)
    step = max(1, int(round(s.pose_spacing_m / s.floor_cell_m)))
    sub = np.zeros_like(mask)
    sub[step // 2 :: step, step // 2 :: step] = True
    ii, jj = np.nonzero(mask & sub)
    xy = corner + (np.stack([ii, jj], axis=1) + 0.5) * s.floor_cell_m
    starts = np.array([[x, y] for x, y, _ in world.starts])
    xy = np.concatenate([xy, starts])
    yaws = np.arange(s.headings) * (2.0 * math.pi / s.headings)
    return np.array([(x, y, yaw) for x, y in xy for yaw in yaws])


def explorable_volume(world: World, s: TruthSettings = TruthSettings()) -> ExplorableVolume:
    """Compute the explorable volume by sweeping the noise-free sensor over every reachable pose."""
    vmap = VoxelMap(resolution_m=s.resolution_m)
    caster = Open3dRaycaster(world)
    dirs = ray_directions(s.sensor)
    poses = sweep_poses(world, s)
    for b in range(0, len(poses), s.poses_per_batch):
        _integrate_batch(vmap, caster, dirs, poses[b : b + s.poses_per_batch], s.sensor)
    lo_index, shape = evaluation_index_box(world, s.resolution_m)
    return ExplorableVolume(tuple(lo_index), vmap.known_mask(tuple(lo_index), tuple(shape)), s.resolution_m)


def evaluation_index_box(world: World, resolution_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Return (lowest voxel index, shape) of the voxels whose centres lie in the evaluation box."""
    lo = np.ceil(np.asarray(world.evaluation.lo) / resolution_m - 0.5 - 1e-9).astype(np.int64)
    hi = np.floor(np.asarray(world.evaluation.hi) / resolution_m - 0.5 + 1e-9).astype(np.int64)
    return lo, np.maximum(hi - lo + 1, 0)


def _integrate_batch(
    vmap: VoxelMap, caster: Open3dRaycaster, dirs: np.ndarray, poses: np.ndarray, sensor: SensorSpec
) -> None:
    """Cast all rays of a batch of poses in one call, then integrate pose by pose."""
    n = len(dirs)
    c, sn = np.cos(poses[:, 2]), np.sin(poses[:, 2])
    origins = np.stack(
        [
            poses[:, 0] + c * sensor.mount_forward_m,
            poses[:, 1] + sn * sensor.mount_forward_m,
            np.full(len(poses), sensor.mount_height_m),
        ],
        axis=1,
    )
    wd = np.empty((len(poses), n, 3))
    wd[:, :, 0] = c[:, None] * dirs[None, :, 0] - sn[:, None] * dirs[None, :, 1]
    wd[:, :, 1] = sn[:, None] * dirs[None, :, 0] + c[:, None] * dirs[None, :, 1]
    wd[:, :, 2] = dirs[None, :, 2]
    o = np.repeat(origins, n, axis=0)
    t = caster.cast(o, wd.reshape(-1, 3)).reshape(len(poses), n)
    for k in range(len(poses)):
        r = t[k]
        hit = (r >= sensor.min_range_m) & (r < sensor.max_range_m)
        miss = r >= sensor.max_range_m
        vmap.insert_scan(
            origins[k], origins[k] + wd[k, hit] * r[hit, None], origins[k] + wd[k, miss] * sensor.max_range_m
        )


def cache_dir() -> Path:
    """Return the truth cache folder (OCTOFLEET_CACHE, else ~/.cache/octofleet)."""
    return Path(os.environ.get("OCTOFLEET_CACHE", Path.home() / ".cache" / "octofleet")) / "truth"


def cached_explorable_volume(world: World, s: TruthSettings = TruthSettings()) -> ExplorableVolume:
    """Return the explorable volume from the cache, computing and storing it when absent."""
    key = hashlib.sha256(
        json.dumps(
            {
                "v": TRUTH_VERSION,
                "world": repr(world.__class__(**{**world.__dict__, "source": ""})),
                "settings": asdict(s),
            },
            sort_keys=True,
            default=str,
        ).encode()
    ).hexdigest()[:20]
    path = cache_dir() / f"{world.name}-{key}.npz"
    if path.exists():
        with np.load(path) as z:
            return ExplorableVolume(tuple(int(v) for v in z["lo_index"]), z["mask"], float(z["resolution_m"]))
    vol = explorable_volume(world, s)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp.npz")
    np.savez_compressed(tmp, lo_index=np.array(vol.lo_index), mask=vol.mask, resolution_m=vol.resolution_m)
    tmp.replace(path)
    return vol
