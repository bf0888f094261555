"""``tour``: viewpoint-tour exploration after FUEL's design (HKUST; the ideas, not the code).

Every planning round (at least once a second, through ``still_useful``):

1. **Frontier clusters** on the robot's own 3D map inside the area's height band, updated over the blocks
   the last frames changed (shared/exploration/frontier_clusters.py).
2. **Viewpoints** around each cluster: poses (x, y, yaw) on known-free cells the planner reaches, with the
   gain the sensor would see from them by ray casting (shared/exploration/viewpoints.py). None left with
   a gain of at least ``min_gain_voxels``: the area is explored and the robot is done.
3. **Global order**: an open asymmetric TSP over the best viewpoint of each of up to
   ``global_tour_clusters`` clusters, from the robot's pose, on travel times (path length on the planning
   grid over the speed limit plus turns over the turn-rate limit, shared/planning/path_costs.py), solved by
   a compiled 2-opt / or-opt descent from every first stop (shared/routing/local_search.py); with
   ``global_tour_clusters`` 0, over the ``max_tour_clusters`` best by rate, exactly
   (shared/routing/ortools_routing.py).
4. **Local refinement**: along the first ``refine_clusters`` clusters of the order, the combination of
   their viewpoints (each cluster's best few) with the least travel time.
5. **Goal keeping**: the current viewpoint is kept unless its gain collapsed or the new tour is shorter by
   ``hysteresis_s`` than going there first (``GoalKeeper``), so that goals do not flap.

Goals carry their yaw (``goal_yaw``): the robot turns to it at the end of the path instead of scanning a
full circle. The only full circle is the robot's start-up scan, when nothing has been seen yet. On the
way the robot drives arcs through the corners of its paths (``TURN_WHILE_DRIVING_RAD``) rather than
stopping to turn in place at each.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from shared.control.waypoint_follower import TURN_WHILE_DRIVING_RAD, ControlLimits
from shared.coordination.coordinator import GoalSource as ServerGoalSource
from shared.exploration.goal_set import DropReason
from shared.exploration.viewpoints import (
    MIN_VIEWPOINT_GAIN_VOXELS,
    ViewpointFinder,
    Viewpoints,
    ViewpointSettings,
    stand_grid,
)
from shared.geometry import Pose2D
from shared.planning.path_costs import GridTravelTimes
from shared.planning.planning_module import PlanningModule, PlanningSettings
from shared.routing.local_search import local_search_open_tsp_order
from shared.routing.ortools_routing import RoutingSettings, open_tsp_order
from shared.sensor import SensorSpec
from shared.strategies.base import ExplorationContext, ExplorationStrategy, register

# A goal is the plan's viewpoint when their positions are this close (m).
SAME_GOAL_M = 0.05
# A plan's viewpoint this near the kept goal stands for the same view (m): keeping the goal drops it.
KEEP_SAME_VIEW_M = 0.5
# Travel costs are computed on the planning grid coarsened by this factor (5 cm -> 10 cm): a cell is free
# when any of its fine cells is free (the inflated walls are far thicker than a coarse cell).
COST_GRID_FACTOR = 2
# A round's gains are settled lazily (shared/exploration/viewpoints.py): while the tour's clusters hold a
# stale gain, the best this many times the tour's size by rate are cast again at once (fewer passes).
SETTLE_AHEAD = 2


@dataclass(frozen=True)
class TourSettings:
    """Viewpoints, tour and goal keeping; metres, seconds, radians, voxel counts."""

    # Below this a viewpoint is not worth driving to: twice the viewpoints' floor, since a trip costs the
    # robot a stop and a turn (3 s or more). Counts are ray-sampled (10 degree azimuths): the shadow of a
    # 0.5 m box seen from 2 m counts about 50, so a higher floor ends a cluttered hall early (4x ended
    # cluttered-hall at 94.8 %).
    min_gain_voxels: int = 2 * MIN_VIEWPOINT_GAIN_VOXELS
    # The gain's ray set and sampling, lighter than the done check's default (a decision within 50 ms).
    candidates_per_cluster: int = 12
    elevation_rays: int = 5
    keep_per_cluster: int = 3  # viewpoints per cluster offered to the local refinement
    # Clusters in the TSP (the best by gain per travel time, below). With the robot, 7 nodes: the solver's
    # exact search (ortools_routing.EXACT_TSP_MAX_NODES), which, unlike its time-limited local search,
    # gives the same order whatever the machine's load, so a run stays deterministic for its seed.
    max_tour_clusters: int = 6
    # Gain per second of travel ranks the clusters for the tour; this is added to the travel time (s): the
    # stop and turn that any viewpoint costs, so that a near one is not worth infinitely much.
    rate_offset_s: float = 3.0
    exact_pair_clusters: int = 6  # of those, the nearest whose pairwise costs are grid paths (else straight)
    # The global tour (0: off, the local tour above only): up to this many clusters (by the same rate) join
    # the TSP, every pair costed on the grid, ordered by a compiled 2-opt / or-opt descent
    # (shared/routing/local_search.py: OR-Tools' model alone takes ~5 ms a solve at 24 clusters). A small
    # pocket next door is then visited on the way rather than left for a trip back; one robot explored
    # office in 335 s instead of 406 s, and 7 worlds in 8 % less time (docs/results/tour/FINDINGS.md,
    # session 20).
    global_tour_clusters: int = 24
    tsp_time_limit_s: float = 0.02  # OR-Tools' budget per solve, for tours past the exact search
    refine_clusters: int = 3  # clusters along the tour whose viewpoint choice is refined together
    refine_gain_fraction: float = 0.6  # a refined viewpoint keeps this share of its cluster's best gain
    # A new first goal must shorten the tour by this much to replace the current one: about one quarter
    # turn (1.3 s at 1.2 rad/s) plus a second of driving, the price of turning away mid-way.
    hysteresis_s: float = 3.0
    collapse_fraction: float = 0.25  # the current goal is dropped when its gain falls below this share
    max_speed_mps: float = ControlLimits.max_speed_mps  # the robot's limits (the travel-time model)
    max_yaw_rate_radps: float = ControlLimits.max_yaw_rate_radps

    def __post_init__(self) -> None:
        if self.min_gain_voxels < 1 or self.keep_per_cluster < 1 or self.max_tour_clusters < 1:
            raise ValueError("min_gain_voxels, keep_per_cluster and max_tour_clusters must be >= 1")
        if self.tsp_time_limit_s <= 0 or self.max_speed_mps <= 0 or self.max_yaw_rate_radps <= 0:
            raise ValueError("tsp_time_limit_s, max_speed_mps and max_yaw_rate_radps must be positive")
        if not (0.0 <= self.refine_gain_fraction <= 1.0 and 0.0 <= self.collapse_fraction <= 1.0):
            raise ValueError("refine_gain_fraction and collapse_fraction must lie in [0, 1]")

    def viewpoints(self) -> ViewpointSettings:
        """Return the viewpoint search's settings."""
        return ViewpointSettings(
            keep_per_cluster=self.keep_per_cluster,
            min_gain_voxels=self.min_gain_voxels,
            max_candidates_per_cluster=self.candidates_per_cluster,
            elevation_rays=self.elevation_rays,
        )


