"""Planar rigid transforms (SE(2) lifted to 3D points) and axis-aligned boxes.

Frames: every robot maps in its own frame, whose origin is its start pose. The server works in the root
robot's frame. ``T_a_b`` maps coordinates in frame b into frame a (eq. 4.1: p_root = T_root_robot p_robot).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def wrap_angle(a_rad: float) -> float:
    """Return the angle wrapped to [-pi, pi)."""
    return (a_rad + math.pi) % (2.0 * math.pi) - math.pi


@dataclass(frozen=True)
class Pose2D:
    """A planar pose: position in metres, heading in radians (counter-clockwise from +x)."""

    x: float = 0.0
    y: float = 0.0
    yaw: float = 0.0

    def compose(self, other: Pose2D) -> Pose2D:
        """Return self ∘ other: ``other`` expressed in self's parent frame."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return Pose2D(
            self.x + c * other.x - s * other.y,
            self.y + s * other.x + c * other.y,
            wrap_angle(self.yaw + other.yaw),
        )

    def inverse(self) -> Pose2D:
        """Return the inverse transform."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return Pose2D(-c * self.x - s * self.y, s * self.x - c * self.y, wrap_angle(-self.yaw))

    def transform_points(self, pts: np.ndarray) -> np.ndarray:
        """Map an (N, 2) or (N, 3) array from the child frame into the parent frame; z is kept."""
        pts = np.asarray(pts, dtype=np.float64)
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        out = pts.copy()
        out[..., 0] = self.x + c * pts[..., 0] - s * pts[..., 1]
        out[..., 1] = self.y + s * pts[..., 0] + c * pts[..., 1]
        return out

    def transform_point(self, x: float, y: float) -> tuple[float, float]:
        """Map one (x, y) from the child frame into the parent frame."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return self.x + c * x - s * y, self.y + s * x + c * y

    def distance_to(self, x: float, y: float) -> float:
        """Return the planar distance from this pose's position to (x, y), in metres."""
        return math.hypot(x - self.x, y - self.y)

    def as_tuple(self) -> tuple[float, float, float]:
        """Return (x, y, yaw)."""
        return (self.x, self.y, self.yaw)


@dataclass(frozen=True)
class Aabb:
    """An axis-aligned box in metres, ``lo`` and ``hi`` as (x, y, z)."""

    lo: tuple[float, float, float]
    hi: tuple[float, float, float]

    def __post_init__(self) -> None:
        if len(self.lo) != 3 or len(self.hi) != 3:
            raise ValueError("Aabb corners need 3 coordinates")
        if not all(math.isfinite(v) for v in (*self.lo, *self.hi)):
            raise ValueError("Aabb corners must be finite")
        if any(h <= lo for lo, h in zip(self.lo, self.hi, strict=True)):
            raise ValueError(f"Aabb max must exceed min on every axis: {self.lo} .. {self.hi}")

    def contains(self, x: float, y: float, z: float | None = None, margin_m: float = 0.0) -> bool:
        """Return True when the point lies inside the box grown by ``margin_m``."""
        inside = (self.lo[0] - margin_m <= x <= self.hi[0] + margin_m) and (
            self.lo[1] - margin_m <= y <= self.hi[1] + margin_m
        )
        if z is not None:
            inside = inside and (self.lo[2] - margin_m <= z <= self.hi[2] + margin_m)
        return inside

    def union_point(self, x: float, y: float, margin_m: float) -> Aabb:
        """Return the smallest box holding this box and a square of half-side ``margin_m`` around (x, y)."""
        return Aabb(
            (min(self.lo[0], x - margin_m), min(self.lo[1], y - margin_m), self.lo[2]),
            (max(self.hi[0], x + margin_m), max(self.hi[1], y + margin_m), self.hi[2]),
        )

    def transformed(self, T: Pose2D) -> Aabb:
        """Return the axis-aligned bound of this box after the planar transform T."""
        corners = np.array([[x, y] for x in (self.lo[0], self.hi[0]) for y in (self.lo[1], self.hi[1])])
        c = T.transform_points(corners)
        return Aabb(
            (float(c[:, 0].min()), float(c[:, 1].min()), self.lo[2]),
            (float(c[:, 0].max()), float(c[:, 1].max()), self.hi[2]),
        )

    @property
    def size(self) -> tuple[float, float, float]:
        """Return the edge lengths in metres."""
        return tuple(h - lo for lo, h in zip(self.lo, self.hi, strict=True))  # type: ignore[return-value]


MIN_SEGMENT_M2 = 1e-12  # a segment's squared length floor (m^2): a repeated point is a segment of none


def polyline_projections(points: np.ndarray, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return, for (M, 2) points ``xy`` and the segments of the (N >= 2, 2) polyline ``points``, the
    parameter t in [0, 1] of each point's projection on each segment and its distance there, both (M, N-1)."""
    a, ab = points[:-1], np.diff(points, axis=0)
    length2 = np.maximum((ab * ab).sum(axis=1), MIN_SEGMENT_M2)
    rel = np.asarray(xy, dtype=float).reshape(-1, 2)[:, None, :] - a[None, :, :]
    t = np.clip((rel * ab[None]).sum(axis=2) / length2[None], 0.0, 1.0)
    return t, np.sqrt(((rel - t[..., None] * ab[None]) ** 2).sum(axis=2))
