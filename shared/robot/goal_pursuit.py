"""Algorithm 5 on the robot: which goal to pursue, and the route to it.

The client module's multiplexer gives a manual or a server goal while the server has one; without a live
server the strategy's own candidates are tried, best first. A goal is planned to over the robot's maps
(MapPlanner); a blocked start backs out first (shared/planning/escape.py); a goal with no path is given up,
locally by telling the strategy, or by reporting it to the server. Each step returns what the robot does
next, a phase and maybe a route; RobotSystem's phase machine carries it out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from shared.control.pose_fusion import PoseFusion
from shared.control.waypoint_follower import Route
from shared.exploration.goal_set import DropReason, GoalSet, ReportReason
from shared.planning.escape import back_out_move
from shared.robot.client_module import ClientModule, GoalSource
from shared.robot.map_planner import MapPlanner
from shared.robot.neighbours import NeighbourTable
from shared.robot.phase import Phase
from shared.strategies.base import ExplorationContext, ExplorationStrategy

# What the robot does next: the phase to enter and the route to follow in it (None: keep the follower's
# task, or clear it in phases that stop); a step that changes nothing returns None.
Outcome = tuple[Phase, Route | None] | None


class RobotBoxedInError(Exception):
    """The robot's own cell is blocked and no free cell is near: replanning cannot help right now."""


@dataclass
class ActiveGoal:
    """The goal being pursued and where it came from."""

    source: GoalSource
    goal: np.ndarray
    target: tuple[float, float] | None = None
    yaw_rad: float | None = None  # the yaw to turn to at the end of the path (None: none)
    narrow: bool = False  # a route to it needed the narrow margin (PlanningSettings.narrow_margin_m)
    hint: np.ndarray | None = None  # the server's way to it on the merged map, (N, 2) m (own frame)
    hint_narrow: bool = False  # the server planned that way at the planner's narrow margin


class GoalReport(NamedTuple):
    """A server goal the robot will not pursue again, and why (in the robot's own frame)."""

    goal: np.ndarray
    reason: ReportReason


