"""A tiny analytic world for exploration tests: a floor and a square room's walls, scanned by the real
sensor model (ranges cast analytically, turned into points by shared.sensor)."""

from __future__ import annotations

import math

import numpy as np

from shared.mapping.voxel_map import VoxelMap
from shared.sensor import SensorSpec, ranges_to_points, ray_directions

SENSOR = SensorSpec(width_px=40, height_px=30)


def ranges(x: float, y: float, yaw: float, half_m: float = 2.5, boxes=(), sensor: SensorSpec = SENSOR):
    """Return the sensor's ranges from base pose (x, y, yaw) in a room |x|, |y| <= half_m with a floor at
    z = 0 and axis-aligned ``boxes`` ((lo3, hi3), ...)."""
    d = ray_directions(sensor)
    c, s = math.cos(yaw), math.sin(yaw)
    w = np.column_stack([c * d[:, 0] - s * d[:, 1], s * d[:, 0] + c * d[:, 1], d[:, 2]])
    o = np.array([x + c * sensor.mount_forward_m, y + s * sensor.mount_forward_m, sensor.mount_height_m])
    t = np.full(len(w), np.inf)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(w[:, 2] < 0, -o[2] / w[:, 2], t)
        for axis in (0, 1):
            for wall in (-half_m, half_m):
                tw = (wall - o[axis]) / w[:, axis]
                t = np.where((tw > 0) & (tw < t), tw, t)
        for lo, hi in boxes:
            lo, hi = np.asarray(lo, float), np.asarray(hi, float)
            t1, t2 = (lo - o) / w, (hi - o) / w
            tn = np.nanmax(np.minimum(t1, t2), axis=1)
            tf = np.nanmin(np.maximum(t1, t2), axis=1)
            hit = (tn <= tf) & (tn > 0)
            t = np.where(hit & (tn < t), tn, t)
    return np.where(np.isfinite(t), np.minimum(t, sensor.max_range_m + 1.0), sensor.max_range_m + 1.0)


def scan(vmap: VoxelMap, x: float, y: float, yaw: float, **kw) -> None:
    """Integrate one frame from base pose (x, y, yaw)."""
    origin, hits, ends = ranges_to_points(SENSOR, ranges(x, y, yaw, **kw), x, y, yaw)
    vmap.insert_scan(origin, hits, ends)
