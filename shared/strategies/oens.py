"""``oens``: the thesis's two-stage OctoMap exploration (robot stage: Algorithms 1 and 4).

Alone, a robot evaluates its own map with Algorithm 1 (shared/exploration/unexplored_clusters.py) and
drives to the nearest candidate (Algorithm 4, shared/exploration/nearest_goal.py). With more than one robot
the fleet also runs the server (stage 2, Voronoi assignment), whose goals win in the multiplexer.
``oens-independent`` is the same robot logic with no server: the baseline that shows what coordination buys.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from shared.exploration.nearest_goal import order_nearest_observable
from shared.exploration.stale_goals import StaleGoalFilter, StaleGoalSettings
from shared.exploration.unexplored_clusters import ClusterGoalSettings, unexplored_clusters
from shared.strategies.base import ExplorationContext, ExplorationStrategy, register

# A goal is still the same candidate when its planar distance plus its height difference is below this (m).
SAME_GOAL_M = 1e-6


@dataclass(frozen=True)
class OensSettings:
    """Algorithm 1's parameters, the near-goal rule of Algorithm 4 and the stale-goal filter; metres."""

    cluster_size_m: tuple[float, float, float] = ClusterGoalSettings.cluster_size_m
    unknown_fraction: float = ClusterGoalSettings.unknown_fraction
    min_goal_distance_m: float = 0.8  # goals closer than this rank last (the sensor cannot see that close)
    stale_near_m: float = StaleGoalSettings.near_m
    stale_after_s: float = StaleGoalSettings.stale_after_s

    def __post_init__(self) -> None:
        self.clusters()  # validates the Algorithm 1 parameters

    def clusters(self) -> ClusterGoalSettings:
        """Return Algorithm 1's settings."""
        return ClusterGoalSettings(self.cluster_size_m, self.unknown_fraction)


@register
class Oens(ExplorationStrategy):
    """Nearest unexplored voxel cluster (Algorithms 1 and 4); Voronoi server with several robots."""

    name = "oens"
    Settings = OensSettings
    coordinator = "voronoi"
    scan_on_arrival = True

    def __init__(self, settings: OensSettings | None = None) -> None:
        super().__init__(settings)
        self.clusters = self.settings.clusters()
        self.min_goal_distance_m = self.settings.min_goal_distance_m
        self.stale = StaleGoalFilter(self.settings.stale_near_m, self.settings.stale_after_s)

    def _goals(self, ctx: ExplorationContext) -> np.ndarray:
        """Return Algorithm 1's candidates on the robot's own map."""
        return unexplored_clusters(ctx.map, ctx.boundary, ctx.unreachable, self.clusters)

    def candidates(self, ctx: ExplorationContext) -> np.ndarray:
        """Return Algorithm 1's candidates, nearest observable first."""
        goals = self._goals(ctx)
        if self.stale.update(goals, [(ctx.pose.x, ctx.pose.y)], ctx.now_s, ctx.unreachable):
            goals = ctx.unreachable.filter(goals)
        return order_nearest_observable(goals, ctx.pose.x, ctx.pose.y, self.min_goal_distance_m)

    def still_useful(self, goal: np.ndarray, ctx: ExplorationContext) -> bool:
        """Keep the goal while its cluster is still a candidate."""
        goals = self._goals(ctx)
        if len(goals) == 0:
            return False
        return bool(
            np.min(np.hypot(goals[:, 0] - goal[0], goals[:, 1] - goal[1]) + np.abs(goals[:, 2] - goal[2]))
            < SAME_GOAL_M
        )

    def on_finished(self, goal: np.ndarray, ctx: ExplorationContext) -> None:
        """A goal still unexplored after the robot reached it and scanned cannot be explored: drop it."""
        if self.still_useful(goal, ctx):
            ctx.unreachable.add(goal)


@register
class OensIndependent(Oens):
    """The same robot logic with no server: every robot explores alone."""

    name = "oens-independent"
    coordinator = None
