"""Exploration boundaries: an axis-aligned box in some frame (fleet or root), seen from a robot's frame.

A robot's start yaw rarely matches the frame the operator gave the area in, so in the robot's own frame the
area is a rotated box. Algorithm 1 runs over the box's local bounding volume and masks out what lies
outside the real, rotated area.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from shared.geometry import Aabb, Pose2D


@dataclass(frozen=True)
class Boundary:
    """``box`` is axis-aligned in frame B; ``T_local_box`` maps frame B into the robot's local frame."""

    box: Aabb
    T_local_box: Pose2D = Pose2D()

    def aabb_local(self) -> Aabb:
        """Return the axis-aligned bound of the area in the local frame."""
        return self.box.transformed(self.T_local_box)

    def contains_xy(self, pts_local: np.ndarray) -> np.ndarray:
        """Return a bool mask of which local (N, 2+) points lie inside the area, in plan."""
        p = self.T_local_box.inverse().transform_points(np.asarray(pts_local, dtype=np.float64)[:, :2])
        lo, hi = self.box.lo, self.box.hi
        return (p[:, 0] >= lo[0]) & (p[:, 0] <= hi[0]) & (p[:, 1] >= lo[1]) & (p[:, 1] <= hi[1])

    def column_mask(self, origin_m: np.ndarray, resolution_m: float, shape_xy: tuple[int, int]) -> np.ndarray:
        """Return a bool (nx, ny) mask of grid columns whose centres lie inside the area (read-only: the
        same grid asked again, as every planning round does, gets the same array back)."""
        origin = (float(origin_m[0]), float(origin_m[1]))
        return _column_mask(self, origin, float(resolution_m), (int(shape_xy[0]), int(shape_xy[1])))

    def widened_to(self, x_local: float, y_local: float, margin_m: float) -> Boundary:
        """Return the boundary grown so that a square of half-side ``margin_m`` around the local point fits
        (Fig. 4.15: the client widens the area so a server goal can be accepted)."""
        bx, by = self.T_local_box.inverse().transform_point(x_local, y_local)
        if self.box.contains(bx, by, margin_m=-margin_m):
            return self
        return Boundary(self.box.union_point(bx, by, margin_m), self.T_local_box)


# Masks of the last few grids (a robot's planning grid and its frontier area; a server's merged map).
_COLUMN_MASK_CACHE_SIZE = 8


@functools.lru_cache(maxsize=_COLUMN_MASK_CACHE_SIZE)
def _column_mask(boundary: Boundary, origin: tuple[float, float], resolution_m: float,
                 shape_xy: tuple[int, int]) -> np.ndarray:
    """Return ``Boundary.column_mask`` computed afresh, read-only."""
    nx, ny = shape_xy
    xs = origin[0] + (np.arange(nx) + 0.5) * resolution_m
    ys = origin[1] + (np.arange(ny) + 0.5) * resolution_m
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    mask = boundary.contains_xy(np.stack([gx.ravel(), gy.ravel()], axis=1)).reshape(nx, ny)
    mask.flags.writeable = False
    return mask
