"""The lower bound on exploration time of a world (docs/lower-bound.md), fed by the true geometry.

``shared.lower_bound`` holds the logic; this module gives it the world's truth: the explorable volume and
reachable floor of ``sim.truth``, the obstacles and perimeter walls as the ray caster builds them, and it
caches the result per world, robots, sensor, body and speed beside the truth cache.
"""

from __future__ import annotations

import dataclasses
import math
import time
from pathlib import Path

import numpy as np

from shared.evaluation import ExplorableVolume
from shared.lower_bound import (
    LowerBound,
    LowerBoundSettings,
    Motion,
    earliest_see_s,
    floor_distance_lb_m,
    layer_reach,
    obstacle_prisms,
    origin_distance_field,
)
from shared.world import Box, World
from sim.pybullet_sim import SimSettings
from sim.raycast import ROUND_SEGMENTS, wall_boxes
from sim.truth import TruthSettings, cache_dir, cached_explorable_volume, reachable_floor, world_cache_key

LOWER_BOUND_VERSION = 1
SIM = SimSettings()


@dataclasses.dataclass(frozen=True)
class BoundInputs:
    """What the bound depends on besides the world: robots (the first N starts), truth, speed, sampling."""

    robots: int = 1
    truth: TruthSettings = TruthSettings()
    motion: Motion = Motion(
        SIM.max_speed_mps, SIM.max_accel_mps2, SIM.max_yaw_rate_radps, SIM.max_yaw_accel_radps2
    )  # the simulator clips and ramps every command to these
    settings: LowerBoundSettings = LowerBoundSettings()


def earliest_see_times(
    world: World, inputs: BoundInputs, volume: ExplorableVolume | None = None
) -> np.ndarray:
    """Return the earliest-see time (s) of every voxel of the explorable mask's grid (inf outside it)."""
    s, ts = inputs.settings, inputs.truth
    volume = volume if volume is not None else cached_explorable_volume(world, ts)
    res = volume.resolution_m
    wide = dataclasses.replace(ts, robot_radius_m=max(ts.robot_radius_m - s.floor_margin_m, 0.0))
    floor, corner = reachable_floor(world, wide)
    cell = ts.floor_cell_m
    used = world.starts[: inputs.robots]
    starts = [(int((x - corner[0]) / cell), int((y - corner[1]) / cell)) for x, y, _ in used]
    travel_m = [floor_distance_lb_m(floor, cell, [start]) for start in starts]
    shrink_m = res * math.sqrt(2.0) / 2.0 + 1e-6  # the voxel's horizontal half-diagonal
    lo = np.asarray(volume.lo_index)
    z_lo = (lo[2] + np.arange(volume.mask.shape[2])) * res
    layers = layer_reach(z_lo, z_lo + res, ts.sensor, shrink_m, s.range_slack_m)
    reach_max = float(np.max(layers.reach_hi_m, initial=0.0))
    half_diag = cell * math.sqrt(2.0) / 2.0
    sampling_m = s.sample_step_m / 2.0 + reach_max * math.pi / s.sectors  # a place to its nearest sample
    reach_m = sampling_m + 2.0 * half_diag + ts.sensor.mount_forward_m
    origin_m = np.stack([origin_distance_field(t, cell, reach_m) for t in travel_m])
    yaws = np.radians([yaw for _, _, yaw in world.starts[: inputs.robots]])
    intervals = list(zip(layers.cover_lo.tolist(), layers.cover_hi.tolist(), strict=True))
    obstacles = list(world.obstacles) + [Box(c, sz) for c, sz in wall_boxes(world)]
    prisms = obstacle_prisms(obstacles, intervals, shrink_m, math.cos(math.pi / ROUND_SEGMENTS), s.disc_sides)
    ii, jj = np.nonzero(volume.mask.any(axis=2))
    columns = np.column_stack([(lo[0] + ii + 0.5) * res, (lo[1] + jj + 0.5) * res])
    per_column = earliest_see_s(
        columns, layers, prisms, origin_m, yaws, corner, cell, ts.sensor, inputs.motion, shrink_m, s
    )
    times = np.full(volume.mask.shape, np.inf)
    times[ii, jj, :] = per_column
    times[~volume.mask] = np.inf
    return times


def lower_bound(world: World, inputs: BoundInputs = BoundInputs()) -> LowerBound:
    """Return the world's lower bound: the sorted earliest-see times of its explorable voxels.

    A voxel no sample could see (it should not happen: the truth saw it from a reachable pose) gets time 0,
    which keeps the bound a bound, and is counted as unwitnessed."""
    volume = cached_explorable_volume(world, inputs.truth)
    times = earliest_see_times(world, inputs, volume)[volume.mask]
    unwitnessed = int(np.count_nonzero(~np.isfinite(times)))
    times = np.where(np.isfinite(times), times, 0.0)
    return LowerBound(np.sort(times).astype(np.float32), unwitnessed)


def cached_lower_bound(world: World, inputs: BoundInputs = BoundInputs()) -> LowerBound:
    """Return the lower bound from the cache, computing and storing it when absent."""
    path = cache_path(world, inputs)
    if path.exists():
        with np.load(path) as z:
            return LowerBound(z["times_s"], int(z["unwitnessed"]))
    bound = lower_bound(world, inputs)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(f".{time.monotonic_ns()}.tmp.npz")
    np.savez_compressed(tmp, times_s=bound.times_s, unwitnessed=np.array(bound.unwitnessed))
    tmp.replace(path)
    return bound


def cache_path(world: World, inputs: BoundInputs) -> Path:
    """Return the cache file of ``world``'s bound for ``inputs``."""
    key = world_cache_key(world, LOWER_BOUND_VERSION, "inputs", inputs)
    return cache_dir().parent / "lower_bound" / f"{world.name}-{inputs.robots}r-{key}.npz"
