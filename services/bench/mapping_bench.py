"""Integration benchmark for VoxelMap, with a synthetic box room that also feeds the mapping tests."""

from __future__ import annotations

import math
import time

import numpy as np

from shared.mapping.voxel_map import VoxelMap
from shared.sensor import SensorSpec, ranges_to_points

# The synthetic room, metres: walls, floor and ceiling of an axis-aligned box, plus solid box obstacles.
ROOM_LO = np.array([-3.0, -2.5, 0.0])
ROOM_HI = np.array([4.0, 3.0, 2.5])
OBSTACLES = (
    (np.array([1.0, -0.5, 0.0]), np.array([1.6, 0.3, 0.8])),
    (np.array([-1.9, 1.2, 0.0]), np.array([-1.5, 1.6, 1.9])),
)


def room_ranges(
    spec: SensorSpec, x: float, y: float, yaw: float, rng: np.random.Generator | None = None
) -> np.ndarray:
    """Return one frame of ranges (metres, row-major) seen from base pose (x, y, yaw) in the room.

    Readings at or beyond the sensor's max range mean "no return"; with ``rng``, Kinect-like axial noise
    is added to the returns.
    """
    origin, directions = _sensor_rays(spec, x, y, yaw)
    dist = _exit_distance(origin, directions, ROOM_LO, ROOM_HI)
    for lo, hi in OBSTACLES:
        dist = np.minimum(dist, _entry_distance(origin, directions, lo, hi))
    if rng is not None:
        sigma = spec.noise_a_m + spec.noise_b_per_m * np.maximum(dist - spec.min_range_m, 0.0) ** 2
        dist = dist + rng.normal(0.0, 1.0, dist.shape) * sigma
    return np.where(dist >= spec.max_range_m, spec.max_range_m, dist)


def _sensor_rays(spec: SensorSpec, x: float, y: float, yaw: float) -> tuple[np.ndarray, np.ndarray]:
    """Return the sensor origin and world-frame unit ray directions, as ranges_to_points places them."""
    origin, _, ends = ranges_to_points(spec, np.full(spec.n_rays, spec.max_range_m), x, y, yaw)
    return origin, (ends - origin) / spec.max_range_m


def _exit_distance(origin: np.ndarray, d: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Return how far each ray from inside the box [lo, hi] travels before leaving it."""
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(d > 0, (hi - origin) / d, np.where(d < 0, (lo - origin) / d, np.inf))
    return t.min(axis=1)


def _entry_distance(origin: np.ndarray, d: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Return where each ray enters the solid box [lo, hi] (slab method), inf if it misses."""
    with np.errstate(divide="ignore", invalid="ignore"):
        t1, t2 = (lo - origin) / d, (hi - origin) / d
    t_near = np.nan_to_num(np.minimum(t1, t2), nan=-np.inf).max(axis=1)
    t_far = np.nan_to_num(np.maximum(t1, t2), nan=np.inf).min(axis=1)
    return np.where((t_near <= t_far) & (t_near > 0), t_near, np.inf)


def bench_integrate(n_frames: int = 50, resolution_m: float = 0.05) -> dict:
    """Return timing (ms) of VoxelMap.insert_scan for 80x60 room frames along a looping path."""
    spec = SensorSpec()
    rng = np.random.default_rng(0)
    vmap = VoxelMap(resolution_m=resolution_m)
    frames = []
    for k in range(n_frames + 1):
        a = 2.0 * math.pi * k / n_frames
        x, y, yaw = 0.5 + 1.2 * math.cos(a), 0.3 + 1.0 * math.sin(a), a * 3.0
        frames.append(ranges_to_points(spec, room_ranges(spec, x, y, yaw, rng), x, y, yaw))
    vmap.insert_scan(*frames[0])  # compiles (or loads) the numba kernels
    times_ms = []
    for origin, hits, ends in frames[1:]:
        t0 = time.perf_counter()
        vmap.insert_scan(origin, hits, ends)
        times_ms.append((time.perf_counter() - t0) * 1e3)
    return {
        "median_ms": float(np.median(times_ms)),
        "p90_ms": float(np.percentile(times_ms, 90)),
        "max_ms": float(np.max(times_ms)),
        "n_frames": n_frames,
        "rays_per_frame": spec.n_rays,
        "known_voxels": vmap.count_known(),
    }


if __name__ == "__main__":
    print(bench_integrate())
