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
import time
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
from scipy import ndimage

from shared.body import DEFAULT_BODY, RobotBody
from shared.evaluation import ExplorableVolume
from shared.mapping.observed_kernels import mark_scans, pack_rays
from shared.mapping.voxel_map import VoxelMap
from shared.sensor import SensorSpec, ray_directions
from shared.world import World, obstacle_aabb, obstacle_footprint_contains
from sim.raycast import Open3dRaycaster

TRUTH_VERSION = 1
# Threads that mark a batch's frames, a share of its poses each (at most this many, one per core). Casting
# and marking take turns: Open3D casts on every core itself, and overlapping the two only crowds them.
SWEEP_THREADS = 4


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


class TruthReport:
    """What ``cached_explorable_volume`` tells its caller; this base says nothing (sim/ prints nothing).

    services/ passes one that writes to stderr (``services/truth_report.py``)."""

    def cached(self, world: World, path: Path) -> None:
        """The volume was read from the cache file ``path``."""

    def started(self, world: World, poses: int) -> None:
        """The sweep over ``poses`` poses begins."""

    def advanced(self, poses: int) -> None:
        """``poses`` more poses were swept."""

    def finished(self, world: World, volume: ExplorableVolume, seconds: float) -> None:
        """The sweep ended after ``seconds`` (wall time)."""


def explorable_volume(
    world: World, s: TruthSettings = TruthSettings(), report: TruthReport | None = None
) -> ExplorableVolume:
    """Compute the explorable volume by sweeping the noise-free sensor over every reachable pose.

    A voxel is explorable when some ray of the sweep observes it as a robot's map would (a hit or a miss,
    ``VoxelMap.insert_scan``'s walk); only whether it is observed matters, so the rays of ``poses_per_batch``
    poses are cast in one call and marked by a kernel (``mark_scans``, a share of the poses per thread),
    inside the evaluation box and the map's height range only."""
    report = report or TruthReport()
    t0 = time.perf_counter()
    caster = Open3dRaycaster(world)
    dirs = ray_directions(s.sensor)
    poses = sweep_poses(world, s)
    lo_index, shape = evaluation_index_box(world, s.resolution_m)
    (_, _, z_lo), (_, _, z_hi) = VoxelMap(resolution_m=s.resolution_m).extent()  # the map's z range
    box_lo = lo_index.copy()
    box_hi = lo_index + shape
    box_lo[2], box_hi[2] = max(box_lo[2], z_lo), min(box_hi[2], z_hi)
    known = np.zeros(np.maximum(box_hi - box_lo, 0), dtype=bool)
    report.started(world, len(poses))
    workers = max(1, min(SWEEP_THREADS, os.cpu_count() or 1))
    with ThreadPoolExecutor(max_workers=workers, thread_name_prefix="truth") as pool:
        for b in range(0, len(poses), s.poses_per_batch):
            batch = poses[b : b + s.poses_per_batch]
            if known.size:
                frames = _cast_batch(caster, dirs, batch, s.sensor)  # Open3D casts on every core
                parts = [p for p in np.array_split(np.arange(len(batch)), workers) if len(p)]
                _wait([pool.submit(_mark_frames, known, box_lo, box_hi, dirs, frames, p, s) for p in parts])
            report.advanced(len(batch))
    mask = np.zeros(tuple(int(v) for v in shape), dtype=bool)
    z0 = box_lo[2] - lo_index[2]
    mask[:, :, z0 : z0 + known.shape[2]] = known
    volume = ExplorableVolume(tuple(int(v) for v in lo_index), mask, s.resolution_m)
    report.finished(world, volume, time.perf_counter() - t0)
    return volume


def evaluation_index_box(world: World, resolution_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Return (lowest voxel index, shape) of the voxels whose centres lie in the evaluation box."""
    lo = np.ceil(np.asarray(world.evaluation.lo) / resolution_m - 0.5 - 1e-9).astype(np.int64)
    hi = np.floor(np.asarray(world.evaluation.hi) / resolution_m - 0.5 + 1e-9).astype(np.int64)
    return lo, np.maximum(hi - lo + 1, 0)


def _cast_batch(
    caster: Open3dRaycaster, dirs: np.ndarray, poses: np.ndarray, sensor: SensorSpec
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Cast the rays of a batch of poses in one call; return (origins, cos yaw, sin yaw, t_hit (P, n))."""
    c, sn = np.cos(poses[:, 2]), np.sin(poses[:, 2])
    origins = np.stack(
        [
            poses[:, 0] + c * sensor.mount_forward_m,
            poses[:, 1] + sn * sensor.mount_forward_m,
            np.full(len(poses), sensor.mount_height_m),
        ],
        axis=1,
    )
    rays = np.empty((len(poses) * len(dirs), 6), dtype=np.float32)
    pack_rays(origins, c, sn, dirs, rays)
    return origins, c, sn, caster.cast_packed(rays).reshape(len(poses), len(dirs))


def _mark_frames(
    known: np.ndarray,
    box_lo: np.ndarray,
    box_hi: np.ndarray,
    dirs: np.ndarray,
    frames: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    part: np.ndarray,
    s: TruthSettings,
) -> None:
    """Mark what the frames of poses ``part`` observe (a Numba kernel without the GIL, so threads share)."""
    origins, c, sn, t = (a[part] for a in frames)
    mark_scans(known, box_lo, box_hi, s.resolution_m, origins, c, sn, dirs, t, s.sensor.min_range_m,
               s.sensor.max_range_m)


def _wait(futures: list[Future]) -> None:
    """Wait for every future; raise the first error."""
    for f in futures:
        f.result()


def cache_dir() -> Path:
    """Return the truth cache folder (OCTOFLEET_CACHE, else ~/.cache/octofleet)."""
    return Path(os.environ.get("OCTOFLEET_CACHE", Path.home() / ".cache" / "octofleet")) / "truth"


def cached_explorable_volume(
    world: World, s: TruthSettings = TruthSettings(), report: TruthReport | None = None
) -> ExplorableVolume:
    """Return the explorable volume from the cache, computing and storing it when absent.

    ``report`` hears which of the two happened, and the sweep's progress."""
    report = report or TruthReport()
    path = cache_path(world, s)
    if path.exists():
        with np.load(path) as z:
            vol = ExplorableVolume(tuple(int(v) for v in z["lo_index"]), z["mask"], float(z["resolution_m"]))
        report.cached(world, path)
        return vol
    vol = explorable_volume(world, s, report)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp.npz")
    np.savez_compressed(tmp, lo_index=np.array(vol.lo_index), mask=vol.mask, resolution_m=vol.resolution_m)
    tmp.replace(path)
    return vol


def world_cache_key(world: World, version: int, field: str, inputs: object) -> str:
    """Return a short hash of ``world`` (not where it was read from), a cache ``version`` and the
    dataclass ``inputs`` stored under ``field``: the name part of a cache file."""
    return hashlib.sha256(
        json.dumps(
            {
                "v": version,
                "world": repr(world.__class__(**{**world.__dict__, "source": ""})),
                field: asdict(inputs),
            },
            sort_keys=True,
            default=str,
        ).encode()
    ).hexdigest()[:20]


def cache_path(world: World, s: TruthSettings) -> Path:
    """Return the cache file of ``world``'s explorable volume with settings ``s``."""
    return cache_dir() / f"{world.name}-{world_cache_key(world, TRUTH_VERSION, 'settings', s)}.npz"
