"""The depth sensor model shared by the simulator (which casts the rays) and the robot (which turns
ranges back into points). Frame: x forward, y left, z up, origin at the sensor."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np


@dataclass(frozen=True)
class SensorSpec:
    """A Kinect-like pinhole depth sensor. Ranges are distances along each ray, in metres."""

    hfov_deg: float = 57.0
    vfov_deg: float = 43.0
    width_px: int = 80
    height_px: int = 60
    min_range_m: float = 0.45
    max_range_m: float = 3.0
    mount_height_m: float = 0.35
    mount_forward_m: float = 0.05
    # Kinect-style axial noise: sigma = a + b * (r - min_range)^2, in metres.
    noise_a_m: float = 0.0015
    noise_b_per_m: float = 0.0019

    def __post_init__(self) -> None:
        if not (0 < self.hfov_deg < 180 and 0 < self.vfov_deg < 180):
            raise ValueError("sensor field of view must be in (0, 180) degrees")
        if self.width_px < 1 or self.height_px < 1:
            raise ValueError("sensor resolution must be at least 1x1")
        if not (0 <= self.min_range_m < self.max_range_m):
            raise ValueError("sensor needs 0 <= min_range_m < max_range_m")

    @property
    def n_rays(self) -> int:
        """Return the number of rays per frame."""
        return self.width_px * self.height_px


@lru_cache(maxsize=16)
def _ray_directions_cached(spec: SensorSpec) -> np.ndarray:
    tan_h = math.tan(math.radians(spec.hfov_deg) / 2.0)
    tan_v = math.tan(math.radians(spec.vfov_deg) / 2.0)
    u = (np.arange(spec.width_px) + 0.5) / spec.width_px * 2.0 - 1.0  # -1 (left) .. 1 (right)
    v = (np.arange(spec.height_px) + 0.5) / spec.height_px * 2.0 - 1.0  # -1 (top) .. 1 (bottom)
    uu, vv = np.meshgrid(u, v)  # (H, W): row-major image order
    d = np.stack([np.ones_like(uu), -uu * tan_h, -vv * tan_v], axis=-1).reshape(-1, 3)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    d.setflags(write=False)
    return d


def ray_directions(spec: SensorSpec) -> np.ndarray:
    """Return the (H*W, 3) unit ray directions in the sensor frame, image rows top to bottom."""
    return _ray_directions_cached(spec)


def sensor_pose_in_base(spec: SensorSpec) -> tuple[float, float]:
    """Return the sensor's (forward offset, height) on the robot base, in metres."""
    return spec.mount_forward_m, spec.mount_height_m


def ranges_to_points(
    spec: SensorSpec, ranges_m: np.ndarray, base_x: float, base_y: float, base_yaw: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Turn one frame of ranges into map-frame geometry for a robot base at (x, y, yaw).

    Returns (origin (3,), hits (N, 3), max_range_ends (M, 3)): hits are returns inside
    [min_range, max_range); a reading >= max_range is "no return", and its ray end at max range only
    clears space. Readings below min_range (0 = invalid) are dropped.
    """
    r = np.asarray(ranges_m, dtype=np.float64).reshape(-1)
    d = ray_directions(spec)
    if r.shape[0] != d.shape[0]:
        raise ValueError(f"frame has {r.shape[0]} ranges, sensor has {d.shape[0]} rays")
    c, s = math.cos(base_yaw), math.sin(base_yaw)
    origin = np.array(
        [base_x + c * spec.mount_forward_m, base_y + s * spec.mount_forward_m, spec.mount_height_m]
    )
    world_d = np.empty_like(d)
    world_d[:, 0] = c * d[:, 0] - s * d[:, 1]
    world_d[:, 1] = s * d[:, 0] + c * d[:, 1]
    world_d[:, 2] = d[:, 2]
    hit = (r >= spec.min_range_m) & (r < spec.max_range_m)
    miss = r >= spec.max_range_m
    hits = origin + world_d[hit] * r[hit, None]
    ends = origin + world_d[miss] * spec.max_range_m
    return origin, hits, ends
