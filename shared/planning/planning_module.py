"""The planning module (thesis §4.3.3), Algorithm 5 lines 5-15: down-project the map to a 2D grid within
the robot's height band (projection.py), inflate it by the body (grid.py), plan with A* (astar.py), and
prune the path to sparse waypoints (path_simplify.py); a blocked start gives the back-out escape
(escape.py) instead of a path."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from enum import StrEnum

import numpy as np

from shared.body import RobotBody
from shared.boundary import Boundary
from shared.geometry import polyline_projections
from shared.mapping.voxel_map import VoxelMap
from shared.planning.astar import astar
from shared.planning.escape import escape_cell
from shared.planning.grid import (
    OccupancyGrid2D,
    blocked_mask,
    cost_of_clearance,
    distance_to_mask_m,
    nearest_free_cell,
)
from shared.planning.path_simplify import cells_to_waypoints, line_is_clear, shortcut_path, simplify_path
from shared.planning.projection import project_band
from shared.robot.obstacle_memory import ObstacleMemory
from shared.robot.safety import SweptArea


@dataclass(frozen=True)
class PlanningSettings:
    """Grid projection and A* settings; lengths in metres."""

    body: RobotBody = RobotBody()
    inflation_margin_m: float = 0.1
    band_lo_m: float = 0.08  # above floor noise: the floor itself is not an obstacle
    band_hi_m: float = 0.55  # robot height 0.45 m plus headroom
    unknown_is_free: bool = True
    clearance_decay_m: float = 0.35
    goal_snap_radius_m: float = 0.6
    escape_radius_m: float = 0.6
    planning_margin_m: float = 0.6
    neighbour_radius_m: float = 0.3  # body + pose staleness: centres 0.48 m apart clear the look-ahead
    # A pruned path may pass this much nearer the blocked zone than the searched path it replaces (a cell:
    # a chord's sag on a bend); more, and every bend is pulled onto the inflated zone's edge, where a round
    # obstacle's side that grazing rays eroded from the map is hit (soak, cluttered-hall seed 3, 144.8 s).
    shortcut_slack_m: float = 0.05
    # UNKNOWN cells this near an OCCUPIED one count as obstacles: a round obstacle's side the robot has not
    # seen bulges up to its radius beyond the cells that were hit (soak, cluttered-hall: 0.15 m). 0 = off,
    # the default until a soak has run with it (it changes every strategy's paths).
    unseen_side_m: float = 0.0
    # Route hysteresis on a periodic replan to the same goal, for the other robots' discs only: a route that
    # a disc has just closed is kept while it is clear of discs this much smaller (and of the map), unless
    # the new route is shorter. Without it a robot beside a neighbour whose disc closed and opened a gap by
    # turns took the short way and the long way round by turns, turning in place at every replan and driving
    # nowhere for 80 s (office, 3 robots, seed 3; registration FINDINGS, session 13). A route no disc closes
    # is replaced by the new plan as before: a hysteresis on length too (0.5 m, tried first) made the
    # 1-robot runs slower (explore-lite 80.8 -> 92.8 s, oens 187.4 -> 192.8 s, thesis-single, 5 seeds).
    route_keep_slack_m: float = 0.1
    # A narrow passage: when no path keeps ``inflation_margin_m`` to the map, plan again keeping only this
    # much beyond the body (None = off). The truth counts a floor reachable through any gap wider than the
    # body (sim/truth.py), but the full margin closes gaps narrower than about 0.65 m once the walls' faces
    # are quantised to cells: the west half of a treatment room behind a couch 0.65 m from the wall was
    # never entered, and the fleet was done at 91 % (clinic-unseen, 2 robots, seed 2, known poses). A*'s
    # clearance cost keeps the path in the middle of the gap, and its shortcuts keep all of A*'s clearance.
    # 0.06 m: the look-ahead's corridor reaches 0.02 m beyond the body (LookAheadSettings via
    # CorridorSettings.side_margin_m), a cell's face lies half a cell (0.025 m) nearer than its centre, and
    # the follower leaves some 0.015 m of cross-track error; less, and the look-ahead holds the robot in
    # the gap that the planner sent it through.
    narrow_margin_m: float | None = 0.06

    def __post_init__(self) -> None:
        if self.body.radius_m <= 0 or self.band_hi_m <= self.band_lo_m:
            raise ValueError("planning needs a positive robot radius and band_hi_m > band_lo_m")
        m = self.narrow_margin_m
        if m is not None and not (math.isfinite(m) and m >= 0.0):
            raise ValueError("narrow_margin_m must be None or a finite margin >= 0")

    @property
    def narrows(self) -> bool:
        """Return True when a failed plan is tried again with a margin narrower than the full one."""
        return self.narrow_margin_m is not None and self.narrow_margin_m < self.inflation_margin_m


class PlanFailure(StrEnum):
    """Why there is no path; each value is the reason's text."""

    START_BLOCKED = "start blocked"  # the start cell is blocked, and the result carries an escape
    START_BOXED_IN = "start blocked, no free cell nearby"
    GOAL_IN_OBSTACLE = "goal in an obstacle"
    NO_PATH = "no path"


