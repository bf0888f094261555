"""Algorithm 5's back-out escape (line 9): when the robot's own cell is blocked on the inflated grid, it
first moves to the nearest free cell, far enough to clear the blocked cell, driving backwards if that cell
lies behind it."""

from __future__ import annotations

import math

import numpy as np

from shared.geometry import Pose2D
from shared.planning.grid import nearest_free_cell


def escape_cell(blocked: np.ndarray, start: tuple[int, int], radius_cells: int) -> tuple[int, int] | None:
    """Return the free cell nearest the blocked ``start`` within ``radius_cells``, None if there is none."""
    return nearest_free_cell(blocked, start, radius_cells)


def back_out_move(
    pose: Pose2D, escape_xy: tuple[float, float], min_escape_m: float
) -> tuple[tuple[float, float], bool]:
    """Return (target, reverse): the escape point pushed out to at least ``min_escape_m`` from the robot,
    and whether it lies behind the robot (so the robot backs out instead of turning round first)."""
    dx, dy = escape_xy[0] - pose.x, escape_xy[1] - pose.y
    d = math.hypot(dx, dy)
    if d < min_escape_m:
        scale = min_escape_m / max(d, 1e-6)  # 1 µm floor: an escape point at the centre has no direction
        escape_xy = (pose.x + dx * scale, pose.y + dy * scale)
    bearing = math.atan2(dy, dx) - pose.yaw
    return escape_xy, math.cos(bearing) < 0.0
