"""``routing``: split the merged map's viewpoints among the robots as open routes that minimise the
makespan (the time until the last robot is done), and send each robot to the first stop of its route.

- Nodes: one viewpoint per frontier cluster (the highest-gain one), at most ``max_viewpoints`` of them
  (highest gain first), plus the viewpoint each robot is already driving to (goal keeping).
- Costs: travel times on the merged map's planning grid (the server's ``CoordinationContext``: path
  length over the speed limit plus turn time over the turn-rate limit, shared/planning/path_costs.py);
  from each robot's current pose and heading to every viewpoint, and between viewpoints with their yaws.
  Without a context (plain ``assign``) straight lines stand in for paths.
- Solver: ``min_makespan_routes`` (shared/routing/ortools_routing.py), open routes: exact up to 6
  viewpoints, past that the compiled search of fixed work (shared/routing/makespan_search.py), so the
  routes are the same on every machine; ``solver="ortools"`` takes OR-Tools' time-limited search instead.
- When: again every ``solve_period_s``; at once when a robot joins or drops, or when a robot's goal is no
  longer a viewpoint (it was seen, or found unreachable). Between solves each robot keeps its goal.
- Hysteresis: each solve also routes with every robot first finishing its current goal (a viewpoint
  still within ``keep_radius_m`` of it, sent where it is now); the free routes replace those only when
  their makespan is shorter by ``keep_fraction`` and ``keep_s``, so two (nearly) equal choices do not
  make a robot flap between them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from shared.control.waypoint_follower import ControlLimits
from shared.coordination.coordinator import (
    Assignment,
    CoordinationContext,
    Coordinator,
    GoalSource,
    register,
)
from shared.routing.ortools_routing import (
    EXACT_VRP_MAX_VIEWPOINTS,
    UNREACHABLE_COST_S,
    Routes,
    RoutingSettings,
    RoutingSolver,
    min_makespan_routes,
    route_costs,
)

_LIMITS = ControlLimits()
# The warm-up instance: past the exact sizes, so that the compiled search runs (seeded, s of travel).
WARM_UP_ROBOTS = 2
WARM_UP_VIEWPOINTS = EXACT_VRP_MAX_VIEWPOINTS + 2
WARM_UP_SEED = 0
WARM_UP_SPAN_S = 10.0


@dataclass(frozen=True)
class RoutingCoordinatorSettings:
    """Node count, solve period (s), hysteresis (fraction, s, m), the straight-line fallback's limits and
    the solver's time budget (s)."""

    max_viewpoints: int = 40
    solve_period_s: float = 1.0
    keep_fraction: float = 0.25  # a robot's current goal costs it this fraction less ...
    keep_s: float = 2.0  # ... and this many seconds less
    keep_radius_m: float = 0.5  # a viewpoint this close to a robot's goal is that goal, moved a little
    # Two robots cannot both stand at goals nearer than this (m): two 0.18 m bodies, the look-ahead's 0.15 m
    # bubble beyond them, and slack. Of viewpoints this close the best is routed, and a goal two robots
    # kept goes to one (office, 2 robots, seed 3: both were sent to one spot and stood there 60 s).
    min_goal_separation_m: float = 0.6
    arrived_m: float = 0.35  # a robot this close to its goal, facing its yaw, has reached it ...
    facing_rad: float = 0.35
    observe_s: float = 2.0  # ... and a viewpoint still there this long after was seen and is unexplorable
    max_speed_mps: float = _LIMITS.max_speed_mps  # straight-line fallback only (no context)
    max_yaw_rate_radps: float = _LIMITS.max_yaw_rate_radps
    time_limit_s: float = 0.04  # per solve (OR-Tools only); a solve with held goals runs two
    # "search": the compiled search, the same routes on every machine; "ortools": OR-Tools' guided search
    # until time_limit_s (what this coordinator used before session 22; its routes depend on the load).
    solver: str = RoutingSolver.SEARCH.value

    def __post_init__(self) -> None:
        if self.solver not in {v.value for v in RoutingSolver}:
            raise ValueError(f"solver must be one of {[v.value for v in RoutingSolver]}: {self.solver!r}")
        if self.max_viewpoints < 1 or self.solve_period_s <= 0.0 or not 0.0 <= self.keep_fraction < 1.0:
            raise ValueError("need max_viewpoints >= 1, solve_period_s > 0 and 0 <= keep_fraction < 1")
        if self.keep_s < 0.0 or self.keep_radius_m < 0.0 or self.min_goal_separation_m < 0.0:
            raise ValueError("keep_s, keep_radius_m and min_goal_separation_m must be >= 0")


