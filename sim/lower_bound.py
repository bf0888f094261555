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
    FloorGraph,
    Layers,
    LowerBound,
    LowerBoundSettings,
    Motion,
    earliest_see_s,
    layer_reach,
    obstacle_prisms,
    origin_distance_field,
)
from shared.tour_bound import FloorFrame, SeeingSets, TourBound, TourBoundSettings, candidates, tour_bound
from shared.world import Box, World
from sim.pybullet_sim import SimSettings
from sim.raycast import ROUND_SEGMENTS, wall_boxes
from sim.truth import TruthSettings, cache_dir, cached_explorable_volume, reachable_floor, world_cache_key

LOWER_BOUND_VERSION = 3  # 2: the tour over disjoint seeing sets; 3: its longest-path bound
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
    tour: TourBoundSettings = TourBoundSettings()  # the bound for seeing it all (shared/tour_bound.py)


@dataclasses.dataclass(frozen=True)
class _Geometry:
    """What both bounds read from the world: the wide floor, the layers' reach and the blocking prisms."""

    floor: np.ndarray
    corner: np.ndarray
    cell_m: float
    layers: Layers
    prisms: list
    reach_m: float  # a floor cell stands for every sample within this (see origin_distance_field)
    shrink_m: float
    z_lo: np.ndarray  # each layer's lowest height (m)


def _geometry(world: World, inputs: BoundInputs, volume: ExplorableVolume) -> _Geometry:
    """Return the bounds' shared geometry of ``world``."""
    s, ts = inputs.settings, inputs.truth
    res = volume.resolution_m
    wide = dataclasses.replace(ts, robot_radius_m=max(ts.robot_radius_m - s.floor_margin_m, 0.0))
    floor, corner = reachable_floor(world, wide)
    cell = ts.floor_cell_m
    shrink_m = res * math.sqrt(2.0) / 2.0 + 1e-6  # the voxel's horizontal half-diagonal
    lo = np.asarray(volume.lo_index)
    z_lo = (lo[2] + np.arange(volume.mask.shape[2])) * res
    layers = layer_reach(z_lo, z_lo + res, ts.sensor, shrink_m, s.range_slack_m)
    reach_max = float(np.max(layers.reach_hi_m, initial=0.0))
    half_diag = cell * math.sqrt(2.0) / 2.0
    sampling_m = s.sample_step_m / 2.0 + reach_max * math.pi / s.sectors  # a place to its nearest sample
    reach_m = sampling_m + 2.0 * half_diag + ts.sensor.mount_forward_m
    intervals = list(zip(layers.cover_lo.tolist(), layers.cover_hi.tolist(), strict=True))
    obstacles = list(world.obstacles) + [Box(c, sz) for c, sz in wall_boxes(world)]
    prisms = obstacle_prisms(obstacles, intervals, shrink_m, math.cos(math.pi / ROUND_SEGMENTS), s.disc_sides)
    return _Geometry(floor, np.asarray(corner, dtype=float), cell, layers, prisms, reach_m, shrink_m, z_lo)


def _start_cells(world: World, inputs: BoundInputs, g: _Geometry) -> list[tuple[int, int]]:
    """Return the floor cells of the first N starts."""
    used = world.starts[: inputs.robots]
    return [(int((x - g.corner[0]) / g.cell_m), int((y - g.corner[1]) / g.cell_m)) for x, y, _ in used]


def earliest_see_times(
    world: World, inputs: BoundInputs, volume: ExplorableVolume | None = None
) -> np.ndarray:
    """Return the earliest-see time (s) of every voxel of the explorable mask's grid (inf outside it)."""
    volume = volume if volume is not None else cached_explorable_volume(world, inputs.truth)
    g = _geometry(world, inputs, volume)
    return _earliest_see_times(world, inputs, volume, g, FloorGraph(g.floor, g.cell_m))


def _earliest_see_times(
    world: World, inputs: BoundInputs, volume: ExplorableVolume, g: _Geometry, graph: FloorGraph
) -> np.ndarray:
    """``earliest_see_times`` on the world's geometry and floor graph."""
    s, ts = inputs.settings, inputs.truth
    travel_m = [graph.distance_lb_m([start]) for start in _start_cells(world, inputs, g)]
    origin_m = np.stack([origin_distance_field(t, g.cell_m, g.reach_m) for t in travel_m])
    yaws = np.radians([yaw for _, _, yaw in world.starts[: inputs.robots]])
    res, lo = volume.resolution_m, np.asarray(volume.lo_index)
    ii, jj = np.nonzero(volume.mask.any(axis=2))
    columns = np.column_stack([(lo[0] + ii + 0.5) * res, (lo[1] + jj + 0.5) * res])
    per_column = earliest_see_s(
        columns, g.layers, g.prisms, origin_m, yaws, g.corner, g.cell_m, ts.sensor, inputs.motion,
        g.shrink_m, s,
    )
    times = np.full(volume.mask.shape, np.inf)
    times[ii, jj, :] = per_column
    times[~volume.mask] = np.inf
    return times