@dataclass(frozen=True)
class PlanResult:
    """A planned path: ``waypoints`` (x, y) ending at ``target``, or None with a ``failure``."""

    waypoints: list[tuple[float, float]] | None
    target: tuple[float, float] | None = None
    failure: PlanFailure | None = None
    escape: tuple[float, float] | None = None  # where to back out to when the start cell is blocked
    blocked_by_robots: bool = False
    kept: bool = False  # the route being followed, kept (see PlanningSettings.route_keep_slack_m)
    narrow: bool = False  # planned with the narrow margin: no path keeps the full one
    hinted: bool = False  # along the route hint (the server's way on the merged map), not this map's A*

    @property
    def reason(self) -> str:
        """Return why there is no path ("" when there is one)."""
        return "" if self.failure is None else self.failure.value

    @property
    def start_blocked(self) -> bool:
        """Return True when the robot's own cell is blocked (with or without an escape)."""
        return self.failure in (PlanFailure.START_BLOCKED, PlanFailure.START_BOXED_IN)


# A hint's last point this near (m) the target is the target (two cells: the grids' rounding).
HINT_END_SAME_M = 0.1
# A robot this much nearer (m) one segment of a hint than a later one still goes on from the later one.
HINT_PROGRESS_SLACK_M = 0.2
# The full margin's failures after which the narrow margin is tried (a goal inside an obstacle is not).
NARROW_RETRY = frozenset({PlanFailure.NO_PATH, PlanFailure.START_BLOCKED, PlanFailure.START_BOXED_IN})


