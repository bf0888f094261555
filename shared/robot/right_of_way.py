"""Right of way between robots that block each other (e.g. head-on in a corridor).

A robot whose look-ahead is stopped by another robot says so in its state message (``waiting_on``). The
robot it waits on yields: it drives to the nearest spot clear of the waiting robot's predicted path, holds
there until that robot has passed, and then takes up its own goal again. With no such spot on its own side
(a dead end), it makes way past the waiting robot. When two robots wait on each other, a robot without a goal
(one making way, or idle) has the right of way over one with a goal, which can back off; otherwise the one
whose name sorts first has it; so exactly one of them yields. Neither marks its goal unreachable: a robot in
the way is no fault of the goal.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from shared.planning.grid import OccupancyGrid2D, distance_to_mask_m


@dataclass(frozen=True)
class RightOfWaySettings:
    """When and where to yield; lengths in metres, times in seconds."""

    yield_after_s: float = 1.5  # how long a neighbour must have waited on this robot before it yields
    clear_of_path_m: float = 0.5  # this far off its path the other robot passes (look-ahead: 0.46)
    clear_of_robot_m: float = 0.8
    search_radius_m: float = 3.0
    path_horizon_m: float = 4.0
    pass_distance_m: float = 1.2  # the waiting robot has passed once it is this far away
    hold_max_s: float = 12.0
    # A spot the robot gets no nearer to (by spot_progress_m) for spot_stall_s is given up: its look-ahead
    # holds it on the way (a wall's end in the corridor it must sweep). The spots given up are kept out of
    # the choice for failed_spot_memory_s, within failed_spot_radius_m. Office, 3 robots, seed 4: a robot
    # in a doorway chose a spot 0.4 m away beside the wall's end four times over 50 s, never moved, and the
    # robot that wanted through waited on it all that time.
    spot_progress_m: float = 0.05
    spot_stall_s: float = 5.0
    failed_spot_radius_m: float = 0.3
    failed_spot_memory_s: float = 60.0


def must_yield(
    me: str, my_waiting_on: str, other: str, other_waiting_on: str, me_has_goal: bool = True,
    other_has_goal: bool = True,
) -> bool:
    """Return True when ``me`` must make way for ``other``: ``other`` waits on ``me``, unless the wait is
    mutual and ``me`` has the right of way: the one of the two without a goal has it (it is making way
    itself, e.g. out of a dead end that the other wants to enter), else the first in name order."""
    if other_waiting_on != me:
        return False
    if my_waiting_on != other:
        return True
    if me_has_goal != other_has_goal:
        return me_has_goal
    return not me < other


def polyline_points(points: list[tuple[float, float]], step_m: float, horizon_m: float) -> np.ndarray:
    """Return (N, 2) points every ``step_m`` along the polyline, up to ``horizon_m`` from its start."""
    out = [np.asarray(points[0], dtype=float)]
    left = horizon_m
    for a, b in zip(points[:-1], points[1:], strict=False):
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        seg = float(np.hypot(*(b - a)))
        take = min(seg, left)
        n = max(1, int(math.ceil(take / step_m)))
        if seg > 0:
            out.extend(a + (b - a) * (t * take / seg) for t in np.linspace(1.0 / n, 1.0, n))
        left -= take
        if left <= 0:
            break
    return np.array(out)


def yield_spot(
    grid: OccupancyGrid2D,
    blocked: np.ndarray,
    me_xy: tuple[float, float],
    other_xy: tuple[float, float],
    other_path_xy: np.ndarray,
    settings: RightOfWaySettings = RightOfWaySettings(),
) -> tuple[float, float] | None:
    """Return the free cell nearest ``me_xy`` that is reachable from it (through free cells of ``blocked``,
    the inflated mask with the other robot already marked) and clear of the other robot and its path.

    Returns None when no such cell lies within ``search_radius_m``."""
    res = grid.resolution_m
    me = grid.world_to_cell(*me_xy)
    if not grid.in_bounds(*me):
        return None
    r = int(settings.search_radius_m / res)
    x0, x1 = max(me[0] - r, 0), min(me[0] + r + 1, grid.shape[0])
    y0, y1 = max(me[1] - r, 0), min(me[1] + r + 1, grid.shape[1])
    free = ~blocked[x0:x1, y0:y1].copy()
    free[me[0] - x0, me[1] - y0] = True  # the robot stands where it stands
    labels, _ = ndimage.label(free)
    reachable = labels == labels[me[0] - x0, me[1] - y0]
    path = np.zeros(free.shape, dtype=bool)
    pts = np.vstack([other_path_xy, np.asarray(other_xy, dtype=float)[None]])
    ij = np.floor((pts - np.asarray(grid.origin_xy)) / res).astype(int) - np.array([x0, y0])
    inside = (ij[:, 0] >= 0) & (ij[:, 0] < free.shape[0]) & (ij[:, 1] >= 0) & (ij[:, 1] < free.shape[1])
    path[ij[inside, 0], ij[inside, 1]] = True
    gx, gy = np.mgrid[x0:x1, y0:y1]
    centres = np.stack([grid.origin_xy[0] + (gx + 0.5) * res, grid.origin_xy[1] + (gy + 0.5) * res], -1)
    off_path = distance_to_mask_m(path, res) >= settings.clear_of_path_m
    off_robot = np.hypot(*(centres - np.asarray(other_xy)).transpose(2, 0, 1)) >= settings.clear_of_robot_m
    ok = reachable & off_path & off_robot
    if not ok.any():
        return None
    d = np.where(ok, np.hypot(*(centres - np.asarray(me_xy)).transpose(2, 0, 1)), np.inf)
    k = np.unravel_index(int(np.argmin(d)), d.shape)
    return float(centres[k][0]), float(centres[k][1])