def tour_bound_of(world: World, inputs: BoundInputs, volume: ExplorableVolume | None = None) -> TourBound:
    """Return the bound on seeing all of the explorable volume from disjoint seeing sets
    (shared/tour_bound.py), over explorable columns one ``candidate_spacing_m`` apart, on the floor the
    starts can reach."""
    volume = volume if volume is not None else cached_explorable_volume(world, inputs.truth)
    g = _geometry(world, inputs, volume)
    return _tour_bound(world, inputs, volume, g, FloorGraph(g.floor, g.cell_m))


def _tour_bound(
    world: World, inputs: BoundInputs, volume: ExplorableVolume, g: _Geometry, graph: FloorGraph
) -> TourBound:
    """``tour_bound_of`` on the world's geometry and floor graph."""
    s = inputs.settings
    starts = _start_cells(world, inputs, g)
    reachable = np.isfinite(graph.distance_lb_m(starts))
    floor = FloorFrame(reachable, g.corner, g.cell_m)
    sets = SeeingSets(g.layers, g.prisms, floor, g.reach_m, s.sectors, s.sample_step_m)
    res, lo = volume.resolution_m, np.asarray(volume.lo_index)
    step = max(1, int(round(inputs.tour.candidate_spacing_m / res)))
    mask = volume.mask[step // 2 :: step, step // 2 :: step]
    ii, jj = np.nonzero(mask.any(axis=2))
    first = lo[:2] + step // 2  # the lattice's first column's global index
    columns = np.column_stack([(first[0] + ii * step + 0.5) * res, (first[1] + jj * step + 0.5) * res])
    found = candidates(sets, columns, mask[ii, jj, :])
    z_of_layer = g.z_lo + res / 2.0
    return tour_bound(sets, found, z_of_layer, graph, starts, inputs.robots, inputs.motion, inputs.tour)


def lower_bound(world: World, inputs: BoundInputs = BoundInputs()) -> LowerBound:
    """Return the world's lower bound: the sorted earliest-see times of its explorable voxels, and the bound
    on seeing all of them from disjoint seeing sets.

    A voxel no sample could see (it should not happen: the truth saw it from a reachable pose) gets time 0,
    which keeps the bound a bound, and is counted as unwitnessed."""
    volume = cached_explorable_volume(world, inputs.truth)
    g = _geometry(world, inputs, volume)
    graph = FloorGraph(g.floor, g.cell_m)  # both bounds walk the same floor
    times = _earliest_see_times(world, inputs, volume, g, graph)[volume.mask]
    unwitnessed = int(np.count_nonzero(~np.isfinite(times)))
    times = np.where(np.isfinite(times), times, 0.0)
    tour = _tour_bound(world, inputs, volume, g, graph)
    return LowerBound(np.sort(times).astype(np.float32), unwitnessed, tour.time_s, len(tour.voxels_xyz))


def cached_lower_bound(world: World, inputs: BoundInputs = BoundInputs()) -> LowerBound:
    """Return the lower bound from the cache, computing and storing it when absent."""
    path = cache_path(world, inputs)
    if path.exists():
        with np.load(path) as z:
            return LowerBound(z["times_s"], int(z["unwitnessed"]), float(z["tour_s"]), int(z["tour_sets"]))
    bound = lower_bound(world, inputs)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(f".{time.monotonic_ns()}.tmp.npz")
    np.savez_compressed(
        tmp, times_s=bound.times_s, unwitnessed=np.array(bound.unwitnessed), tour_s=np.array(bound.tour_s),
        tour_sets=np.array(bound.tour_sets),
    )
    tmp.replace(path)
    return bound


def cache_path(world: World, inputs: BoundInputs) -> Path:
    """Return the cache file of ``world``'s bound for ``inputs``."""
    key = world_cache_key(world, LOWER_BOUND_VERSION, "inputs", inputs)
    return cache_dir().parent / "lower_bound" / f"{world.name}-{inputs.robots}r-{key}.npz"
