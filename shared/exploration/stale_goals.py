"""Dropping candidate goals that stay unexplored after the depth sensor has looked at them.

A cluster that is still "unexplored" ``stale_after_s`` after the sensor first looked at it holds voxels
that pose could not see (behind an obstacle's surface, under a sphere, in a wall corner). Visiting it would
cost a trip and a scan for nothing, so it joins the unreachable set instead (reason: observed-unexplorable).

"Looked at" is strict (issue 13: being near is not enough). From a sensor pose, a goal counts as in view
when its centre lies in the sensor's field of view, between its minimum range and ``near_m`` (by default the
sensor's maximum range: its rays reach that far), and the straight line from the sensor to the goal's
cluster crosses only known-free voxels of the map in use (``goals_in_view``). A robot that merely drives
past a doorway, looking along the corridor, does not look at the frontier behind the doorway, so that
frontier is kept.

The wait after the first look is not a look time: one depth frame from a pose in view sends rays into the
cluster's box (80 x 60 rays over 57 x 43 degrees: 4 cm apart at 3 m, finer than a cluster), but the frame
reaches the map in use some time after the pose was read (the robot's map within a depth period, the
server's after the cloud's trip). ``stale_after_s`` covers that delay, so the verdict reads a map that holds
the look. The callers run at about 1 Hz: a goal goes at the first call at least that long after its look.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from shared.exploration.goal_set import DropReason, GoalSet
from shared.geometry import Pose2D
from shared.mapping import FREE
from shared.mapping.voxel_map import VoxelMap
from shared.sensor import SensorSpec

# Goals are matched across calls on a 1 cm lattice (keys per metre).
KEY_PER_M = 100
# Sim times are sums of steps: a wait of exactly stale_after_s may read a hair shorter (s).
TIME_TOLERANCE_S = 1e-6
# Samples along a line of sight per voxel edge (2: the line skips no voxel but by a corner).
SIGHT_SAMPLES_PER_VOXEL = 2


@dataclass(frozen=True)
class StaleGoalSettings:
    """The farthest range (m) a look counts from, and how long (s) after its first look a goal that is still
    a candidate is dropped."""

    near_m: float = SensorSpec.max_range_m  # the depth sensor's reach
    stale_after_s: float = 1.0  # > the map's delay behind the sensor (5 Hz frames, cloud latency < 1 s)


def goals_in_view(
    goals: np.ndarray,
    poses: list[Pose2D],
    vmap: VoxelMap,
    sensor: SensorSpec,
    max_range_m: float,
    cluster_size_m: tuple[float, float, float],
) -> np.ndarray:
    """Return a bool (K,) per goal (K, 3): does some sensor pose (the robot bases ``poses``) look at it?

    In view: the centre is inside the horizontal and vertical field of view, at a range in
    [sensor.min_range_m, min(max_range_m, sensor.max_range_m)], and every sample of the line from the
    sensor to where it enters the goal's cluster box lies in a known-FREE voxel of ``vmap``."""
    goals = np.asarray(goals, dtype=np.float64).reshape(-1, 3)
    seen = np.zeros(len(goals), dtype=bool)
    if len(goals) == 0:
        return seen
    far_m = min(max_range_m, sensor.max_range_m)
    half_h, half_v = math.radians(sensor.hfov_deg) / 2.0, math.radians(sensor.vfov_deg) / 2.0
    half_box = 0.5 * np.asarray(cluster_size_m, dtype=np.float64)
    step_m = vmap.resolution_m / SIGHT_SAMPLES_PER_VOXEL
    for p in poses:
        c, s = math.cos(p.yaw), math.sin(p.yaw)
        origin = np.array([p.x + sensor.mount_forward_m * c, p.y + sensor.mount_forward_m * s,
                           sensor.mount_height_m])
        v = goals - origin
        dist = np.linalg.norm(v, axis=1)
        bearing = np.arctan2(v[:, 1], v[:, 0]) - p.yaw
        bearing = np.abs((bearing + math.pi) % (2.0 * math.pi) - math.pi)
        elevation = np.abs(np.arctan2(v[:, 2], np.hypot(v[:, 0], v[:, 1])))
        cand = ~seen & (dist >= sensor.min_range_m) & (dist <= far_m)
        cand &= (bearing <= half_h) & (elevation <= half_v)
        ks = np.flatnonzero(cand)
        if len(ks):
            seen[ks] = _clear_lines(origin, goals[ks], dist[ks], half_box, step_m, vmap)
    return seen


