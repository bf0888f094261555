"""What the server plans on besides Algorithm 1: the merged map's planning grid (projected and inflated as
a robot's planner does it, once per cycle), the viewpoints on it (shared/exploration/viewpoints.py, kept
incrementally), and the travel times on it that a ``uses_context`` coordinator asks for
(shared/planning/path_costs.py).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from shared.boundary import Boundary
from shared.control.waypoint_follower import ControlLimits
from shared.coordination.coordinator import CoordinationContext
from shared.exploration.goal_set import GoalSet
from shared.exploration.viewpoints import ViewpointFinder, Viewpoints, ViewpointSettings, stand_grid
from shared.geometry import Pose2D
from shared.mapping.voxel_map import VoxelMap
from shared.planning.path_costs import GridTravelTimes, PathCostSettings
from shared.planning.planning_module import PlanningModule, PlanningSettings
from shared.sensor import SensorSpec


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
        self.finder = ViewpointFinder(settings.sensor, settings.viewpoints)
        self._finder_map: VoxelMap | None = None  # the map the finder's memory belongs to
        self.travel_times: GridTravelTimes | None = None
        self.viewpoints: Viewpoints = Viewpoints.empty()

    def update_grid(self, vmap: VoxelMap, boundary: Boundary, robots_xy: list[tuple[float, float]]) -> None:
        """Project and inflate the merged map (holding every robot) and bind the travel times to it."""
        grid = self.planner.grid(vmap, boundary, robots_xy)
        blocked = self.planner.blocked(grid, [])
        self._grid, self._blocked = grid, blocked
        lim = self.settings.limits
        self.travel_times = GridTravelTimes(
            ~blocked, grid.resolution_m, tuple(grid.origin_xy), lim.max_speed_mps, lim.max_yaw_rate_radps,
            self.settings.path_costs,
        )

    def find_viewpoints(
        self, vmap: VoxelMap, boundary: Boundary, unreachable: GoalSet, robots_xy: list[tuple[float, float]]
    ) -> Viewpoints:
        """Update the grid and return the viewpoints that some robot can reach (root frame)."""
        self.update_grid(vmap, boundary, robots_xy)
        if vmap is not self._finder_map:  # a rebuilt map starts the finder's memory afresh
            self.finder = ViewpointFinder(self.settings.sensor, self.settings.viewpoints)
            self._finder_map = vmap
        stand = stand_grid(self._grid, self._blocked, robots_xy)
        self.viewpoints = self.finder.find(vmap, boundary, unreachable, stand)
        return self.viewpoints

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
