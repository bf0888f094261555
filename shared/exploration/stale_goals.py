"""Dropping candidate goals that stay unexplored although the sensor has looked at them for a while.

A cluster that is still "unexplored" after the depth sensor looked at it for ``stale_after_s`` holds voxels
no pose can see (behind an obstacle's surface, under a sphere, in a wall corner). Visiting it would cost a
trip and a scan for nothing, so it joins the unreachable set instead (reason: observed-unexplorable).

"Looked at" is strict (issue 13: being near is not enough). From a sensor pose, a goal counts as in view
when its centre lies in the sensor's field of view, between its minimum range and ``near_m``, and the
straight line from the sensor to the goal's cluster crosses only known-free voxels of the map in use
(``goals_in_view``). A robot that merely drives past a doorway, looking along the corridor, does not look
at the frontier behind the doorway, so that frontier is kept.

The time is accounted between calls: at each call, the time since the previous one, but at most
``MAX_LOOK_PER_CALL_S``, goes to the goals in view now (the callers run at about 1 Hz, so this samples
the time in view; a long gap between calls is no evidence of a long look).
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
# Samples along a line of sight per voxel edge (2: the line skips no voxel but by a corner).
SIGHT_SAMPLES_PER_VOXEL = 2
# The most look time one call accounts (s): the callers' period (a robot reconsiders its goal at 1 Hz).
MAX_LOOK_PER_CALL_S = 1.0


@dataclass(frozen=True)
class StaleGoalSettings:
    """The farthest range (m) a look counts from, and for how long (s) a goal must have been looked at."""

    near_m: float = 1.5
    stale_after_s: float = 3.0  # about three separate looks (MAX_LOOK_PER_CALL_S each)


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
        for k in np.flatnonzero(cand):
            seen[k] = _clear_line(origin, goals[k], dist[k], half_box, step_m, vmap)
    return seen


def _clear_line(
    origin: np.ndarray, goal: np.ndarray, dist_m: float, half_box: np.ndarray, step_m: float, vmap: VoxelMap
) -> bool:
    """Return True when the line from ``origin`` to ``goal`` crosses only FREE voxels until it enters the
    goal's cluster box (half extents ``half_box``)."""
    t = np.arange(step_m, dist_m, step_m) / dist_m
    pts = origin[None, :] + t[:, None] * (goal - origin)[None, :]
    outside = np.any(np.abs(pts - goal[None, :]) > half_box[None, :], axis=1)
    pts = pts[outside]
    return bool(len(pts) == 0 or np.all(vmap.states_at(pts) == FREE))


class StaleGoalFilter:
    """Accumulates, per candidate goal, the time the sensor spent looking at it (see the module's doc).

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
        self._seen_s: dict[tuple[int, int, int], float] = {}
        self._last_s: float | None = None

    def update(
        self,
        goals: np.ndarray,
        robots: list,
        now_s: float,
        unreachable: GoalSet,
        vmap: VoxelMap | None = None,
    ) -> int:
        """Account the time since the last call to the goals in view of a robot's sensor (``robots``: base
        poses, Pose2D); mark those looked at long enough unreachable (observed-unexplorable). Return how
        many goals were marked."""
        if self._last_s is not None and now_s < self._last_s:
            return 0  # out of time order (a clockless caller): account nothing, keep the clock
        dt = 0.0 if self._last_s is None else min(now_s - self._last_s, MAX_LOOK_PER_CALL_S)
        self._last_s = now_s
        poses = [r for r in robots if isinstance(r, Pose2D)]
        if len(goals) == 0 or not poses or vmap is None:
            return 0
        marked = 0
        seen = goals_in_view(goals, poses, vmap, self.sensor, self.near_m, self.cluster_size_m)
        for goal in goals[seen]:
            key = goal_key(goal)
            self._seen_s[key] = self._seen_s.get(key, 0.0) + dt  # a first look (dt 0) is recorded too
            if dt > 0.0 and self._seen_s[key] >= self.stale_after_s:
                marked += int(unreachable.add(goal, DropReason.OBSERVED_UNEXPLORABLE))
        return marked

    def note_view(self, goals: np.ndarray, pose: Pose2D, vmap: VoxelMap) -> None:
        """Record (with no time) which of ``goals`` the sensor at ``pose`` looks at now."""
        seen = goals_in_view(goals, [pose], vmap, self.sensor, self.near_m, self.cluster_size_m)
        for goal in np.asarray(goals)[seen]:
            self._seen_s.setdefault(goal_key(goal), 0.0)

    def was_seen(self, goal: np.ndarray) -> bool:
        """Return True when ``goal`` was in view of the sensor at some call."""
        return goal_key(goal) in self._seen_s


def goal_key(goal: np.ndarray) -> tuple[int, int, int]:
    """Return the goal's key on the KEY_PER_M lattice."""
    return tuple(int(round(float(v) * KEY_PER_M)) for v in goal[:3])  # type: ignore[return-value]