def _clear_lines(
    origin: np.ndarray, goals: np.ndarray, dist_m: np.ndarray, half_box: np.ndarray, step_m: float,
    vmap: VoxelMap,
) -> np.ndarray:
    """Return a bool (K,) per goal (K, 3): does the line from ``origin`` cross only FREE voxels until it
    enters the goal's cluster box (half extents ``half_box``)? Samples every ``step_m`` from ``step_m`` on,
    as ``np.arange(step_m, dist, step_m)`` would, all lines in one map lookup."""
    counts = np.maximum(np.ceil((dist_m - step_m) / step_m), 0).astype(np.int64)
    line = np.repeat(np.arange(len(goals)), counts)
    first = np.cumsum(counts) - counts
    i = np.arange(counts.sum()) - np.repeat(first, counts)
    t = (step_m + i * step_m) / dist_m[line]
    pts = origin[None, :] + t[:, None] * (goals[line] - origin[None, :])
    outside = np.any(np.abs(pts - goals[line]) > half_box[None, :], axis=1)
    blocked = np.zeros(len(goals), dtype=np.int64)
    if outside.any():
        not_free = vmap.states_at(pts[outside]) != FREE
        blocked = np.bincount(line[outside][not_free], minlength=len(goals))
    return blocked == 0


class StaleGoalFilter:
    """Remembers, per candidate goal, when the sensor first looked at it (see the module's doc).

    Called without a map (or with bare (x, y) positions), it cannot tell what the sensor looked at, so it
    drops nothing: being near a goal is no evidence against it."""

    def __init__(
        self,
        near_m: float = StaleGoalSettings.near_m,
        stale_after_s: float = StaleGoalSettings.stale_after_s,
        sensor: SensorSpec | None = None,
        cluster_size_m: tuple[float, float, float] = (0.25, 0.25, 0.25),
    ) -> None:
        self.near_m = near_m
        self.stale_after_s = stale_after_s
        self.sensor = sensor or SensorSpec()
        self.cluster_size_m = cluster_size_m
        self._first_look_s: dict[tuple[int, int, int], float] = {}
        self._last_s: float | None = None

    def update(
        self,
        goals: np.ndarray,
        robots: list,
        now_s: float,
        unreachable: GoalSet,
        vmap: VoxelMap | None = None,
    ) -> int:
        """Record the goals in view of a robot's sensor now (``robots``: base poses, Pose2D); mark those
        first looked at ``stale_after_s`` ago or more, and still candidates, unreachable
        (observed-unexplorable). Return how many goals were marked."""
        if self._last_s is not None and now_s < self._last_s:
            return 0  # out of time order (a clockless caller): judge nothing, keep the clock
        self._last_s = now_s
        poses = [r for r in robots if isinstance(r, Pose2D)]
        if len(goals) == 0 or not poses or vmap is None:
            return 0
        seen = goals_in_view(goals, poses, vmap, self.sensor, self.near_m, self.cluster_size_m)
        marked = 0
        for goal, in_view in zip(goals, seen, strict=True):
            key = goal_key(goal)
            first_s = self._first_look_s.get(key)
            if first_s is None and in_view:
                self._first_look_s[key] = now_s
            elif first_s is not None and now_s - first_s >= self.stale_after_s - TIME_TOLERANCE_S:
                marked += int(unreachable.add(goal, DropReason.OBSERVED_UNEXPLORABLE))
        return marked

    def was_seen(self, goal: np.ndarray) -> bool:
        """Return True when ``goal`` was in view of the sensor at some call."""
        return goal_key(goal) in self._first_look_s


def goal_key(goal: np.ndarray) -> tuple[int, int, int]:
    """Return the goal's key on the KEY_PER_M lattice."""
    return tuple(int(round(float(v) * KEY_PER_M)) for v in goal[:3])  # type: ignore[return-value]
