"""What the server plans on besides Algorithm 1: the merged map's planning grid (projected and inflated as
a robot's planner does it, once per cycle), the viewpoints on it (shared/exploration/viewpoints.py, kept
incrementally), and the travel times on it that a ``uses_context`` coordinator asks for
(shared/planning/path_costs.py).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace

import numpy as np

from shared.boundary import Boundary
from shared.control.waypoint_follower import ControlLimits
from shared.coordination.coordinator import CoordinationContext
from shared.exploration.goal_set import GoalSet
from shared.exploration.viewpoints import ViewpointFinder, Viewpoints, ViewpointSettings, stand_grid
from shared.geometry import Pose2D
from shared.mapping import UNKNOWN
from shared.mapping.voxel_map import VoxelMap
from shared.planning.grid import INFLATE_TOLERANCE_M, inflated_mask
from shared.planning.path_costs import GridTravelTimes, PathCostSettings
from shared.planning.planning_module import PlanningModule, PlanningSettings, mark_discs
from shared.sensor import SensorSpec

# A goal's way (``route``) keeps the body's radius plus this (m) from any cell the merged map does not know,
# so a robot's look-ahead may take the way as seen (its corridor is the radius + 2 cm wide, safety.py's
# CorridorSettings; the rest is a voxel of rasterisation and a little slack).
ROUTE_SEEN_MARGIN_M = 0.1
# ... and may end this far (m) from its goal, which lies at a frontier: the robot sees the rest itself.
ROUTE_SNAP_M = 1.0


@dataclass(frozen=True)
class MergedMapPlanningSettings:
    """The robots' planner (grid projection and inflation), sensor, motion limits, viewpoint search and
    travel-time settings, as the server assumes them for every robot."""

    planning: PlanningSettings = PlanningSettings()
    sensor: SensorSpec = SensorSpec()
    limits: ControlLimits = ControlLimits()
    viewpoints: ViewpointSettings = ViewpointSettings()
    path_costs: PathCostSettings = PathCostSettings()


class MergedMapPlanning:
    """The merged map's planning grid, viewpoints and travel times for one server."""

    def __init__(self, settings: MergedMapPlanningSettings = MergedMapPlanningSettings()) -> None:
        self.settings = settings
        self.planner = PlanningModule(settings.planning)
        # A goal's way may end this far from the goal (see route): the goal lies at a frontier.
        self._route_planner = PlanningModule(replace(settings.planning, goal_snap_radius_m=ROUTE_SNAP_M))
        self.finder = ViewpointFinder(settings.sensor, settings.viewpoints)
        self._finder_map: VoxelMap | None = None  # the map the finder's memory belongs to
        self._narrow_finder: ViewpointFinder | None = None  # the same at the narrow margin (find_viewpoints)
        self._narrow_map: VoxelMap | None = None
        self.narrow_finds = 0  # cycles whose viewpoints were searched again at the narrow margin
        self.narrow = False  # the last grid was inflated by the narrow margin (find_viewpoints)
        self.travel_times: GridTravelTimes | None = None
        self.viewpoints: Viewpoints = Viewpoints.empty()

    def update_grid(
        self,
        vmap: VoxelMap,
        boundary: Boundary,
        robots_xy: list[tuple[float, float]],
        margin_m: float | None = None,
    ) -> None:
        """Project and inflate the merged map (holding every robot) by the body and ``margin_m`` (default:
        the full inflation margin), and bind the travel times to it."""
        grid = self.planner.grid(vmap, boundary, robots_xy)
        blocked = self.planner.blocked(grid, [], margin_m)
        self._grid, self._blocked = grid, blocked
        self.narrow = margin_m is not None and margin_m < self.settings.planning.inflation_margin_m
        self._unknown_near: np.ndarray | None = None  # see seen_blocked
        lim = self.settings.limits
        self.travel_times = GridTravelTimes(
            ~blocked, grid.resolution_m, tuple(grid.origin_xy), lim.max_speed_mps, lim.max_yaw_rate_radps,
            self.settings.path_costs,
        )

    def find_viewpoints(
        self, vmap: VoxelMap, boundary: Boundary, unreachable: GoalSet, robots_xy: list[tuple[float, float]]
    ) -> Viewpoints:
        """Update the grid and return the viewpoints that some robot can reach (root frame). With none
        reachable at the full margin, the search is made again at the planner's narrow one, on which the
        grid and travel times then stay for this cycle: a robot's planner falls back to it too, and the
        fleet was done at 94 % while a robot drove through a 0.65 m gap into a room (clinic-unseen, 2 robots,
        seed 1, session 26)."""
        self.viewpoints = self._search(vmap, boundary, unreachable, robots_xy, narrow=False)
        if len(self.viewpoints) == 0 and self.settings.planning.narrows:
            self.narrow_finds += 1
            self.viewpoints = self._search(vmap, boundary, unreachable, robots_xy, narrow=True)
        return self.viewpoints

    def _search(
        self, vmap: VoxelMap, boundary: Boundary, unreachable: GoalSet, robots_xy: list[tuple[float, float]],
        narrow: bool,
    ) -> Viewpoints:
        """Update the grid at the full (or narrow) margin and search it with that margin's finder, whose
        memory a rebuilt map starts afresh."""
        planning = self.settings.planning
        self.update_grid(vmap, boundary, robots_xy, planning.narrow_margin_m if narrow else None)
        if vmap is not (self._narrow_map if narrow else self._finder_map):
            finder = ViewpointFinder(self.settings.sensor, self.settings.viewpoints)
            if narrow:
                self._narrow_finder, self._narrow_map = finder, vmap
            else:
                self.finder, self._finder_map = finder, vmap
        finder = self._narrow_finder if narrow else self.finder
        return finder.find(vmap, boundary, unreachable, stand_grid(self._grid, self._blocked, robots_xy))

    def route(self, start_xy: tuple[float, float], goal_xy: tuple[float, float]) -> np.ndarray | None:
        """Return the way (N, 2), start first, from ``start_xy`` toward ``goal_xy`` over floor the merged map
        knows (A*, pruned, as a robot plans; see ``seen_blocked``), ending within ``ROUTE_SNAP_M`` of the
        goal; None without a grid or such a way."""
        if self.travel_times is None:
            return None
        result = self._route_planner.plan_on(self._grid, self.seen_blocked(start_xy), start_xy, goal_xy)
        if result.waypoints is None:
            return None
        return np.array([start_xy, *result.waypoints], dtype=float)

    def seen_blocked(self, start_xy: tuple[float, float]) -> np.ndarray:
        """Return the last grid's blocked mask with every cell within the body's radius plus
        ``ROUTE_SEEN_MARGIN_M`` of an unknown one blocked too, but for as much round ``start_xy`` (the robot
        stands there, maybe at a frontier)."""
        grid = self._grid
        reach_m = self.settings.planning.body.radius_m + ROUTE_SEEN_MARGIN_M
        if self._unknown_near is None:  # once per grid
            unknown = grid.cells == UNKNOWN
            self._unknown_near = inflated_mask(unknown, reach_m + INFLATE_TOLERANCE_M, grid.resolution_m)
        footprint = mark_discs(np.zeros_like(self._blocked), grid, [start_xy], reach_m)
        return self._blocked | (self._unknown_near & ~footprint)

    def context(
        self, robots: Mapping[str, Pose2D], goals_are_viewpoints: bool, now_s: float
    ) -> CoordinationContext:
        """Return the coordination context: travel times on the last grid, the robots' headings, and the
        viewpoints' yaws, gains and clusters when the goals are the viewpoints."""
        vp = self.viewpoints if goals_are_viewpoints else None
        return CoordinationContext(
            travel_times=self.travel_times,
            robot_yaw_rad={n: float(p.yaw) for n, p in robots.items()},
            goal_yaw_rad=None if vp is None else np.asarray(vp.yaw_rad, dtype=float),
            goal_gain=None if vp is None else np.asarray(vp.gain, dtype=float),
            goal_cluster=None if vp is None else np.asarray(vp.cluster),
            now_s=now_s,
        )