@dataclass(frozen=True)
class Plan:
    """One round's tour: goals (K, 3) in visiting order with their yaws (K,) and gains (K,); ``cost_s`` is
    the tour's travel time from the robot."""

    goals: np.ndarray
    yaws: np.ndarray
    gains: np.ndarray
    cost_s: float

    @classmethod
    def empty(cls) -> Plan:
        """Return the plan of an explored area."""
        return cls(np.zeros((0, 3)), np.zeros(0), np.zeros(0, dtype=np.int64), 0.0)


class GoalKeeper:
    """Hysteresis between rounds: keep the current goal unless the new plan is clearly better."""

    def __init__(self, hysteresis_s: float, collapse_fraction: float) -> None:
        self.hysteresis_s = hysteresis_s
        self.collapse_fraction = collapse_fraction
        self.goal: np.ndarray | None = None
        self.yaw_rad = 0.0
        self.chosen_gain = 0

    def choose(self, new_cost_s: float, keep_cost_s: float, current_gain: int, min_gain: int) -> bool:
        """Return True to keep the current goal: its gain (now ``current_gain``) has not collapsed below
        ``collapse_fraction`` of its gain when chosen (nor below ``min_gain``), and going there first
        (``keep_cost_s``) costs less than the new tour (``new_cost_s``) plus the hysteresis."""
        if self.goal is None:
            return False
        if current_gain < max(min_gain, self.collapse_fraction * self.chosen_gain):
            return False
        return keep_cost_s <= new_cost_s + self.hysteresis_s

    def set(self, goal: np.ndarray, yaw_rad: float, gain: int) -> None:
        """Make ``goal`` the current one."""
        self.goal, self.yaw_rad, self.chosen_gain = np.asarray(goal, dtype=float), float(yaw_rad), int(gain)

    def clear(self) -> None:
        """Keep no goal."""
        self.goal = None


