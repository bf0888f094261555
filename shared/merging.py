"""Map merging (thesis §4.2.1–4.2.2): cloud frames, the frame transforms of eq. 4.1, and the filter that
keeps other robots (dynamic obstacles) out of a static map."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from shared.geometry import Pose2D


@dataclass(frozen=True)
class CloudFrame:
    """One integrated depth frame, in the sending robot's own frame (metres)."""

    robot: str
    seq: int
    stamp_s: float
    origin: np.ndarray  # (3,) sensor origin
    hits: np.ndarray  # (N, 3) returns
    ends: np.ndarray  # (M, 3) ends of rays with no return: they only clear space
    pose: Pose2D  # robot base pose when the frame was taken

    def transformed(self, T: Pose2D) -> CloudFrame:
        """Return the frame in another frame: eq. 4.1, ``root_cloud = T_root_robot · robot_cloud``."""
        return CloudFrame(
            self.robot,
            self.seq,
            self.stamp_s,
            T.transform_points(self.origin[None, :])[0],
            T.transform_points(self.hits),
            T.transform_points(self.ends),
            T.compose(self.pose),
        )


def relative_transform(initial_root: Pose2D, initial_robot: Pose2D) -> Pose2D:
    """Return T_root_robot from both robots' initial poses in a common (fleet) frame."""
    return initial_root.inverse().compose(initial_robot)


def near_robots(
    points: np.ndarray, robots_xy: list[tuple[float, float]], radius_m: float, height_m: float
) -> np.ndarray:
    """Return a bool mask of the (N, 3) points inside any robot's cylinder (radius, height)."""
    near = np.zeros(len(points), dtype=bool)
    if len(points) == 0 or not robots_xy:
        return near
    # Only robots whose cylinder reaches the points' box can hold one (most of a large fleet is far away).
    # (Column by column: NumPy's axis-0 reduction of an (N, 2) view is eight times slower.)
    px, py = points[:, 0], points[:, 1]
    x_lo, x_hi, y_lo, y_hi = px.min(), px.max(), py.min(), py.max()
    for x, y in robots_xy:
        if not (x_lo - radius_m <= x <= x_hi + radius_m and y_lo - radius_m <= y <= y_hi + radius_m):
            continue
        near |= (np.hypot(points[:, 0] - x, points[:, 1] - y) <= radius_m) & (points[:, 2] <= height_m)
    return near


def split_robot_hits(
    origin: np.ndarray,
    hits: np.ndarray,
    robots_xy: list[tuple[float, float]],
    radius_m: float,
    height_m: float,
    pullback_m: float = 0.1,
) -> tuple[np.ndarray, np.ndarray]:
    """Split returns into (static hits, free-only ends). A return inside another robot's body cylinder is
    a dynamic obstacle: its ray still clears space, but stops ``pullback_m`` short of the body and marks
    nothing occupied, so passing robots never become walls in the map (thesis Fig. 5.14)."""
    on_robot = near_robots(hits, robots_xy, radius_m, height_m)
    if not on_robot.any():
        return hits, np.zeros((0, 3), dtype=hits.dtype)
    dyn = hits[on_robot]
    d = dyn - origin
    n = np.linalg.norm(d, axis=1, keepdims=True)
    keep = n[:, 0] > pullback_m
    free_ends = origin + d[keep] * (1.0 - pullback_m / n[keep])
    return hits[~on_robot], free_ends.astype(hits.dtype)
