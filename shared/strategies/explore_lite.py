"""``explore-lite``: greedy frontier exploration as explore_lite codes it (hrnr/m-explore, explore.cpp).

Parameters are those of the ROS 1 ``explore.launch``:
planner_frequency 0.33 Hz, potential_scale 3.0, gain_scale 1.0, min_frontier_size 0.75 m,
progress_timeout 30.0 s (orientation_scale 0.0 is unused by explore_lite).

Grid: the robot's own map projected to 2D over the planner's height band and area (the same projection
the planner uses). Every planning round (``makePlan``): search the frontiers from the robot's position
(shared.exploration.frontier_search), take the centroid of the cheapest frontier not on the blacklist;
if it equals the previous goal (within 1 cm) and the distance to that frontier has not shrunk for
``progress_timeout`` s, blacklist it and choose again. A goal is also blacklisted when its plan fails
(move_base ABORTED). The blacklist matches a goal within 5 cells in x and in y. No frontier left: done.

Mapping onto the shared driving loop: a round runs every 1/planner_frequency s (``reconsider_period_s``)
through ``still_useful`` ("is the current goal still the best?"), and at once after a goal is reached or
dropped through ``candidates``. The robot does not rotate on arrival (explore_lite does not). It drives
through the same planner and controller as ``oens``, so only goal selection differs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from shared.exploration.frontier_search import Frontier, search_frontiers
from shared.planning.planning_module import PlanningModule, PlanningSettings
from shared.strategies.base import ExplorationContext, ExplorationStrategy, register

SAME_GOAL_M = 0.01  # explore.cpp: points closer than this are the same goal
BLACKLIST_CELLS = 5  # explore.cpp goalOnBlacklist tolerance


@dataclass(frozen=True)
class ExploreLiteSettings:
    """explore_lite's parameters under their ROS names (``explore.launch`` values): Hz, m, s."""

    planner_frequency: float = 0.33
    potential_scale: float = 3.0
    gain_scale: float = 1.0
    min_frontier_size: float = 0.75
    progress_timeout: float = 30.0

    def __post_init__(self) -> None:
        if self.planner_frequency <= 0 or self.progress_timeout <= 0:
            raise ValueError("planner_frequency and progress_timeout must be positive")


@register
class ExploreLite(ExplorationStrategy):
    """Cheapest frontier centroid, blacklisted on failed plans or no progress."""

    name = "explore-lite"
    Settings = ExploreLiteSettings
    coordinator = None
    scan_on_arrival = False

    def __init__(
        self, settings: ExploreLiteSettings | None = None, planning: PlanningSettings | None = None
    ) -> None:
        super().__init__(settings)
        s = self.settings
        self.reconsider_period_s = 1.0 / s.planner_frequency
        self.potential_scale = s.potential_scale
        self.gain_scale = s.gain_scale
        self.min_frontier_size = s.min_frontier_size
        self.progress_timeout_s = s.progress_timeout
        planning = planning or PlanningSettings()
        self.projection = PlanningModule(planning)
        self.goal_z_m = 0.5 * (planning.band_lo_m + planning.band_hi_m)
        self.blacklist: list[tuple[float, float]] = []
        self.resolution_m = 0.05
        self.prev_goal: tuple[float, float] | None = None
        self.prev_distance_m = 0.0
        self.last_progress_s = 0.0

    def frontiers(self, ctx: ExplorationContext) -> list[Frontier]:
        """Return the frontiers of the robot's projected map, cheapest first."""
        grid = self.projection.grid(ctx.map, ctx.boundary, [(ctx.pose.x, ctx.pose.y)])
        self.resolution_m = grid.resolution_m
        return search_frontiers(
            grid.cells,
            tuple(grid.origin_xy),
            grid.resolution_m,
            (ctx.pose.x, ctx.pose.y),
            self.potential_scale,
            self.gain_scale,
            self.min_frontier_size,
        )

    def on_blacklist(self, xy: tuple[float, float]) -> bool:
        """Return True when ``xy`` lies within the blacklist box of a blacklisted goal."""
        tol = BLACKLIST_CELLS * self.resolution_m
        return any(abs(xy[0] - bx) < tol and abs(xy[1] - by) < tol for bx, by in self.blacklist)

    def make_plan(self, ctx: ExplorationContext) -> list[Frontier]:
        """One explore_lite planning round: return the open frontiers, the goal's first (empty: stop)."""
        while True:
            open_ = [f for f in self.frontiers(ctx) if not self.on_blacklist(f.centroid_xy)]
            if not open_:
                return []
            best = open_[0]
            same = self.prev_goal is not None and _same(best.centroid_xy, self.prev_goal)
            self.prev_goal = best.centroid_xy
            if not same or self.prev_distance_m > best.min_distance_m:
                self.last_progress_s = ctx.now_s
                self.prev_distance_m = best.min_distance_m
            if ctx.now_s - self.last_progress_s <= self.progress_timeout_s:
                return open_
            self.blacklist.append(best.centroid_xy)

    def candidates(self, ctx: ExplorationContext) -> np.ndarray:
        """Return the open frontier centroids, the chosen goal first."""
        return np.array(
            [(f.centroid_xy[0], f.centroid_xy[1], self.goal_z_m) for f in self.make_plan(ctx)]
        ).reshape(-1, 3)

    def still_useful(self, goal: np.ndarray, ctx: ExplorationContext) -> bool:
        """Keep the goal while a planning round still chooses it."""
        open_ = self.make_plan(ctx)
        return bool(open_) and _same(open_[0].centroid_xy, (float(goal[0]), float(goal[1])))

    def on_unreachable(self, goal: np.ndarray, ctx: ExplorationContext) -> None:
        """A failed plan (move_base ABORTED) blacklists the goal."""
        self.blacklist.append((float(goal[0]), float(goal[1])))


def _same(a: tuple[float, float], b: tuple[float, float]) -> bool:
    """Return True for explore.cpp's equal points (closer than 1 cm)."""
    return math.hypot(a[0] - b[0], a[1] - b[1]) < SAME_GOAL_M
