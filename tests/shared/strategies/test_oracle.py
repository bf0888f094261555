"""oracle: the set cover, taut paths, the en-route pruning, the fleet split, yawed viewpoints and the turn to
them, determinism; on hand-made fake worlds (a WorldKnowledge whose frames see a flat wedge, no occlusion),
and one small real world through the simulator's truth."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from shared.evaluation import ExplorableVolume
from shared.geometry import Pose2D
from shared.knowledge import WorldKnowledge
from shared.routing.ortools_routing import RoutingSolver
from shared.strategies.base import ExplorationContext
from shared.strategies.oracle import (
    FloorRoads,
    Oracle,
    OraclePlanner,
    OracleSettings,
    OracleSolver,
    ViewSets,
    grid_graph,
)
from shared.world import parse_world

CELL_M = 0.05


class WedgeKnowledge(WorldKnowledge):
    """A fake truth: an open floor of ``size_m`` with voxels (one layer) only where ``targets`` says; a frame
    sees the voxels within ``range_m`` and ``hfov_deg`` of the pose (nothing occludes)."""

    floor_cell_m = CELL_M
    sensor = None  # type: ignore[assignment]

    def __init__(self, size_m, targets, starts, range_m=1.0, hfov_deg=60.0, res_m=0.1) -> None:
        self.res_m, self.range_m, self.half_fov = res_m, range_m, math.radians(hfov_deg) / 2
        nx, ny = round(size_m[0] / res_m), round(size_m[1] / res_m)
        cx, cy = np.meshgrid((np.arange(nx) + 0.5) * res_m, (np.arange(ny) + 0.5) * res_m, indexing="ij")
        self.centres = np.column_stack([cx.ravel(), cy.ravel()])
        mask = targets(cx, cy)[:, :, None]
        self.vol = ExplorableVolume((0, 0, 0), mask, res_m)
        self.free = np.ones((round(size_m[0] / CELL_M), round(size_m[1] / CELL_M)), dtype=bool)
        self.starts = np.asarray(starts, dtype=float)
        self.memos: dict = {}

    def explorable_volume(self):
        return self.vol

    def reachable_floor(self, clearance_m):
        return self.free, np.zeros(2)

    def raycaster(self):
        raise AssertionError("the fake sees without rays")

    def memo(self, key, compute):
        if key not in self.memos:
            self.memos[key] = compute()
        return self.memos[key]

    def fleet_starts(self):
        return self.starts

    def observed(self, poses):
        rows = []
        flat_mask = self.vol.mask.reshape(-1)
        for x, y, yaw in np.asarray(poses, dtype=float).reshape(-1, 3):
            d = self.centres - (x, y)
            near = np.hypot(d[:, 0], d[:, 1]) <= self.range_m
            off = (np.arctan2(d[:, 1], d[:, 0]) - yaw + np.pi) % (2 * np.pi) - np.pi
            ahead = np.abs(off) <= self.half_fov
            rows.append(np.flatnonzero(near & ahead & flat_mask))
        v = ViewSets.of(rows)
        return v.indptr, v.indices


SETTINGS = OracleSettings(
    spacing_m=0.5, headings=8, min_gain_voxels=3, solver_time_s=0.2, max_rounds=4, min_rate_m3ps=0.0
)


def corridor(starts, length_m=6.0) -> WedgeKnowledge:
    """A 6 x 1 m strip whose walls' foot (voxels along both long sides) must be seen."""
    return WedgeKnowledge(
        (length_m, 1.0), lambda x, y: (y < 0.15) | (y > 0.85), starts, range_m=1.2, hfov_deg=90.0
    )


def test_insertion_stops_where_a_viewpoint_adds_too_little_per_second() -> None:
    """Beyond the start scan's reach, a patch near the start and two voxels at the far end of the strip:
    with no rate limit the plan goes for both; with 0.3 voxels per second (0.0003 m³/s) the far two are not
    worth the 13 s detour, and the plan stops short of them."""
    def targets(x, y):
        return ((x > 1.5) & (x < 2.0) & ((y < 0.15) | (y > 0.85))) | ((x > 5.6) & (x < 5.8) & (y < 0.15))

    def plan(rate: float):
        k = WedgeKnowledge((6.0, 1.0), targets, [(0.3, 0.5, 0.0)], range_m=1.2, hfov_deg=90.0)
        settings = OracleSettings(**{**SETTINGS.__dict__, "min_gain_voxels": 1, "min_rate_m3ps": rate})
        return k, OraclePlanner(k, k.fleet_starts(), settings).plan()

    k, full = plan(0.0)
    assert full.seen_voxels == k.vol.count
    k, cut = plan(0.0003)
    assert k.vol.count - 2 <= cut.seen_voxels < k.vol.count
    assert cut.makespan_s < full.makespan_s - 5.0