class GoalPursuit:
    """The active goal, its planning and giving up; the goals to report to the server as unreachable."""

    def __init__(
        self,
        strategy: ExplorationStrategy,
        client: ClientModule,
        maps: MapPlanner,
        fusion: PoseFusion,
        neighbours: NeighbourTable,
        unreachable: GoalSet,
        rng: np.random.Generator,
        max_goal_tries: int,
        min_escape_m: float,
    ) -> None:
        self.strategy, self.client, self.maps = strategy, client, maps
        self.fusion, self.neighbours = fusion, neighbours
        self.unreachable, self.rng = unreachable, rng
        self.max_goal_tries = max_goal_tries
        self.min_escape_m = min_escape_m
        self.active: ActiveGoal | None = None
        self.last_plan_s = -math.inf
        self._last_reconsider_s = -math.inf
        self.unreachable_reports: list[GoalReport] = []
        self.finished_goals = 0
        self.routes_kept = 0  # periodic replans that kept the route being followed (route hysteresis)
        self.narrow_routes = 0  # new routes planned with the narrow margin (PlanningSettings.narrow_margin_m)
        self.hinted_routes = 0  # plans that took the server's way to its goal (PlanResult.hinted)
        self.narrow_hinted_routes = 0  # ... a way the server planned at the narrow margin, taken at that one

    def context(self, now_s: float) -> ExplorationContext:
        """Return what the strategy may look at now."""
        m = self.maps
        pose = self.fusion.fused()

        def plan_grid(narrow: bool = False):
            grid = m.grid([(pose.x, pose.y)])
            return grid, m.blocked(grid, [], narrow)

        return ExplorationContext(m.vmap, pose, m.boundary, self.unreachable, now_s, self.rng, plan_grid)

    def step(
        self, now_s: float, following: bool, current: list[tuple[float, float]] | None = None
    ) -> Outcome:
        """Run one planning step (the multiplexer's goal, else the strategy's); ``following``: the robot
        is in its FOLLOW phase, with the ``current`` route's remaining waypoints (kept on a replan to the same
        goal while still good). Raises RobotBoxedInError when the robot's own cell is boxed in."""
        self.last_plan_s = now_s
        current = current if following else None
        source, goal = self.client.multiplex(now_s)
        if source is not GoalSource.LOCAL:
            return self._pursue_external(now_s, source, goal, following, current)
        if self.client.server_alive(now_s):
            # No goal for this robot from a live server: whatever it pursued was given to another robot or
            # is done, so it keeps none (a stale server goal was reported as this robot's, and its neighbours
            # predicted its way there, while it stood still: office, 3 robots, seed 3, session 12).
            self.active = None
            return (Phase.DONE if self.client.server_done else Phase.WAIT), None
        return self._pursue_local(now_s, current)

    def replan(self, now_s: float, current: list[tuple[float, float]] | None = None) -> Outcome:
        """Plan to the active goal again, keeping the ``current`` route while it is still good; give the
        goal up (and select anew) when there is no path."""
        route = self._route_to_active(now_s, current)
        if route is not None:
            return route
        a, self.active = self.active, None
        if a is None:
            return None
        self.give_up(a, now_s)
        return Phase.SELECT, None

    def replan_now(self, now_s: float) -> Outcome:
        """Replan at once (the stuck watch's retry) and count it as this period's planning step. Held up
        with no goal (e.g. backing off after a stall), there is nothing to replan: stop and select anew."""
        self.last_plan_s = now_s
        if self.active is None:
            return Phase.SELECT, None
        return self.replan(now_s)

    def abandon(self, now_s: float) -> None:
        """Give the active goal up, if there is one, and pursue none (held up or stalled: the summary's
        goals_dropped counts it as "other", not as unreachable)."""
        if self.active is not None:
            with self.unreachable.dropping_as(DropReason.OTHER):
                self.give_up(self.active, now_s)
            self.active = None

    def give_up(self, a: ActiveGoal, now_s: float) -> None:
        """Never pursue goal ``a`` again: locally, or by reporting it to the server."""
        if a.source is GoalSource.LOCAL:
            self.strategy.on_unreachable(a.goal, self.context(now_s))
        else:  # no path, or given up as dropping_as says (held up: other)
            self._give_up_external(a.goal, ReportReason(self.unreachable.default_reason.value))

    def finish(self) -> None:
        """The active goal is reached (and scanned): tell the strategy, or never take it from the server
        again."""
        a, self.active = self.active, None
        if a is None:
            return
        self.finished_goals += 1
        if a.source is GoalSource.LOCAL:
            self.strategy.on_finished(a.goal, self.context(0.0))  # finishing reads no clock: time 0 s
        else:
            self._give_up_external(a.goal, ReportReason.REACHED)  # the server must not resend it

    def take_unreachable_reports(self) -> list[GoalReport]:
        """Return and clear the server goals this robot will not pursue again, each with its reason."""
        out, self.unreachable_reports = self.unreachable_reports, []
        return out

    def _give_up_external(self, goal: np.ndarray, reason: ReportReason) -> None:
        """Report ``goal`` to the server, and take it from the server no more."""
        self.unreachable_reports.append(GoalReport(goal, reason))
        self.client.reject(goal)

    def _pursue_external(
        self, now_s: float, source: GoalSource, goal: np.ndarray, following: bool, current=None
    ) -> Outcome:
        """Keep following the same manual or server goal, else plan to the new one (reporting it if there
        is no path)."""
        a = self.active
        if a is not None and a.source is source and np.allclose(a.goal, goal) and following:
            return self.replan(now_s, current)
        server = source is GoalSource.SERVER
        yaw = self.client.server_goal_yaw_rad if server else None
        hint = self.client.server_goal_route if server else None
        hint_narrow = server and self.client.server_goal_route_narrow
        self.active = ActiveGoal(source, np.asarray(goal, dtype=float), yaw_rad=yaw, hint=hint,
                                 hint_narrow=hint_narrow)
        route = self._route_to_active(now_s)
        if route is not None:
            return route
        self._give_up_external(self.active.goal, ReportReason.UNREACHABLE)
        self.active = None
        return Phase.WAIT, None

    def _pursue_local(self, now_s: float, current: list[tuple[float, float]] | None = None) -> Outcome:
        """Keep the strategy's goal while it is still useful, else try its candidates, best first."""
        ctx = self.context(now_s)
        if self.active is not None and self.active.source is GoalSource.LOCAL:
            if now_s - self._last_reconsider_s >= self.strategy.reconsider_period_s:
                self._last_reconsider_s = now_s
                if not self.strategy.still_useful(self.active.goal, ctx):
                    self.active = None
            if self.active is not None:
                return self.replan(now_s, current)
        self.active = None
        for goal in self.strategy.candidates(ctx)[: self.max_goal_tries]:
            goal = np.asarray(goal, dtype=float)
            self.active = ActiveGoal(GoalSource.LOCAL, goal, yaw_rad=self.strategy.goal_yaw(goal))
            route = self._route_to_active(now_s)
            if route is not None:
                self._last_reconsider_s = now_s
                return route
            self.strategy.on_unreachable(self.active.goal, ctx)
            self.active = None
        return (Phase.DONE if len(self.strategy.candidates(ctx)) == 0 else Phase.SELECT), None

    def _route_to_active(self, now_s: float, current: list[tuple[float, float]] | None = None) -> Outcome:
        """Return the route to the active goal (or the back-out from a blocked start), None with no path;
        (FOLLOW, None) when the ``current`` route is kept.

        Raises RobotBoxedInError when the robot's own cell is blocked with no free cell nearby: that is no
        fault of the goal, which must not be marked unreachable."""
        p, a = self.fusion.fused(), self.active
        goal = (a.goal[0], a.goal[1])
        result = self.maps.plan((p.x, p.y), goal, self.neighbours.xy(now_s), current, a.hint, a.hint_narrow)
        self.hinted_routes += result.hinted
        self.narrow_hinted_routes += result.hinted and result.narrow
        if result.kept:
            self.routes_kept += 1
            self.active.narrow |= result.narrow
            return Phase.FOLLOW, None  # the follower keeps its task
        if result.escape is not None:
            if self.active.narrow:
                # Held in the gap that only the narrow margin opened (its route no longer clear): give the
                # goal up rather than back out and plan the same gap again. The look-ahead held a robot in
                # such a slot beside a bench for 60 s, backing out and driving back by turns
                # (clinic-unseen, 2 robots, seed 3, unknown poses).
                return None
            target, behind = back_out_move(p, result.escape, self.min_escape_m)
            return Phase.BACKOUT, Route([target], reverse=behind)
        if result.start_blocked:
            raise RobotBoxedInError(result.reason)
        if result.waypoints is None:
            return None
        self.narrow_routes += result.narrow
        self.active.narrow |= result.narrow
        self.active.target = result.target
        return Phase.FOLLOW, Route(result.waypoints)