class PlanningModule:
    """Stateless planner over the robot's current map."""

    def __init__(self, settings: PlanningSettings = PlanningSettings()) -> None:
        self.settings = settings

    def grid(
        self,
        vmap: VoxelMap,
        boundary: Boundary,
        extra_xy: list[tuple[float, float]],
        memory: ObstacleMemory | None = None,
        swept: SweptArea | None = None,
    ) -> OccupancyGrid2D:
        """Project the map within the boundary (grown by a margin, and holding ``extra_xy``) to 2D, with the
        remembered obstacles marked occupied and the unknown cells outside the boundary kept out of."""
        s = self.settings
        band = (s.band_lo_m, s.band_hi_m)
        return project_band(vmap, boundary, extra_xy, band, s.planning_margin_m, memory, swept)

    def blocked(
        self, grid: OccupancyGrid2D, neighbours: list[tuple[float, float]], margin_m: float | None = None
    ) -> np.ndarray:
        """Return the mask inflated by the body and ``margin_m`` (default: the full inflation margin), with
        other robots' discs added."""
        s = self.settings
        r = s.body.radius_m
        m = s.inflation_margin_m if margin_m is None else margin_m
        mask = blocked_mask(grid, r + m, s.unknown_is_free, s.unseen_side_m)
        return mark_discs(mask, grid, neighbours, s.neighbour_radius_m + r + m)

    def plan(
        self,
        vmap: VoxelMap,
        boundary: Boundary,
        start_xy: tuple[float, float],
        goal_xy: tuple[float, float],
        neighbours: list[tuple[float, float]] = (),
        memory: ObstacleMemory | None = None,
        swept: SweptArea | None = None,
        current: list[tuple[float, float]] | None = None,
        hint: np.ndarray | None = None,
        hint_narrow: bool = False,
    ) -> PlanResult:
        """Plan from ``start_xy`` to the free cell nearest ``goal_xy`` (Algorithm 5, lines 5-15); given the
        ``current`` route's remaining waypoints to the same goal, keep it when only another robot's disc
        closes it, by less than ``route_keep_slack_m``, and the new route is not shorter (``kept``). Given a
        ``hint`` (N, 2), the way to the goal on a map that knows more (the server's), follow it from its
        segment nearest the start while it is clear on this map (``hinted``): at the full margin, or at the
        narrow one when the server planned it there (``hint_narrow``), then as a narrow route."""
        grid = self.grid(vmap, boundary, [start_xy, goal_xy], memory, swept)
        static, others = self.blocked(grid, []), list(neighbours)
        result = self._plan_on(grid, static, start_xy, goal_xy, others)
        if hint is not None and result.waypoints is not None:
            result = self._hinted(grid, static, start_xy, result, hint, others, hint_narrow)
        keep = current and result.waypoints is not None
        if keep and self._keeps(grid, static, start_xy, current, result, others):
            return PlanResult(list(current), target=result.target, kept=True)
        if result.failure in NARROW_RETRY and self.settings.narrows:
            return self._plan_narrow(grid, start_xy, goal_xy, others, current, result)
        return result

    def plan_on(self, grid: OccupancyGrid2D, static: np.ndarray, start_xy, goal_xy) -> PlanResult:
        """Plan on a given projected grid and blocked mask (the server's merged map), with no robots."""
        return self._plan_on(grid, static, start_xy, goal_xy, [])

    def _hinted(
        self, grid, static, start_xy, own: PlanResult, hint: np.ndarray, neighbours, narrow_ok: bool = False
    ) -> PlanResult:
        """Return the way along ``hint`` from the end of its segment nearest the start to ``own``'s target,
        when this map and the other robots' discs leave it clear (``narrow_ok``: at the narrow margin will
        do); else ``own``."""
        s = self.settings
        pts = np.asarray(hint, dtype=float).reshape(-1, 2)
        if len(pts) < 2 or not np.isfinite(pts).all():
            return own
        ahead = pts[nearest_segment_end(pts, start_xy) :]
        if len(ahead):  # up to its point nearest the target: its end may lie past the target (snapped)
            ahead = ahead[: int(np.argmin(np.hypot(*(ahead - np.asarray(own.target)).T))) + 1]
        way = [(float(x), float(y)) for x, y in ahead]
        if way and math.dist(way[-1], own.target) <= HINT_END_SAME_M:
            way[-1] = own.target
        else:  # the hint ends short of the goal (over floor the fleet has seen): the last leg is this map's
            way.append(own.target)
        cells = route_cells(grid, start_xy, way)
        if cells is None:
            return own
        narrow = not self._clear_way(grid, static, cells, neighbours)
        # A way the server planned at the narrow margin (nothing was reachable at the full one) is taken when
        # clear at that margin, as a narrow route: checked at the full margin alone, the way to a viewpoint in
        # a 0.55 m slot was refused near the slot, and the robot's own plan led it round through unseen floor,
        # twice (depot-unseen-20x20, 8 robots, seed 3: 70 s while seven robots stood idle, session 27). Any
        # other way is taken at the full margin only: taking every way at the narrow one held robots in tight
        # routes (clinic-unseen, 2 robots, seed 1: 98 -> 198 s, session 28).
        if narrow and not (narrow_ok and s.narrows and self._clear_way(
                grid, self.blocked(grid, [], s.narrow_margin_m), cells, neighbours)):
            return own
        return PlanResult(way, target=own.target, blocked_by_robots=own.blocked_by_robots, hinted=True,
                          narrow=narrow)

    def _clear_way(self, grid, static: np.ndarray, cells, neighbours) -> bool:
        """Return True when ``cells`` (the first: the robot's own) are clear of ``static`` and the robots."""
        s = self.settings
        mask = mark_discs(static.copy(), grid, neighbours, s.neighbour_radius_m + s.body.radius_m)
        mask[cells[0]] = False  # the robot stands where it stands
        return cells_clear(mask, cells)

    def _plan_narrow(self, grid, start_xy, goal_xy, neighbours, current, full: PlanResult) -> PlanResult:
        """Plan again with the narrow margin after the full one found no path, or found the start inside
        it; return the full margin's ``full`` result when the narrow one does no better.

        Inside a gap the full margin blocks the robot's own cell. The route being followed through the gap
        is kept while it is clear with the narrow margin, rather than backing out of it (any route being
        followed: the planner cannot tell a narrow one). A robot stopped in the gap with no free cell near
        (boxed in) plans out of it with the narrow margin. One that merely stands near an obstacle, with a
        free cell near, backs out to it as before."""
        backs_out = full.failure is PlanFailure.START_BLOCKED
        if backs_out and not current:
            return full  # nothing to keep: no narrow mask needed
        narrow = self.blocked(grid, [], self.settings.narrow_margin_m)
        if full.start_blocked and current:
            cells = route_cells(grid, start_xy, current)
            if cells is not None and cells_clear(narrow, cells):
                return PlanResult(list(current), target=current[-1], kept=True, narrow=True)
        if backs_out:
            return full
        result = self._plan_on(grid, narrow, start_xy, goal_xy, neighbours, slack_m=0.0)
        if result.waypoints is None:
            return full
        return dataclasses.replace(result, narrow=True)

    def _keeps(self, grid, static, start_xy, current, new: PlanResult, neighbours) -> bool:
        """Return True when the other robots' full discs close the current route but discs smaller by the
        slack do not (nor does the map), and the new route is not shorter."""
        s = self.settings
        cells = route_cells(grid, start_xy, current)
        if not neighbours or cells is None:
            return False

        def clear(radius_m: float) -> bool:
            mask = mark_discs(static.copy(), grid, neighbours, radius_m)
            mask[cells[0]] = False  # the robot stands where it stands
            return cells_clear(mask, cells)

        full_m = s.neighbour_radius_m + s.body.radius_m  # as the search marks them
        smaller_m = max(0.0, s.neighbour_radius_m - s.route_keep_slack_m) + s.body.radius_m
        if clear(full_m) or not clear(smaller_m):
            return False
        return polyline_length_m([start_xy, *new.waypoints]) >= polyline_length_m([start_xy, *current])

    def _plan_on(self, grid, static, start_xy, goal_xy, neighbours, slack_m=None) -> PlanResult:
        """Plan on the projected grid: escape a blocked start, snap the goal, A*, prune the path (shortcuts
        may pass ``slack_m`` nearer the blocked zone; default: the settings' shortcut slack)."""
        s = self.settings
        res = grid.resolution_m
        start = grid.world_to_cell(*start_xy)
        if static[start]:
            esc = escape_cell(static, start, int(s.escape_radius_m / res))
            if esc is None:
                return PlanResult(None, failure=PlanFailure.START_BOXED_IN)
            return PlanResult(None, failure=PlanFailure.START_BLOCKED, escape=grid.cell_to_world(*esc))
        goal = nearest_free_cell(static, grid.world_to_cell(*goal_xy), int(s.goal_snap_radius_m / res))
        if goal is None:
            return PlanResult(None, failure=PlanFailure.GOAL_IN_OBSTACLE)
        cells, mask, clearance, by_robots = self._search(grid, static, start, goal, neighbours)
        if cells is None:
            return PlanResult(None, failure=PlanFailure.NO_PATH)
        # Shortcuts must respect what A* avoided: the blocked cells and the clearance it kept.
        slack = s.shortcut_slack_m if slack_m is None else slack_m
        cells = shortcut_path(mask, simplify_path(cells), clearance, slack)
        waypoints = cells_to_waypoints(grid, cells)
        return PlanResult(
            waypoints[1:] or [grid.cell_to_world(*goal)],
            target=grid.cell_to_world(*goal),
            blocked_by_robots=by_robots,
        )

    def _search(self, grid, static, start, goal, neighbours):
        """Return (cells or None, the mask A* searched, its clearance in metres, blocked_by_robots): around
        the other robots first, then, if they close every way, through them (they will move)."""
        s = self.settings
        d_static = distance_to_mask_m(static, grid.resolution_m)  # one distance transform: cost and shortcuts
        if s.clearance_decay_m > 0.0:
            extra = cost_of_clearance(d_static, s.clearance_decay_m)
        else:
            extra = np.zeros(static.shape, dtype=np.float32)
        cells, by_robots, mask = None, False, static
        if neighbours:
            dynamic = mark_discs(static.copy(), grid, neighbours, s.neighbour_radius_m + s.body.radius_m)
            dynamic[start] = False
            cells, mask = astar(dynamic, start, goal, extra), dynamic
        if cells is None:
            cells, mask = astar(static, start, goal, extra), static
            by_robots = cells is not None and bool(neighbours)
        clearance = d_static if mask is static else distance_to_mask_m(mask, grid.resolution_m)
        return cells, mask, clearance, by_robots