def test_taut_paths_go_round_walls_in_straight_legs() -> None:
    """An open floor gives one straight leg; a wall across it gives a detour round its end."""
    free = np.ones((40, 40), dtype=bool)
    roads = FloorRoads(free, np.zeros(2), CELL_M, SETTINGS)
    assert len(roads.corners((2, 2), (37, 30))) == 2
    straight = roads.hop(np.array([0.1, 0.1, 0.0]), np.array([1.5, 0.1, 0.0]))
    assert straight.time_s == pytest.approx(1.4 / SETTINGS.speed_mps + SETTINGS.stop_s)
    turn = roads.hop(np.array([0.1, 0.1, 0.0]), np.array([0.1, 0.1, math.pi / 2])).time_s
    assert turn == pytest.approx(math.pi / 2 / SETTINGS.yaw_rate_radps + 2 * SETTINGS.stop_s)
    free[20, :35] = False
    roads = FloorRoads(free, np.zeros(2), CELL_M, SETTINGS)
    path = roads.corners((2, 2), (37, 2))
    assert len(path) >= 3 and path[:, 1].max() > 35 * CELL_M
    assert grid_graph(free, CELL_M).shape == (40 * 40, 40 * 40)


def test_a_viewpoint_seen_on_the_way_is_dropped() -> None:
    """Of a route start -> A (half-way, facing on) -> B (the far end), A sees nothing the way to B does not
    see too: pruning drops A and keeps B."""
    k = corridor([(0.3, 0.5, 0.0)])
    p = OraclePlanner(k, k.fleet_starts(), SETTINGS)
    a = int(np.argmin(np.hypot(*(p.cand[:, :2] - (3.0, 0.5)).T) + np.abs(p.cand[:, 2])))
    b = int(np.argmin(np.hypot(*(p.cand[:, :2] - (5.7, 0.5)).T) + np.abs(p.cand[:, 2])))
    routes = [[a, b]]
    counts = p.counts_of(routes)
    p.prune(routes, counts)
    assert routes == [[b]]
    assert np.array_equal(counts, p.counts_of(routes))


def test_the_plan_covers_a_corridor_and_counts_the_way() -> None:
    """One robot: the plan sees ≥ 99 % of the strip, with fewer viewpoints than frames along the way."""
    k = corridor([(0.3, 0.5, 0.0)])
    p = OraclePlanner(k, k.fleet_starts(), SETTINGS)
    plan = p.plan()
    assert plan.seen_voxels >= 0.99 * k.vol.count
    assert 1 <= len(plan.routes[0]) <= 4  # driving down the strip sees its sides; few stops are needed
    assert plan.makespan_s < 2 * 6.0 / SETTINGS.speed_mps


def test_two_robots_split_the_viewpoints_into_disjoint_routes() -> None:
    """Robots at both ends of the strip each take a route of their own; together they cover it, and the
    makespan is below one robot's time."""
    k2 = corridor([(0.3, 0.5, 0.0), (5.7, 0.5, math.pi)])
    plan2 = OraclePlanner(k2, k2.fleet_starts(), SETTINGS).plan()
    assert all(plan2.routes) and not set(plan2.routes[0]) & set(plan2.routes[1])
    assert plan2.seen_voxels >= 0.99 * k2.vol.count
    k1 = corridor([(0.3, 0.5, 0.0)])
    plan1 = OraclePlanner(k1, k1.fleet_starts(), SETTINGS).plan()
    assert plan2.makespan_s < 0.75 * plan1.makespan_s


def test_viewpoints_carry_the_yaw_that_sees_their_voxels() -> None:
    """A patch of voxels north of the start, out of the start scan's reach: the viewpoint that sees most of
    it faces it (north, within one heading step), and a plan's route ends up seeing it."""
    k = WedgeKnowledge((3.0, 3.0), lambda x, y: (y > 2.6) & (x > 1.2) & (x < 1.8), [(1.5, 0.3, 0.0)],
                       range_m=1.0, hfov_deg=60.0)
    k.free[:, round(2.3 / CELL_M) :] = False  # the robot cannot stand on the patch: it must look at it
    p = OraclePlanner(k, k.fleet_starts(), SETTINGS)
    first = max(range(len(p.views)), key=lambda v: np.count_nonzero(~p.pre[p.views.row(v)]))
    off = (p.cand[first, 2] - math.pi / 2 + math.pi) % (2 * math.pi) - math.pi
    assert abs(off) <= 2 * math.pi / 8 + 1e-9
    assert p.plan().seen_voxels >= 0.99 * k.vol.count


