"""The ground truth that a reference strategy (the oracle) may use, as an interface with no I/O.

The runner fills it from the simulator (``sim/world_knowledge.py``): the true explorable volume, the floor a
robot can reach, a ray caster through the true geometry, every robot's start, and a cache for plans made
from them. Strategies that compete never get one.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable
from typing import Protocol

import numpy as np

from shared.evaluation import ExplorableVolume
from shared.mapping.observed_kernels import mark_scans
from shared.sensor import SensorSpec, ray_directions

# Poses whose rays are cast in one call when sweeping frames (4,800 rays each: ~2 M rays, ~25 MB).
FRAMES_PER_CAST = 400


class Raycaster(Protocol):
    """Casts rays through the true geometry."""

    def cast(self, origins: np.ndarray, dirs: np.ndarray) -> np.ndarray:
        """Return the distance (m) along each unit ray (N, 3) from its origin (N, 3) to the first hit."""
        ...


class WorldKnowledge(ABC):
    """The true world, seen through what a planner needs of it."""

    sensor: SensorSpec  # the noise-free sensor model the truth was swept with
    floor_cell_m: float  # the edge of a reachable-floor cell

    @abstractmethod
    def explorable_volume(self) -> ExplorableVolume:
        """Return the voxels any reachable pose can observe (the scoring's ground truth)."""

    @abstractmethod
    def reachable_floor(self, clearance_m: float) -> tuple[np.ndarray, np.ndarray]:
        """Return (bool mask of floor cells, lower-left corner xy in metres) that a robot centre with
        ``clearance_m`` to every obstacle reaches from the starts."""

    @abstractmethod
    def raycaster(self) -> Raycaster:
        """Return a ray caster through the true geometry."""

    @abstractmethod
    def memo(self, key: tuple, compute: Callable[[], np.ndarray]) -> np.ndarray:
        """Return ``compute()``, or the array stored for ``key`` and this world by an earlier call."""

    def fleet_starts(self) -> np.ndarray | None:
        """Return every robot's start in the world, (R, 3) rows (x m, y m, yaw rad) in the robots' order, or
        None when the fleet is not known (then a robot plans for itself alone)."""
        return None

    def observed(self, poses: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return what one noise-free frame from each robot base pose (P, 3: x, y, yaw) observes, as CSR
        rows: pose k sees the explorable voxels ``indices[indptr[k]:indptr[k + 1]]`` (flat indices into
        ``explorable_volume().mask``), integrated as the robots' maps integrate frames."""
        vol = self.explorable_volume()
        poses = np.asarray(poses, dtype=float).reshape(-1, 3)
        rows: list[np.ndarray] = []
        caster = self.raycaster()
        for b in range(0, len(poses), FRAMES_PER_CAST):
            rows += _observed_batch(caster, self.sensor, vol, poses[b : b + FRAMES_PER_CAST])
        indptr = np.zeros(len(poses) + 1, dtype=np.int64)
        indptr[1:] = np.cumsum([len(r) for r in rows])
        indices = np.concatenate(rows) if rows else np.zeros(0, dtype=np.int32)
        return indptr, indices.astype(np.int32)

    def observed_union(self, poses: np.ndarray) -> np.ndarray:
        """Return a flat bool mask over ``explorable_volume().mask``: what any of the frames observes."""
        seen = np.zeros(self.explorable_volume().mask.size, dtype=bool)
        _, indices = self.observed(poses)
        seen[indices] = True
        return seen


def _observed_batch(
    caster: Raycaster, sensor: SensorSpec, vol: ExplorableVolume, poses: np.ndarray
) -> list[np.ndarray]:
    """Return per pose of one cast batch the flat explorable indices its frame observes."""
    dirs = ray_directions(sensor)
    n = len(dirs)
    c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
    origins = np.column_stack(
        [poses[:, 0] + c * sensor.mount_forward_m, poses[:, 1] + s * sensor.mount_forward_m,
         np.full(len(poses), sensor.mount_height_m)]
    )
    wx = c[:, None] * dirs[None, :, 0] - s[:, None] * dirs[None, :, 1]
    wy = s[:, None] * dirs[None, :, 0] + c[:, None] * dirs[None, :, 1]
    wz = np.broadcast_to(dirs[None, :, 2], wx.shape)
    world_dirs = np.stack([wx, wy, wz], axis=-1).reshape(-1, 3)
    t = np.asarray(caster.cast(np.repeat(origins, n, axis=0), world_dirs), dtype=np.float64)
    t = t.reshape(len(poses), n)
    res = vol.resolution_m
    lo = np.asarray(vol.lo_index, dtype=np.int64)
    shape = np.asarray(vol.mask.shape, dtype=np.int64)
    reach_cells = int(math.ceil((sensor.max_range_m + sensor.mount_forward_m) / res)) + 1
    out = []
    for k in range(len(poses)):
        # A window of the evaluation box round the pose, as far as the sensor reaches.
        centre = np.floor(origins[k, :2] / res).astype(np.int64)
        w_lo = np.maximum(np.append(centre - reach_cells, lo[2]), lo)
        w_hi = np.minimum(np.append(centre + reach_cells + 1, lo[2] + shape[2]), lo + shape)
        if np.any(w_hi <= w_lo):
            out.append(np.zeros(0, dtype=np.int32))
            continue
        known = np.zeros(tuple(int(v) for v in w_hi - w_lo), dtype=bool)
        mark_scans(known, w_lo, w_hi, res, origins[k : k + 1], c[k : k + 1], s[k : k + 1], dirs, t[k : k + 1],
                   sensor.min_range_m, sensor.max_range_m)
        ix, iy, iz = np.nonzero(known)
        off = w_lo - lo
        flat = np.ravel_multi_index((ix + off[0], iy + off[1], iz + off[2]), vol.mask.shape)
        out.append(flat[vol.mask.reshape(-1)[flat]].astype(np.int32))
    return out
