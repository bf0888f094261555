"""The planning module bound to one robot's maps: its voxel map, sticky obstacle memory, swept floor and
current exploration boundary, so that the goal pursuit and the right of way plan on the same grid."""

from __future__ import annotations

import numpy as np

from shared.boundary import Boundary
from shared.mapping.voxel_map import VoxelMap
from shared.planning.grid import OccupancyGrid2D
from shared.planning.planning_module import PlanningModule, PlanResult
from shared.robot.obstacle_memory import ObstacleMemory
from shared.robot.safety import SweptArea


class MapPlanner:
    """Plans over this robot's maps; ``boundary`` is replaced when the area is widened or set anew."""

    def __init__(
        self,
        planner: PlanningModule,
        vmap: VoxelMap,
        memory: ObstacleMemory,
        swept: SweptArea,
        boundary: Boundary,
    ) -> None:
        self.planner = planner
        self.vmap = vmap
        self.memory = memory
        self.swept = swept
        self.boundary = boundary

    def grid(self, extra_xy: list[tuple[float, float]]) -> OccupancyGrid2D:
        """Return the projected grid over the boundary, grown to hold ``extra_xy``."""
        return self.planner.grid(self.vmap, self.boundary, extra_xy, self.memory, self.swept)

    def blocked(
        self, grid: OccupancyGrid2D, others_xy: list[tuple[float, float]], narrow: bool = False
    ) -> np.ndarray:
        """Return the grid's inflated blocked mask with the other robots' discs (``narrow``: inflated by
        the planner's narrow margin, not the full one)."""
        s = self.planner.settings
        return self.planner.blocked(grid, others_xy, s.narrow_margin_m if narrow and s.narrows else None)

    def plan(
        self,
        start_xy: tuple[float, float],
        goal_xy: tuple[float, float],
        others_xy: list[tuple[float, float]],
        current: list[tuple[float, float]] | None = None,
        hint: np.ndarray | None = None,
        hint_narrow: bool = False,
    ) -> PlanResult:
        """Plan from ``start_xy`` to ``goal_xy`` around the other robots (Algorithm 5, lines 5-15), keeping
        the ``current`` route to it while that is still good, along the server's ``hint`` while it is clear
        (PlanningModule.plan; ``hint_narrow``: the server planned it at the narrow margin)."""
        return self.planner.plan(
            self.vmap, self.boundary, start_xy, goal_xy, others_xy, self.memory, self.swept, current, hint,
            hint_narrow,
        )