def test_the_plan_is_the_same_every_time() -> None:
    k = corridor([(0.3, 0.5, 0.0), (5.7, 0.5, math.pi)])
    a = OraclePlanner(k, k.fleet_starts(), SETTINGS)
    b = OraclePlanner(k, k.fleet_starts(), SETTINGS)
    assert np.array_equal(a.table(a.plan()), b.table(b.plan()))


def _ctx(x: float, y: float, yaw: float) -> ExplorationContext:
    return ExplorationContext(None, Pose2D(x, y, yaw), None, None, 0.0, np.random.default_rng(0))


def test_each_robot_follows_its_own_route_and_turns_to_each_yaw() -> None:
    """Robot 2 of two gets its own rows of the joint plan, in its own frame; at a viewpoint it is sent a
    short goal in the viewpoint's yaw unless it faces that way already."""
    k = corridor([(0.3, 0.5, 0.0), (5.7, 0.5, math.pi)])
    o1 = Oracle(SETTINGS, knowledge=k, initial_pose_world=(0.3, 0.5, 0.0))
    o2 = Oracle(SETTINGS, knowledge=k, initial_pose_world=(5.7, 0.5, math.pi))
    table = o1.cached_plan()
    assert np.array_equal(table, o2.cached_plan())
    mine = table[table[:, 0] == 1, 1:]
    assert np.allclose(o2.route(), mine)
    x, y, yaw = mine[0]
    local = Pose2D(5.7, 0.5, math.pi).inverse()
    goal = o2.candidates(_ctx(0.0, 0.0, 0.0))[0]
    assert goal[:2] == pytest.approx(local.transform_point(x, y))
    o2.on_finished(goal, None)
    yaw_local = yaw - math.pi
    turned = o2.candidates(_ctx(goal[0], goal[1], yaw_local + math.pi / 2))[0]
    ahead = np.array([math.cos(yaw_local), math.sin(yaw_local)]) * SETTINGS.face_m
    assert turned[:2] == pytest.approx(goal[:2] + ahead)
    o2.on_finished(turned, None)
    assert o2.next_index == 1
    # Facing the yaw already: no turn goal, straight on to the next viewpoint (or done).
    o2.next_index, o2.facing = 0, True
    nxt = o2.candidates(_ctx(goal[0], goal[1], yaw_local))
    assert o2.next_index == 1 and (len(nxt) == 0 or not np.allclose(nxt[0, :2], turned[:2]))


def test_oracle_refuses_to_run_without_the_truth_or_off_the_fleets_starts() -> None:
    with pytest.raises(ValueError, match="ground truth"):
        Oracle()
    k = corridor([(0.3, 0.5, 0.0)])
    with pytest.raises(ValueError, match="none of the fleet's starts"):
        Oracle(SETTINGS, knowledge=k, initial_pose_world=(2.0, 0.5, 0.0)).route()


SMALL_WORLD = """\
format: octofleet-world/1
name: oracle-small
arena: {min: [-1.5, -1.5], max: [1.5, 1.5]}
evaluation: {min: [-1.4, -1.4, 0.0], max: [1.4, 1.4, 0.5]}
obstacles:
  - {shape: box, center: [0.3, 0.2, 0.3], size: [0.5, 0.7, 0.6]}
starts:
  - [-1.0, -1.0, 0]
  - [1.0, 1.0, 180]
"""


def test_a_real_worlds_plan_sees_its_explorable_volume(monkeypatch, tmp_path) -> None:
    """Through the simulator's truth (real sensor, ray casting, the fleet's starts): a two-robot plan, its
    ways included, sees ≥ 99 % of the small world's explorable volume when no rate limit cuts the tail."""
    monkeypatch.setenv("OCTOFLEET_CACHE", str(tmp_path))
    from sim.world_knowledge import TrueWorldKnowledge

    world = parse_world(SMALL_WORLD, "<test>")
    settings = OracleSettings(spacing_m=0.5, solver_time_s=0.2, min_rate_m3ps=0.0)
    k = TrueWorldKnowledge(world, robots=2)
    assert np.allclose(k.fleet_starts(), [(-1.0, -1.0, 0.0), (1.0, 1.0, math.pi)])
    plan = OraclePlanner(k, k.fleet_starts(), settings).plan()
    assert plan.seen_voxels >= 0.99 * k.explorable_volume().count
    assert len(plan.routes) == 2


def pocket_and_hall() -> WedgeKnowledge:
    """An 8 x 1 m strip, the robot at x = 2 m: a pocket of 5 voxels (3 % of them) 1.9 m behind it, the
    hall's walls (140 voxels) from 2.5 m ahead to the far end. The least-makespan tour takes the pocket
    first, so it reaches 95 % only at the far end of the hall."""
    return WedgeKnowledge(
        (8.0, 1.0),
        lambda x, y: ((x < 0.1) & (y < 0.5)) | ((x > 4.5) & ((y < 0.25) | (y > 0.75))),
        [(2.0, 0.5, 0.0)],
        range_m=1.2,
        hfov_deg=90.0,
    )