@register
class Tour(ExplorationStrategy):
    """Viewpoint tour (see the module doc); the routing coordinator with several robots.

    Size: over 250 lines with its planning round (grid, viewpoints, costs, TSP, refinement, keeping),
    each step a short method of its own."""

    name = "tour"
    Settings = TourSettings
    coordinator = "routing"
    server_goal_source = ServerGoalSource.VIEWPOINTS
    scan_on_arrival = False
    reconsider_period_s = 1.0
    heading_tolerance_rad = TURN_WHILE_DRIVING_RAD
    drops_unseen_way_at_once = True

    def __init__(
        self,
        settings: TourSettings | None = None,
        planning: PlanningSettings | None = None,
        sensor: SensorSpec | None = None,
    ) -> None:
        super().__init__(settings)
        s = self.settings
        self.sensor = sensor or SensorSpec()
        self.finder = ViewpointFinder(self.sensor, s.viewpoints())
        # The same search at the planner's narrow margin, made when nothing is planned at the full one (as
        # the server does: MergedMapPlanning.find_viewpoints); its own, since a finder samples its clusters'
        # poses on the standing cells of its first search.
        self.narrow_finder: ViewpointFinder | None = None
        self.narrow = False  # the last round was planned at the narrow margin
        self.narrow_rounds = 0
        self.routing = RoutingSettings(time_limit_s=s.tsp_time_limit_s)
        self.projection = PlanningModule(planning or PlanningSettings())
        self.keeper = GoalKeeper(s.hysteresis_s, s.collapse_fraction)
        self.plan = Plan.empty()
        self._plan_s = -math.inf  # the round the plan was made in
        self._stand = None
        self._times: GridTravelTimes | None = None  # travel times on the last round's cost grid
        self.rounds = 0

    # -- the strategy interface ----------------------------------------------------------------------

    def candidates(self, ctx: ExplorationContext) -> np.ndarray:
        """Return this round's tour, the goal to pursue first; empty when explored."""
        plan = self._round(ctx)
        if len(plan.goals):
            self.keeper.set(plan.goals[0], plan.yaws[0], int(plan.gains[0]))
        else:
            self.keeper.clear()
        return plan.goals.copy()

    def goal_yaw(self, goal: np.ndarray) -> float | None:
        """Return the yaw of the plan's viewpoint at ``goal``."""
        k = self._index_of(goal)
        return None if k is None else float(self.plan.yaws[k])

    def still_useful(self, goal: np.ndarray, ctx: ExplorationContext) -> bool:
        """Plan a new round; keep ``goal`` when it is the tour's first, or when the keeper keeps it."""
        plan = self._round(ctx)
        if len(plan.goals) == 0:
            return False
        if np.hypot(*(plan.goals[0, :2] - goal[:2])) < SAME_GOAL_M:
            return True
        k = self.keeper
        if k.goal is None or np.hypot(*(k.goal[:2] - goal[:2])) >= SAME_GOAL_M:
            return False
        if not self._stand.contains(goal[None, :2])[0]:
            return False
        gain = self._finder().gain_at(float(goal[0]), float(goal[1]), k.yaw_rad)
        kept = self.kept_plan(ctx.pose, goal, k.yaw_rad, gain, plan)
        if not k.choose(plan.cost_s, kept.cost_s, gain, self.settings.min_gain_voxels):
            return False
        self.plan = kept  # the plan goes there first, so that the goal's yaw is still known
        return True

    def kept_plan(self, pose: Pose2D, goal: np.ndarray, yaw_rad: float, gain: int, plan: Plan) -> Plan:
        """Return ``plan`` with ``goal`` visited first (and its own viewpoint, if the plan holds one near
        it, no more), costed like the plan itself."""
        rest = np.hypot(plan.goals[:, 0] - goal[0], plan.goals[:, 1] - goal[1]) >= KEEP_SAME_VIEW_M
        goals = np.vstack([np.asarray(goal, dtype=float)[None, :3], plan.goals[rest]])
        yaws = np.concatenate([[yaw_rad], plan.yaws[rest]])
        cost = self._time_from_robot(pose, goals[0], yaw_rad) + sum(
            self._pair_s(goals[i], yaws[i], goals[i + 1], yaws[i + 1]) for i in range(len(goals) - 1)
        )
        return Plan(goals, yaws, np.concatenate([[gain], plan.gains[rest]]), float(cost))

    def on_unreachable(self, goal: np.ndarray, ctx: ExplorationContext) -> None:
        """No path to a viewpoint: never offer that pose again."""
        ctx.unreachable.add(goal)
        if self.keeper.goal is not None and np.hypot(*(self.keeper.goal[:2] - goal[:2])) < SAME_GOAL_M:
            self.keeper.clear()

    def on_finished(self, goal: np.ndarray, ctx: ExplorationContext) -> None:
        """Reached and turned to its yaw: what the viewpoint promised and the sensor still did not see from
        there was observed and stays unexplorable: give those voxels up, and never offer the pose again.
        Judged on the map as it is now: the last round's copy lacks the frames of the final approach and
        turn, which saw most of the promise (thesis-single: 172 of 227 promised voxels known by then)."""
        self.keeper.clear()
        k = self._index_of(goal)
        yaw = float(self.plan.yaws[k]) if k is not None else 0.0
        finder = self._finder()
        finder.refresh(ctx.map, ctx.boundary)
        if finder.gain_at(float(goal[0]), float(goal[1]), yaw) >= self.settings.min_gain_voxels:
            finder.give_up_seen(float(goal[0]), float(goal[1]), yaw)
            with ctx.unreachable.dropping_as(DropReason.OBSERVED_UNEXPLORABLE):
                ctx.unreachable.add(goal)
        self._plan_s = -math.inf  # plan afresh for the next goal

    # -- one planning round --------------------------------------------------------------------------

    def _round(self, ctx: ExplorationContext) -> Plan:
        """Return the plan of this round (made once per round time)."""
        if ctx.now_s == self._plan_s:
            return self.plan
        self._plan_s = ctx.now_s
        self.rounds += 1
        self.plan = self._plan_at(ctx, narrow=False)
        if len(self.plan.goals) == 0 and self.projection.settings.narrows:
            # Nothing at the full margin: a room behind a gap only the narrow margin opens is not explored
            # (the robot's planner falls back to that margin too).
            self.narrow_rounds += 1
            self.plan = self._plan_at(ctx, narrow=True)
        return self.plan

    def _plan_at(self, ctx: ExplorationContext, narrow: bool) -> Plan:
        """Return the plan on the planner's grid at the full (or narrow) margin, searched with that margin's
        finder; its standing cells and travel times stay for the round."""
        self.narrow = narrow
        grid, blocked = ctx.plan_grid(narrow) if ctx.plan_grid is not None else self._own_grid(ctx, narrow)
        self._stand = stand_grid(grid, blocked, [(ctx.pose.x, ctx.pose.y)])
        self.set_cost_grid(*_coarse_free(~blocked, grid.origin_xy, grid.resolution_m))
        if narrow and self.narrow_finder is None:
            self.narrow_finder = ViewpointFinder(self.sensor, self.settings.viewpoints())
        vps = self._finder().find(ctx.map, ctx.boundary, ctx.unreachable, self._stand, settle=False)
        return self._tour(vps, ctx.pose) if len(vps) else Plan.empty()

    def _finder(self) -> ViewpointFinder:
        """Return the finder of the last round's margin."""
        return self.narrow_finder if self.narrow else self.finder

    def set_cost_grid(self, free: np.ndarray, origin_xy: tuple[float, float], resolution_m: float) -> None:
        """Price travel on this free mask (until the next round). A round asks from the robot and between the
        same viewpoints again and again: the travel times keep their searches."""
        s = self.settings
        self._times = GridTravelTimes(free, resolution_m, origin_xy, s.max_speed_mps, s.max_yaw_rate_radps)

    def _own_grid(self, ctx: ExplorationContext, narrow: bool = False):
        """Return the planner's grid and blocked mask (at the full or narrow margin) from the map alone (no
        robot planner at hand)."""
        grid = self.projection.grid(ctx.map, ctx.boundary, [(ctx.pose.x, ctx.pose.y)])
        margin_m = self.projection.settings.narrow_margin_m if narrow else None
        return grid, self.projection.blocked(grid, [], margin_m)

    def _tour(self, vps: Viewpoints, pose: Pose2D) -> Plan:
        """Order one viewpoint per cluster by an open TSP from the robot, then refine the first few."""
        s = self.settings
        while True:  # lazy: the chosen clusters' gains are cast again until current (see ViewpointFinder)
            t_robot = self._times_from_robot(pose, vps.xyz[:, :2], vps.yaw_rad)
            reach = np.isfinite(t_robot)
            if not reach.any():
                return Plan.empty()
            reps = _best_reachable_per_cluster(vps, reach)
            # The clusters worth most per second of travel make the tour (a small pocket next door waits:
            # it is often seen on the way); the TSP then orders them.
            ranked = reps[np.argsort(-vps.gain[reps] / (t_robot[reps] + s.rate_offset_s), kind="stable")]
            reps = ranked[: s.max_tour_clusters]
            # Settle the runners-up too (SETTLE_AHEAD times the tour): they are next when a bound falls.
            ahead = ranked[: SETTLE_AHEAD * len(reps)]
            if s.global_tour_clusters > len(reps):  # and the nearest: a global tour starts near the robot
                near = ranked[np.argsort(t_robot[ranked], kind="stable")[: s.refine_clusters * SETTLE_AHEAD]]
                ahead = np.concatenate([ahead, near])
            stale = _stale_clusters(vps, vps.cluster[ahead])
            if not np.isin(vps.cluster[reps], stale).any():
                if s.global_tour_clusters <= len(reps):
                    break
                # The global tour's first clusters must be current too: the goal comes from them.
                order = self._global_order(vps, ranked[: s.global_tour_clusters], t_robot)
                stale = _stale_clusters(vps, vps.cluster[order[: s.refine_clusters]])
                if len(stale) == 0:
                    return self._plan_of(vps, order, t_robot)
            vps = self._finder().settle(stale)
            if len(vps) == 0:
                return Plan.empty()
        reps = reps[np.argsort(t_robot[reps], kind="stable")]
        cost = self._tour_costs(vps, reps, t_robot)
        order = [reps[i - 1] for i in open_tsp_order(cost, 0, self.routing)[1:]]
        return self._plan_of(vps, order, t_robot)

    def _global_order(self, vps: Viewpoints, reps: np.ndarray, t_robot: np.ndarray) -> list[int]:
        """Return ``reps`` (one viewpoint per cluster) ordered by an open TSP on grid costs for every pair."""
        reps = reps[np.argsort(t_robot[reps], kind="stable")]
        n = len(reps)
        cost = np.zeros((n + 1, n + 1))
        cost[0, 1:] = t_robot[reps]
        xy, yaw = vps.xyz[reps, :2], vps.yaw_rad[reps]
        straight = self._pairs_s(xy, yaw)
        grid = self._grid_times(xy, yaw, xy, yaw)
        cost[1:, 1:] = np.where(np.isfinite(grid), np.maximum(grid, straight), straight)
        np.fill_diagonal(cost, 0.0)
        return [int(reps[i - 1]) for i in local_search_open_tsp_order(cost, 0)[1:]]

    def _plan_of(self, vps: Viewpoints, order: list[int], t_robot: np.ndarray) -> Plan:
        """Return the plan visiting ``order``, its first clusters' viewpoints refined."""
        head = self._refine(vps, order, t_robot)
        seq = head + order[len(head):]
        goals, yaws = vps.xyz[seq], vps.yaw_rad[seq]
        total = float(t_robot[seq[0]]) + sum(
            self._pair_s(goals[i], yaws[i], goals[i + 1], yaws[i + 1]) for i in range(len(seq) - 1)
        )
        return Plan(goals.copy(), yaws.copy(), vps.gain[seq].copy(), total)

    def _tour_costs(self, vps: Viewpoints, reps: list[int], t_robot: np.ndarray) -> np.ndarray:
        """Return the (1 + R, 1 + R) travel times: node 0 the robot, then the clusters' viewpoints. The
        nearest ``exact_pair_clusters`` get grid-path costs to all; other pairs go straight."""
        n = len(reps)
        cost = np.zeros((n + 1, n + 1))
        cost[0, 1:] = t_robot[reps]
        xy, yaw = vps.xyz[reps, :2], vps.yaw_rad[reps]
        cost[1:, 1:] = self._pairs_s(xy, yaw)
        m = min(n, self.settings.exact_pair_clusters)
        if m > 0:
            exact = self._grid_times(xy[:m], yaw[:m], xy, yaw)
            ok = np.isfinite(exact)
            block = cost[1 : m + 1, 1:]
            block[ok] = np.maximum(block[ok], exact[ok])
            cost[1 : m + 1, 1:] = block
            back = cost[1:, 1 : m + 1]  # the way back is as long (the turns differ little)
            okt = ok.T
            back[okt] = np.maximum(back[okt], exact.T[okt])
            cost[1:, 1 : m + 1] = back
        np.fill_diagonal(cost, 0.0)
        return cost

    def _refine(self, vps: Viewpoints, order: list[int], t_robot: np.ndarray) -> list[int]:
        """Return the first clusters' viewpoints (one each, in tour order) with the least travel time among
        each cluster's good ones (gain at least ``refine_gain_fraction`` of its best)."""
        s = self.settings
        options = []
        for rep in order[: s.refine_clusters]:
            members = np.flatnonzero((vps.cluster == vps.cluster[rep]) & np.isfinite(t_robot))
            good = members[vps.gain[members] >= s.refine_gain_fraction * vps.gain[rep]]
            options.append([int(v) for v in good] or [rep])
        if not options:
            return []
        best, best_cost = [o[0] for o in options], math.inf
        for combo in itertools.product(*options):
            c = float(t_robot[combo[0]])
            for a, b in itertools.pairwise(combo):
                c += self._pair_s(vps.xyz[a], vps.yaw_rad[a], vps.xyz[b], vps.yaw_rad[b])
            if c < best_cost - 1e-9:
                best, best_cost = list(combo), c
        return best

    # -- travel times --------------------------------------------------------------------------------

    def _times_from_robot(self, pose: Pose2D, xy: np.ndarray, yaw: np.ndarray) -> np.ndarray:
        """Return (K,) seconds from the robot's pose to each pose on the cost grid (inf: no path)."""
        return self._grid_times(np.array([[pose.x, pose.y]]), np.array([pose.yaw]), xy, yaw)[0]

    def _time_from_robot(self, pose: Pose2D, goal: np.ndarray, yaw: float) -> float:
        """Return the seconds from the robot's pose to one pose."""
        return float(self._times_from_robot(pose, goal[None, :2], np.array([yaw]))[0])

    def _grid_times(self, from_xy, from_yaw, to_xy, to_yaw) -> np.ndarray:
        """Return (S, T) travel times on this round's cost grid (shared/planning/path_costs.py)."""
        f = np.asarray
        return self._times(f(from_xy, dtype=float), f(from_yaw, dtype=float), f(to_xy, dtype=float),
                           f(to_yaw, dtype=float))

    def _pair_s(self, a_xy, a_yaw: float, b_xy, b_yaw: float) -> float:
        """Return the straight-line travel time from pose a to pose b: drive plus the two turns."""
        s = self.settings
        dx, dy = float(b_xy[0] - a_xy[0]), float(b_xy[1] - a_xy[1])
        d = math.hypot(dx, dy)
        if d < 1e-9:
            return abs(_wrap(b_yaw - a_yaw)) / s.max_yaw_rate_radps
        heading = math.atan2(dy, dx)
        turns = abs(_wrap(heading - a_yaw)) + abs(_wrap(b_yaw - heading))
        return d / s.max_speed_mps + turns / s.max_yaw_rate_radps

    def _pairs_s(self, xy: np.ndarray, yaw: np.ndarray) -> np.ndarray:
        """Return the (N, N) straight-line travel times between poses (``_pair_s`` for every pair)."""
        s = self.settings
        d = xy[None, :, :] - xy[:, None, :]
        dist = np.hypot(d[..., 0], d[..., 1])
        heading = np.arctan2(d[..., 1], d[..., 0])
        turns = np.abs(_wrap_np(heading - yaw[:, None])) + np.abs(_wrap_np(yaw[None, :] - heading))
        still = np.abs(_wrap_np(yaw[None, :] - yaw[:, None]))
        return np.where(dist < 1e-9, still / s.max_yaw_rate_radps,
                        dist / s.max_speed_mps + turns / s.max_yaw_rate_radps)

    def _index_of(self, goal: np.ndarray) -> int | None:
        """Return the index of the plan's goal at ``goal``, None if it has none there."""
        g = self.plan.goals
        if len(g) == 0:
            return None
        d = np.hypot(g[:, 0] - goal[0], g[:, 1] - goal[1])
        k = int(np.argmin(d))
        return k if d[k] < SAME_GOAL_M else None