def straight_travel_times(
    from_xy: np.ndarray,
    from_yaw_rad: np.ndarray | None,
    to_xy: np.ndarray,
    to_yaw_rad: np.ndarray | None,
    max_speed_mps: float,
    max_yaw_rate_radps: float,
) -> np.ndarray:
    """Return (S, T) seconds along straight lines: distance over speed plus the turns onto the line and
    onto the target yaw over the turn rate."""
    d = to_xy[None, :, :2] - from_xy[:, None, :2]
    dist = np.hypot(d[..., 0], d[..., 1])
    heading = np.arctan2(d[..., 1], d[..., 0])
    turn = np.zeros(dist.shape)
    if from_yaw_rad is not None:
        turn += np.where(dist > 0, _abs_angle(heading - from_yaw_rad[:, None]), 0.0)
    if to_yaw_rad is not None:
        arrive = np.where(dist > 0, heading, from_yaw_rad[:, None] if from_yaw_rad is not None else heading)
        turn += _abs_angle(to_yaw_rad[None, :] - arrive)
    return dist / max_speed_mps + turn / max_yaw_rate_radps


def _abs_angle(a_rad: np.ndarray) -> np.ndarray:
    """Return |a| wrapped to [0, pi]."""
    return np.abs((a_rad + np.pi) % (2.0 * np.pi) - np.pi)


def routes_with_hysteresis(
    start_cost: np.ndarray,
    cost: np.ndarray,
    kept: dict[int, int],
    routing: RoutingSettings,
    keep_fraction: float,
    keep_s: float,
) -> tuple[Routes, list[int | None]]:
    """Return the routes and each robot's first node (None: no reachable one). Hysteresis: the free
    solution replaces the one where every robot first finishes its current goal (``kept``: robot row to
    node) only when its makespan is shorter by ``keep_fraction`` and ``keep_s`` (s)."""
    free = min_makespan_routes(start_cost, cost, routing)
    free_first = [
        route[0] if route and start_cost[r, route[0]] < UNREACHABLE_COST_S else None
        for r, route in enumerate(free.routes)
    ]
    if not kept:
        return free, free_first
    rest = np.array([v for v in range(cost.shape[0]) if v not in set(kept.values())], dtype=np.int64)
    sc = start_cost[:, rest].copy()
    lead_s = np.zeros(len(start_cost))
    for r, j in kept.items():  # this robot starts from its goal, that far away
        lead_s[r] = start_cost[r, j]
        sc[r] = start_cost[r, j] + cost[j, rest]
    held = min_makespan_routes(sc, cost[np.ix_(rest, rest)], routing)
    held_makespan = max(
        c if route else lead_s[r]
        for r, (route, c) in enumerate(zip(held.routes, held.route_costs_s, strict=True))
    )
    if free.makespan_s < held_makespan * (1.0 - keep_fraction) - keep_s:
        return free, free_first
    held_first: list[int | None] = []
    for r, route in enumerate(held.routes):
        if r in kept:
            held_first.append(kept[r])
        else:
            ok = route and sc[r, route[0]] < UNREACHABLE_COST_S
            held_first.append(int(rest[route[0]]) if ok else None)
    routes = Routes(
        [
            ([kept[r]] if r in kept else []) + [int(rest[v]) for v in route]
            for r, route in enumerate(held.routes)
        ],
        list(held.route_costs_s),
    )
    return routes, held_first


def give_idle_robots_tails(
    routes: Routes, firsts: list[int | None], start_cost: np.ndarray, cost: np.ndarray
) -> tuple[Routes, list[int | None]]:
    """Return the routes with each robot left without a stop given the last stop of another robot's route
    (of two stops or more) that it reaches soonest, when it gets there before that route's robot would.

    The makespan objective leaves a robot idle whenever the longest route does not depend on it, and its
    tie-break (the least total travel) even prefers that; an idle robot waits for the next solve while it
    could be seeing new ground. Taking a route's last stop changes no robot's current goal, and neither
    route ends later than the route it came from did, so the makespan does not grow."""
    lists = [list(r) for r in routes.routes]
    firsts = list(firsts)
    for r in range(len(lists)):
        if firsts[r] is not None:
            continue
        best, best_s = None, math.inf
        for o, route in enumerate(lists):
            if o == r or len(route) < 2:
                continue
            v, arrive_s = route[-1], route_costs([route], start_cost[o : o + 1], cost)[0]
            mine_s = float(start_cost[r, v])
            if mine_s < min(arrive_s, UNREACHABLE_COST_S) and mine_s < best_s:
                best, best_s = o, mine_s
        if best is not None:
            v = lists[best].pop()
            lists[r], firsts[r] = [v], v
    if lists == routes.routes:
        return routes, firsts
    return Routes(lists, route_costs(lists, start_cost, cost)), firsts


