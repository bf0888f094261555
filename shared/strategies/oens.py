"""``oens``: the thesis's two-stage OctoMap exploration (robot stage: Algorithms 1 and 4).

Alone, a robot evaluates its own map with Algorithm 1 (shared/exploration/unexplored_clusters.py) and
drives to the nearest candidate (Algorithm 4, shared/exploration/nearest_goal.py). With more than one robot
the fleet also runs the server (stage 2, Voronoi assignment), whose goals win in the multiplexer.
``oens-independent`` is the same robot logic with no server: the baseline that shows what coordination buys.

Dropping goals (our addition to the thesis, issue 13: no early "done"). A candidate is dropped only when
the sensor looked at it and it stayed unexplored, or when planning to it failed on the robot's current map
(the pursuit's ``on_unreachable``); being near it is not enough. Two kinds of look count: the stale filter's
(shared/exploration/stale_goals.py: in the field of view and range, over a known-free line of sight, for a
while), and the arrival scan: a goal reached and scanned a full circle there was looked at from its own
viewpoint, every bearing of it, so one still unexplored after that is dropped (observed-unexplorable), as
Algorithm 4 drops it. The robot is done only when, besides Algorithm 1 giving no candidate, no reachable
viewpoint with a gain of at least ``DONE_CHECK_MIN_GAIN_VOXELS`` is left on its map
(shared/exploration/viewpoints.py): while one is, the nearest is the next goal (driven to and scanned), so a
goal dropped wrongly cannot end the run while the room behind it is unseen.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from shared.exploration.goal_set import DropReason, GoalSet
from shared.exploration.nearest_goal import order_nearest_observable
from shared.exploration.stale_goals import StaleGoalFilter, StaleGoalSettings
from shared.exploration.unexplored_clusters import ClusterGoalSettings, unexplored_clusters
from shared.exploration.viewpoints import DONE_CHECK_MIN_GAIN_VOXELS, find_viewpoints, stand_grid
from shared.planning.planning_module import PlanningModule
from shared.strategies.base import ExplorationContext, ExplorationStrategy, register

# A goal is still the same candidate when its planar distance plus its height difference is below this (m).
SAME_GOAL_M = 1e-6
# Two viewpoint goals are the same within this planar distance (m).
VIEWPOINT_MATCH_M = 0.05


@dataclass(frozen=True)
class OensSettings:
    """Algorithm 1's parameters, the near-goal rule of Algorithm 4 and the stale-goal filter; metres."""

    cluster_size_m: tuple[float, float, float] = ClusterGoalSettings.cluster_size_m
    unknown_fraction: float = ClusterGoalSettings.unknown_fraction
    min_goal_distance_m: float = 0.8  # goals closer than this rank last (the sensor cannot see that close)
    stale_near_m: float = StaleGoalSettings.near_m  # a look at a goal counts from up to this range (m)
    stale_after_s: float = StaleGoalSettings.stale_after_s  # looked at this long and still unexplored: drop
    min_viewpoint_gain_voxels: int = DONE_CHECK_MIN_GAIN_VOXELS  # the done check's threshold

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
        st = self.settings
        self.stale = StaleGoalFilter(
            st.stale_near_m, st.stale_after_s, cluster_size_m=self.clusters.cluster_size_m
        )
        self._viewpoints = GoalSet(VIEWPOINT_MATCH_M)  # the done check's goals offered so far
        self._planner = PlanningModule()

    def _goals(self, ctx: ExplorationContext) -> np.ndarray:
        """Return Algorithm 1's candidates on the robot's own map."""
        return unexplored_clusters(ctx.map, ctx.boundary, ctx.unreachable, self.clusters)

    def _looked_at(self, goals: np.ndarray, ctx: ExplorationContext) -> np.ndarray:
        """Account what the sensor looks at now; return the goals minus those it dropped."""
        if self.stale.update(goals, [ctx.pose], ctx.now_s, ctx.unreachable, ctx.map):
            goals = ctx.unreachable.filter(goals)
        return goals

    def candidates(self, ctx: ExplorationContext) -> np.ndarray:
        """Return Algorithm 1's candidates, nearest observable first; with none, the done check's."""
        goals = self._looked_at(self._goals(ctx), ctx)
        if len(goals) == 0:
            goals = self._viewpoint_goals(ctx)
        return order_nearest_observable(goals, ctx.pose.x, ctx.pose.y, self.min_goal_distance_m)

    def still_useful(self, goal: np.ndarray, ctx: ExplorationContext) -> bool:
        """Keep the goal while its cluster is still a candidate (a done-check viewpoint: until reached)."""
        if self._viewpoints.contains(goal):
            return not ctx.unreachable.contains(goal)
        return _is_candidate(goal, self._looked_at(self._goals(ctx), ctx))

    def on_finished(self, goal: np.ndarray, ctx: ExplorationContext) -> None:
        """A goal still unexplored after the robot reached it and scanned a full circle there was looked at
        from its own viewpoint and stayed unexplored: drop it (observed-unexplorable)."""
        if self._viewpoints.contains(goal) or _is_candidate(goal, self._goals(ctx)):
            ctx.unreachable.add(goal, DropReason.OBSERVED_UNEXPLORABLE)

    def _viewpoint_goals(self, ctx: ExplorationContext) -> np.ndarray:
        """The done check: the reachable viewpoints whose gain reaches the threshold, as goals (x, y, z)."""
        p = ctx.pose
        grid = self._planner.grid(ctx.map, ctx.boundary, [(p.x, p.y)])
        stand = stand_grid(grid, self._planner.blocked(grid, []), [(p.x, p.y)])
        vps = find_viewpoints(ctx.map, ctx.boundary, ctx.unreachable, stand)
        keep = vps.gain >= self.settings.min_viewpoint_gain_voxels
        goals = vps.xyz[keep]
        for g in goals:
            self._viewpoints.add(g)
        return goals


def _is_candidate(goal: np.ndarray, goals: np.ndarray) -> bool:
    """Return True when ``goal`` is one of ``goals`` (the same cluster)."""
    if len(goals) == 0:
        return False
    d = np.hypot(goals[:, 0] - goal[0], goals[:, 1] - goal[1]) + np.abs(goals[:, 2] - goal[2])
    return bool(np.min(d) < SAME_GOAL_M)


@register
class OensIndependent(Oens):
    """The same robot logic with no server: every robot explores alone."""

    name = "oens-independent"
    coordinator = None