def nearest_segment_end(points: np.ndarray, xy, slack_m: float = HINT_PROGRESS_SLACK_M) -> int:
    """Return the index of the end of the polyline segment of ``points`` (N >= 2, (N, 2)) nearest ``xy`` (the
    next index when ``xy`` lies past that end; N past the last); of the segments within ``slack_m`` of the
    nearest distance, the one furthest along (near a vertex both of its segments are about as near, and
    taking the earlier one turned a robot back to the vertex it had just passed, again and again: office,
    2 robots, seed 1, session 26)."""
    t, d = (v[0] for v in polyline_projections(points, xy))
    k = int(np.flatnonzero(d <= d.min() + slack_m)[-1])
    return k + 2 if t[k] >= 1.0 else k + 1  # past the segment's end: that end is behind


def route_cells(grid: OccupancyGrid2D, start_xy, route) -> list[tuple[int, int]] | None:
    """Return the cells of ``start_xy`` and each waypoint of ``route``, or None if one is off the grid."""
    cells = [grid.world_to_cell(*start_xy)] + [grid.world_to_cell(*w) for w in route]
    return cells if all(grid.in_bounds(*c) for c in cells) else None


def cells_clear(mask: np.ndarray, cells: list[tuple[int, int]]) -> bool:
    """Return True when the polyline through ``cells`` crosses no True cell of ``mask``."""
    return all(line_is_clear(mask, a, b) for a, b in zip(cells[:-1], cells[1:], strict=True))


def polyline_length_m(points: list[tuple[float, float]]) -> float:
    """Return the length of the polyline through ``points``, in metres."""
    xy = np.asarray(points, dtype=float).reshape(-1, 2)
    return float(np.hypot(*np.diff(xy, axis=0).T).sum())


def mark_discs(
    mask: np.ndarray, grid: OccupancyGrid2D, centres: list[tuple[float, float]], radius_m: float
) -> np.ndarray:
    """Set the cells within ``radius_m`` of each centre to True (in place) and return the mask."""
    if not centres:
        return mask
    res = grid.resolution_m
    r = int(np.ceil(radius_m / res))
    nx, ny = mask.shape
    for x, y in centres:
        cx, cy = int((x - grid.origin_xy[0]) / res), int((y - grid.origin_xy[1]) / res)
        x0, x1, y0, y1 = max(cx - r, 0), min(cx + r + 1, nx), max(cy - r, 0), min(cy + r + 1, ny)
        if x0 >= x1 or y0 >= y1:
            continue
        ix, iy = np.ogrid[x0:x1, y0:y1]
        mask[x0:x1, y0:y1] |= ((ix - cx) ** 2 + (iy - cy) ** 2) * res * res <= radius_m * radius_m
    return mask