def apart(xy: np.ndarray, order: np.ndarray, anchors: list[int], min_m: float) -> list[int]:
    """Return the indices of ``order`` (best first) kept greedily at least ``min_m`` from every index kept
    before them and from each of ``anchors`` (the robots' kept goals, which are routed anyway)."""
    chosen: list[int] = []
    for k in order.tolist():
        near = [j for j in (*anchors, *chosen) if j != k]
        if not near or float(np.hypot(*(xy[near] - xy[k]).T).min()) >= min_m:
            chosen.append(k)
    return chosen


@dataclass(frozen=True)
class _Kept:
    """A robot's goal from the last solve (root frame)."""

    xyz: np.ndarray
    yaw_rad: float | None


@register
class RoutingCoordinator(Coordinator):
    """Min-makespan open routes over viewpoints, re-solved at ~1 Hz with goal keeping and hysteresis."""

    name = "routing"
    Settings = RoutingCoordinatorSettings
    goal_source = GoalSource.VIEWPOINTS
    uses_context = True
    replan_on_roster_change = True

    def __init__(self, settings: RoutingCoordinatorSettings | None = None) -> None:
        super().__init__(settings)
        s = self.settings
        self.routing = RoutingSettings(time_limit_s=s.time_limit_s, solver=RoutingSolver(s.solver))
        self.current: dict[str, _Kept | None] = {}
        self.last_solve_s = -math.inf
        self.solves = 0
        self.last_routes: Routes | None = None  # the last solve's routes, over ``last_nodes``
        self.last_nodes = np.zeros(0, dtype=np.int64)  # goal indices of the last solve's nodes
        self.reached: list[tuple[np.ndarray, float]] = []  # goals robots reached (root xyz, when)
        self._goals = np.zeros((0, 3))  # this call's goals

    def warm_up(self) -> None:
        """Solve a small seeded instance with the compiled search, so that a server's first real solve does
        not wait on its compile (about 20 s with no numba cache, longer than a client waits for goals)."""
        if self.routing.solver is not RoutingSolver.SEARCH:
            return
        rng = np.random.default_rng(WARM_UP_SEED)
        xy = rng.uniform(0.0, WARM_UP_SPAN_S, size=(WARM_UP_VIEWPOINTS, 2))
        cost = np.hypot(*(xy[:, None, :] - xy[None, :, :]).transpose(2, 0, 1))
        start_cost = rng.uniform(0.0, WARM_UP_SPAN_S, size=(WARM_UP_ROBOTS, WARM_UP_VIEWPOINTS))
        min_makespan_routes(start_cost, cost, self.routing)

    def assign(
        self, goals: np.ndarray, robots: dict[str, tuple[float, float]]
    ) -> dict[str, np.ndarray | None]:
        """Return each robot's goal, routed over straight-line travel times."""
        return self.plan(goals, robots, CoordinationContext()).goals

    def plan(
        self, goals: np.ndarray, robots: dict[str, tuple[float, float]], context: CoordinationContext
    ) -> Assignment:
        """Return each robot's first route stop (and its yaw); solve only when due (see the module doc)."""
        names = sorted(robots)
        goals = np.asarray(goals, dtype=float).reshape(-1, 3)
        if not names or len(goals) == 0:
            self.current = {n: None for n in names}
            return Assignment({n: None for n in names})
        self._goals = goals
        arrived = self._arrivals(robots, names, context)
        observed = self._observed(goals, context.now_s)
        matches = self._match_kept(goals, names)
        due = (
            arrived
            or set(names) != set(self.current)
            or context.now_s - self.last_solve_s >= self.settings.solve_period_s - 1e-9
            or any(self.current.get(n) is not None and matches[n] is None for n in names)
        )
        if due:
            self._solve(goals, robots, names, context, matches)
        else:
            self._follow(goals, context, matches)
        out = self._assignment(names)
        out.observed = observed
        return out

    def _arrivals(
        self, robots: dict[str, tuple[float, float]], names: list[str], ctx: CoordinationContext
    ) -> bool:
        """Release the goals that robots reached (near it, facing its yaw); return whether any was."""
        s = self.settings
        any_reached = False
        for n in names:
            kept = self.current.get(n)
            if kept is None or math.dist(robots[n], kept.xyz[:2]) > s.arrived_m:
                continue
            yaw = ctx.robot_yaw_rad.get(n)
            turning = kept.yaw_rad is not None and yaw is not None
            if turning and abs(math.remainder(yaw - kept.yaw_rad, 2.0 * math.pi)) > s.facing_rad:
                continue
            self.reached.append((kept.xyz.copy(), ctx.now_s))
            self.current[n] = None
            any_reached = True
        return any_reached

    def _observed(self, goals: np.ndarray, now_s: float) -> list[np.ndarray]:
        """Return the viewpoints still offered near a goal reached observe_s ago: seen from there, they stay
        unexplorable (the server stops offering them); forget reached goals that old."""
        s = self.settings
        out, left = [], []
        for xyz, t in self.reached:
            if now_s - t < s.observe_s:
                left.append((xyz, t))
                continue
            near = np.hypot(goals[:, 0] - xyz[0], goals[:, 1] - xyz[1]) <= s.keep_radius_m
            out.extend(goals[k].copy() for k in np.flatnonzero(near))
        self.reached = left
        return out

    # --- one solve -------------------------------------------------------------------------------------

    def _solve(
        self,
        goals: np.ndarray,
        robots: dict[str, tuple[float, float]],
        names: list[str],
        ctx: CoordinationContext,
        matches: dict[str, int | None],
    ) -> None:
        """Route the robots over the node viewpoints and keep each robot's first stop."""
        nodes = self._nodes(goals, ctx, matches)
        if len(nodes) == 0:  # every viewpoint is near a goal just reached: wait for its frames
            self.current = {n: None for n in names}
            self.last_solve_s = ctx.now_s
            return
        goal_yaw = None if ctx.goal_yaw_rad is None else np.asarray(ctx.goal_yaw_rad, dtype=float)
        node_yaw = None if goal_yaw is None else goal_yaw[nodes]
        robot_xy = np.array([robots[n] for n in names], dtype=float).reshape(-1, 2)
        robot_yaw = None
        if all(n in ctx.robot_yaw_rad for n in names):
            robot_yaw = np.array([ctx.robot_yaw_rad[n] for n in names], dtype=float)
        node_xy = goals[nodes, :2]
        if (robot_yaw is None) == (node_yaw is None):  # one search for robots and nodes alike
            from_yaw = None if robot_yaw is None else np.concatenate([robot_yaw, node_yaw])
            times = self._times(ctx, np.vstack([robot_xy, node_xy]), from_yaw, node_xy, node_yaw)
        else:
            times = np.vstack(
                [
                    self._times(ctx, robot_xy, robot_yaw, node_xy, node_yaw),
                    self._times(ctx, node_xy, node_yaw, node_xy, node_yaw),
                ]
            )
        start_cost, cost = times[: len(names)], times[len(names) :]
        kept = {
            r: int(np.flatnonzero(nodes == matches[n])[0])
            for r, n in enumerate(names)
            if matches[n] is not None
        }
        s = self.settings
        routes, firsts = routes_with_hysteresis(
            start_cost, cost, kept, self.routing, s.keep_fraction, s.keep_s
        )
        routes, firsts = give_idle_robots_tails(routes, firsts, start_cost, cost)
        previous, self.current = self.current, {}
        for r, n in enumerate(names):
            j = firsts[r]
            if j is None:
                self.current[n] = None
            elif r in kept and j == kept[r]:
                self.current[n] = self._kept_goal(previous[n], ctx, int(nodes[j]))  # held
            else:
                k = int(nodes[j])
                self.current[n] = _Kept(goals[k].copy(), None if goal_yaw is None else float(goal_yaw[k]))
        self.last_routes, self.last_nodes = routes, nodes
        self.last_solve_s = ctx.now_s
        self.solves += 1

    def _times(
        self,
        ctx: CoordinationContext,
        from_xy: np.ndarray,
        from_yaw: np.ndarray | None,
        to_xy: np.ndarray,
        to_yaw: np.ndarray | None,
    ) -> np.ndarray:
        """Return travel times from the context's grid, else along straight lines."""
        if ctx.travel_times is not None:
            t = ctx.travel_times(from_xy, from_yaw, to_xy, to_yaw)
        else:
            s = self.settings
            t = straight_travel_times(from_xy, from_yaw, to_xy, to_yaw, s.max_speed_mps, s.max_yaw_rate_radps)
        return np.where(np.isfinite(t), t, np.inf)

    def _nodes(
        self, goals: np.ndarray, ctx: CoordinationContext, matches: dict[str, int | None]
    ) -> np.ndarray:
        """Return goal indices to route: the best of each cluster, capped by gain, plus the kept goals."""
        n = len(goals)
        gain = np.ones(n) if ctx.goal_gain is None else np.asarray(ctx.goal_gain, dtype=float)
        cluster = np.arange(n) if ctx.goal_cluster is None else np.asarray(ctx.goal_cluster)
        order = np.lexsort((np.arange(n), -gain))  # highest gain first, index order on ties
        fresh = np.ones(n, dtype=bool)  # not near a goal just reached: what it sees is being merged
        for xyz, _ in self.reached:
            fresh &= np.hypot(goals[:, 0] - xyz[0], goals[:, 1] - xyz[1]) > self.settings.keep_radius_m
        order = order[fresh[order]]
        _, first = np.unique(cluster[order], return_index=True)
        kept = [k for k in matches.values() if k is not None]
        best = apart(goals[:, :2], order[np.sort(first)], kept, self.settings.min_goal_separation_m)
        return np.array(sorted(set(best[: self.settings.max_viewpoints]) | set(kept)), dtype=np.int64)

    # --- goal keeping ----------------------------------------------------------------------------------

    def _match_kept(self, goals: np.ndarray, names: list[str]) -> dict[str, int | None]:
        """Return per robot the index of the goal that is its current one (nearest within keep_radius_m);
        a goal that matches two robots' goals is the nearer one's, and a kept goal within
        ``min_goal_separation_m`` of another robot's is let go (the solve gives that robot another)."""
        s = self.settings
        found: list[tuple[float, str, int]] = []
        for n in names:
            kept = self.current.get(n)
            if kept is None:
                continue
            d = np.hypot(goals[:, 0] - kept.xyz[0], goals[:, 1] - kept.xyz[1])
            k = int(np.argmin(d))
            if d[k] <= s.keep_radius_m + 1e-9:
                found.append((float(d[k]), n, k))
        out: dict[str, int | None] = dict.fromkeys(names)
        taken: list[int] = []
        for _, n, k in sorted(found):  # the nearest match first; names break ties
            if all(math.dist(goals[k, :2], goals[j, :2]) >= s.min_goal_separation_m for j in taken):
                out[n] = k
                taken.append(k)
        return out

    def _follow(self, goals: np.ndarray, ctx: CoordinationContext, matches: dict[str, int | None]) -> None:
        """Keep each robot's goal where it is (a moved goal would make the robot plan again), with the yaw
        of the viewpoint that matches it now."""
        for n, k in matches.items():
            if k is not None:
                self.current[n] = self._kept_goal(self.current[n], ctx, k)

    def _kept_goal(self, kept: _Kept, ctx: CoordinationContext, k: int) -> _Kept:
        """Return the kept goal as its matching viewpoint ``k`` is now. (Holding the position as sent
        stalled a fleet: a goal the robot found unreachable, and so ignored, kept being sent while a
        viewpoint stayed near it.)"""
        yaw = None if ctx.goal_yaw_rad is None else float(ctx.goal_yaw_rad[k])
        return _Kept(self._goals[k].copy(), yaw)

    def _assignment(self, names: list[str]) -> Assignment:
        """Return the kept goals as an Assignment."""
        goals: dict[str, np.ndarray | None] = {}
        yaws: dict[str, float] = {}
        for n in names:
            kept = self.current.get(n)
            goals[n] = None if kept is None else kept.xyz.copy()
            if kept is not None and kept.yaw_rad is not None:
                yaws[n] = kept.yaw_rad
        return Assignment(goals, yaws)