def test_the_staged_plan_sees_the_hall_first_and_sooner() -> None:
    """Staged at 96 % (the hall alone): its first viewpoints are ahead, and it reaches 95 % sooner than
    the one-stage plan, which goes back for the pocket first; both see the whole strip."""
    k = pocket_and_hall()
    p = OraclePlanner(k, k.fleet_starts(), SETTINGS)
    one, staged = p.one_stage(), p.staged(0.96)
    assert p_first_x(p, one) < 2.0  # the pocket first
    assert p_first_x(p, staged) > 2.0  # the hall first
    assert p.time_to(staged.routes, 0.95) < p.time_to(one.routes, 0.95)
    assert min(one.seen_voxels, staged.seen_voxels) >= 0.99 * k.vol.count
    assert p.time_to(one.routes, 1.01) == math.inf


def test_the_staged_plan_is_kept_only_within_its_makespan_slack() -> None:
    """The staged plan drives the strip twice: kept with a slack of 100 % (it is sooner to 95 %), refused
    with 10 % (too long), and off at share 0 (the default)."""
    k = pocket_and_hall()
    base = dict(spacing_m=0.5, headings=8, min_gain_voxels=3, solver_time_s=0.2, min_rate_m3ps=0.0)
    ps = [
        OraclePlanner(k, k.fleet_starts(), OracleSettings(**base, staged_share=0.96, staged_slack=slack))
        for slack in (1.0, 0.1)
    ]
    one = OraclePlanner(k, k.fleet_starts(), OracleSettings(**base, staged_share=0.0)).plan()
    loose, tight = (p.plan() for p in ps)
    assert loose.makespan_s > 1.1 * one.makespan_s
    assert p_first_x(ps[0], loose) > 2.0 and p_first_x(ps[1], tight) < 2.0
    assert tight.routes == one.routes


def p_first_x(p: OraclePlanner, plan) -> float:
    """Return the x (m) of the plan's first viewpoint."""
    return float(p.cand[plan.routes[0][0], 0])


def _routing_instance(robots: int = 2, viewpoints: int = 12, seed: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """Return (start cost (R, V), cost (V, V)) in s: seeded points, 10 m square, 0.5 m/s, past exact sizes."""
    rng = np.random.default_rng(seed)
    xy = rng.uniform(0.0, 10.0, size=(viewpoints, 2))
    cost = np.hypot(*(xy[:, None, :] - xy[None, :, :]).transpose(2, 0, 1)) / 0.5
    starts = rng.uniform(0.0, 10.0, size=(robots, 2))
    return np.hypot(*(starts[:, None, :] - xy[None, :, :]).transpose(2, 0, 1)) / 0.5, cost


@pytest.mark.parametrize("robots", [1, 2, 3])
def test_both_solvers_keep_the_shorter_makespan_and_the_search_is_repeatable(robots, monkeypatch) -> None:
    """With solver "both" the oracle asks OR-Tools and the compiled search and keeps the shorter makespan;
    the search's routes are the same on every call."""
    import shared.strategies.oracle as oracle_module

    k = corridor([(0.3, 0.5, 0.0)])
    start_cost, cost = _routing_instance(robots)
    asked = []
    solve = oracle_module.min_makespan_routes

    def recorded(*args, **kwargs):
        asked.append((args[2].solver, solve(*args, **kwargs)))
        return asked[-1][1]

    monkeypatch.setattr(oracle_module, "min_makespan_routes", recorded)
    both = OraclePlanner(k, k.fleet_starts(), replace(SETTINGS, solver=OracleSolver.BOTH.value))
    asked.clear()
    got = both._least_makespan(start_cost, cost)
    assert {v for v, _ in asked} == {RoutingSolver.ORTOOLS, RoutingSolver.SEARCH} and len(asked) == 2
    assert got.makespan_s == min(r.makespan_s for _, r in asked)
    assert sorted(v for r in got.routes for v in r) == list(range(cost.shape[0]))
    search = OraclePlanner(k, k.fleet_starts(), replace(SETTINGS, solver=OracleSolver.SEARCH.value))
    asked.clear()
    first, again = search._least_makespan(start_cost, cost), search._least_makespan(start_cost, cost)
    assert [v for v, _ in asked] == [RoutingSolver.SEARCH] * 2 and first.routes == again.routes


def test_an_unknown_solver_is_refused() -> None:
    with pytest.raises(ValueError, match="solver"):
        OracleSettings(solver="lkh")