def _best_reachable_per_cluster(vps: Viewpoints, reach: np.ndarray) -> np.ndarray:
    """Return the index of the highest-gain reachable viewpoint of each cluster that has one (the first
    such on ties), in cluster order."""
    idx = np.flatnonzero(reach)
    if len(idx) == 0:
        return np.zeros(0, dtype=np.int64)
    order = idx[np.lexsort((idx, -vps.gain[idx], vps.cluster[idx]))]
    first = np.ones(len(order), dtype=bool)
    first[1:] = vps.cluster[order[1:]] != vps.cluster[order[:-1]]
    return order[first].astype(np.int64)


def _stale_clusters(vps: Viewpoints, clusters: np.ndarray) -> np.ndarray:
    """Return those of ``clusters`` with a viewpoint whose gain is a stale bound."""
    if vps.fresh is None:
        return np.zeros(0, dtype=np.int64)
    return np.unique(vps.cluster[np.isin(vps.cluster, clusters) & ~vps.fresh])


def _coarse_free(free: np.ndarray, origin_xy, resolution_m: float):
    """Return (free, origin, resolution) coarsened by COST_GRID_FACTOR: a coarse cell is free when any of
    its fine cells is."""
    f = COST_GRID_FACTOR
    nx, ny = free.shape
    px, py = (-nx) % f, (-ny) % f
    padded = np.pad(free, ((0, px), (0, py)), constant_values=False)
    coarse = padded.reshape(padded.shape[0] // f, f, padded.shape[1] // f, f).any(axis=(1, 3))
    return coarse, (float(origin_xy[0]), float(origin_xy[1])), resolution_m * f


def _wrap_np(a: np.ndarray) -> np.ndarray:
    """Return the angles wrapped to [-pi, pi)."""
    return (a + np.pi) % (2.0 * np.pi) - np.pi


def _wrap(a: float) -> float:
    """Return the angle wrapped to [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi
