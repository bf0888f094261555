"""The ``routing`` coordinator: min-makespan assignment against brute force, hysteresis, re-solve on a
robot joining or dropping, yaws, and the widened interface leaving the other coordinators alone."""

from __future__ import annotations

import itertools
import math
import time

import numpy as np
import pytest

from shared.coordination.coordinator import Assignment, CoordinationContext, GoalSource, make_coordinator
from shared.coordination.routing_coordinator import RoutingCoordinator, RoutingCoordinatorSettings, _Kept
from shared.geometry import Aabb, Pose2D
from shared.merging import CloudFrame
from shared.messages import GoalsMsg
from shared.planning.path_costs import GridTravelTimes
from shared.routing import ortools_routing
from shared.server.server_core import ServerConfig, ServerCore

SPEED_MPS = 0.5


def euclid_times(from_xy, from_yaw, to_xy, to_yaw):
    """Straight-line travel times without turns (a stand-in for the server's grid)."""
    d = to_xy[None, :, :2] - from_xy[:, None, :2]
    return np.hypot(d[..., 0], d[..., 1]) / SPEED_MPS


def brute_force_makespan(robots_xy: np.ndarray, goals_xy: np.ndarray) -> float:
    """Return the least makespan over every split of the goals and every visiting order."""
    start = euclid_times(robots_xy, None, goals_xy, None)
    cost = euclid_times(goals_xy, None, goals_xy, None)
    best = math.inf
    for owner in itertools.product(range(len(robots_xy)), repeat=len(goals_xy)):
        worst = 0.0
        for r in range(len(robots_xy)):
            mine = [v for v, o in enumerate(owner) if o == r]
            if not mine:
                continue
            worst = max(
                worst,
                min(
                    start[r, p[0]] + sum(cost[a, b] for a, b in itertools.pairwise(p))
                    for p in itertools.permutations(mine)
                ),
            )
            if worst >= best:
                break
        best = min(best, worst)
    return best


@pytest.mark.parametrize("seed", range(3))
def test_makespan_matches_brute_force_for_3_robots_and_6_viewpoints(seed):
    # Six viewpoints are within the shared solver's exact range (its guided local search missed the optimum
    # on such instances: docs/results/routing/FINDINGS.md), so this checks the coordinator end to end.
    assert ortools_routing.EXACT_VRP_MAX_VIEWPOINTS >= 6
    rng = np.random.default_rng(seed)
    robots_xy = rng.uniform(-4, 4, (3, 2))
    goals = np.column_stack([rng.uniform(-4, 4, (6, 2)), np.full(6, 0.3)])
    # Every viewpoint routed, however near another (seeds 0 and 2 have pairs 0.41 and 0.30 m apart): this
    # checks the solve; the separation of goals is checked below.
    coord = RoutingCoordinator(RoutingCoordinatorSettings(min_goal_separation_m=0.0))
    robots = {f"r{i}": tuple(p) for i, p in enumerate(robots_xy)}
    out = coord.plan(goals, robots, CoordinationContext(travel_times=euclid_times))
    assert coord.last_routes is not None
    assert sorted(v for route in coord.last_routes.routes for v in route) == list(range(6))
    assert coord.last_routes.makespan_s == pytest.approx(
        brute_force_makespan(robots_xy, goals[:, :2]), rel=1e-6
    )
    for r, name in enumerate(sorted(robots)):  # each robot's goal is the first stop of its route
        route = coord.last_routes.routes[r]
        want = None if not route else goals[coord.last_nodes[route[0]]]
        assert (out.goals[name] is None) == (want is None)
        if want is not None:
            np.testing.assert_array_equal(out.goals[name], want)


def test_of_viewpoints_nearer_than_the_goal_separation_only_the_best_is_routed():
    # Two clusters seen from one spot (0.2 m apart), the second better; a third viewpoint far off.
    goals = np.array([[2.0, 0.0, 0.3], [2.2, 0.0, 0.3], [-3.0, 0.0, 0.3]])
    ctx = CoordinationContext(travel_times=euclid_times, goal_gain=np.array([100.0, 200.0, 50.0]))
    out = RoutingCoordinator().plan(goals, {"r1": (0.0, 0.0), "r2": (0.5, 0.0)}, ctx)
    chosen = [tuple(g) for g in out.goals.values() if g is not None]
    assert (2.0, 0.0, 0.3) not in chosen and (2.2, 0.0, 0.3) in chosen and len(chosen) == 2
    pair = CoordinationContext(travel_times=euclid_times, goal_gain=np.array([100.0, 200.0]))
    beside = {"r1": (1.9, 0.0), "r2": (2.3, 0.0)}
    apart = RoutingCoordinator().plan(goals[:2], beside, pair).goals
    assert [tuple(g) for g in apart.values() if g is not None] == [(2.2, 0.0, 0.3)]
    both = RoutingCoordinator(RoutingCoordinatorSettings(min_goal_separation_m=0.0))  # the test can fail
    assert all(g is not None for g in both.plan(goals[:2], beside, pair).goals.values())


def test_a_goal_two_robots_kept_goes_to_the_nearer_one_and_the_other_gets_another():
    goals = np.array([[2.0, 0.0, 0.3], [-3.0, 0.0, 0.3]])
    coord = RoutingCoordinator()
    ctx = CoordinationContext(travel_times=euclid_times, now_s=0.0)
    robots = {"r1": (1.0, 0.0), "r2": (3.0, 0.0)}
    coord.plan(goals, robots, ctx)
    # Both robots' goals sit by the first viewpoint now (as after two solves that saw it move).
    coord.current = {n: _Kept(np.array([x, 0.0, 0.3]), None) for n, x in (("r1", 2.1), ("r2", 2.3))}
    ctx.now_s = 5.0
    out = coord.plan(goals, robots, ctx)
    assert tuple(out.goals["r1"]) == (2.0, 0.0, 0.3)  # 0.1 m from its goal, against r2's 0.3 m
    assert out.goals["r2"] is None or tuple(out.goals["r2"]) == (-3.0, 0.0, 0.3)


def test_two_equal_goals_do_not_flap():
    goals = np.array([[2.0, 0.0, 0.3], [-2.0, 0.0, 0.3]])
    ctx = CoordinationContext(travel_times=euclid_times)
    coord = RoutingCoordinator()
    picks = []
    for step in range(12):  # the robot wobbles about the middle: either goal is the nearer in turn
        ctx.now_s = float(step)
        wobble = 0.05 if step % 2 else -0.05
        picks.append(tuple(coord.plan(goals, {"r1": (wobble, 0.0)}, ctx).goals["r1"]))
    assert len(set(picks)) == 1
    # Without hysteresis the same wobble flips the goal: the test can fail.
    loose = RoutingCoordinator(RoutingCoordinatorSettings(keep_fraction=0.0, keep_s=0.0))
    flips = set()
    for step in range(12):
        ctx.now_s = float(step)
        wobble = 0.05 if step % 2 else -0.05
        flips.add(tuple(loose.plan(goals, {"r1": (wobble, 0.0)}, ctx).goals["r1"]))
    assert len(flips) == 2


def test_a_robot_joining_or_dropping_triggers_a_solve_at_once():
    goals = np.array([[3.0, 0.0, 0.3], [-3.0, 0.0, 0.3], [0.0, 3.0, 0.3]])
    coord = RoutingCoordinator(RoutingCoordinatorSettings(solve_period_s=10.0))
    ctx = CoordinationContext(travel_times=euclid_times, now_s=0.0)
    coord.plan(goals, {"r1": (0.0, 0.0)}, ctx)
    assert coord.solves == 1
    ctx.now_s = 0.5
    coord.plan(goals, {"r1": (0.1, 0.0)}, ctx)
    assert coord.solves == 1  # not due yet: the goal is kept
    ctx.now_s = 0.6
    out = coord.plan(goals, {"r1": (0.1, 0.0), "r2": (-2.5, 0.0)}, ctx)
    assert coord.solves == 2
    assert out.goals["r2"] is not None
    ctx.now_s = 0.7
    out = coord.plan(goals, {"r2": (-2.5, 0.0)}, ctx)
    assert coord.solves == 3
    assert set(out.goals) == {"r2"}


def test_a_goal_that_vanished_triggers_a_solve():
    goals = np.array([[3.0, 0.0, 0.3], [-3.0, 0.0, 0.3]])
    coord = RoutingCoordinator(RoutingCoordinatorSettings(solve_period_s=10.0))
    ctx = CoordinationContext(travel_times=euclid_times, now_s=0.0)
    first = coord.plan(goals, {"r1": (1.0, 0.0)}, ctx).goals["r1"]
    np.testing.assert_array_equal(first, goals[0])
    ctx.now_s = 1.0
    out = coord.plan(goals[1:], {"r1": (2.9, 0.0)}, ctx)  # goal 0 was seen
    assert coord.solves == 2
    np.testing.assert_array_equal(out.goals["r1"], goals[1])


def test_one_viewpoint_per_cluster_with_its_yaw():
    goals = np.array([[2.0, 0.0, 0.3], [2.2, 0.3, 0.3], [-2.0, 0.0, 0.3]])
    ctx = CoordinationContext(
        travel_times=euclid_times,
        goal_yaw_rad=np.array([0.1, 0.2, 0.3]),
        goal_gain=np.array([10, 50, 5]),
        goal_cluster=np.array([0, 0, 1]),
        robot_yaw_rad={"r1": 0.0, "r2": math.pi},
    )
    coord = RoutingCoordinator()
    out = coord.plan(goals, {"r1": (1.0, 0.0), "r2": (-1.0, 0.0)}, ctx)
    assert sorted(coord.last_nodes.tolist()) == [1, 2]  # cluster 0 is represented by its best viewpoint
    np.testing.assert_array_equal(out.goals["r1"], goals[1])
    np.testing.assert_array_equal(out.goals["r2"], goals[2])
    assert out.yaw_rad == {"r1": 0.2, "r2": 0.3}


def test_grid_costs_route_around_a_wall():
    # A wall just ahead of the robot, open only at its far end: the goal behind it is near in a straight
    # line but far by path, so the route visits the other goal first.
    res = 0.1
    free = np.ones((80, 40), dtype=bool)
    free[45, 0:35] = False
    times = GridTravelTimes(free, res, (0.0, 0.0), SPEED_MPS, 1.0)
    goals = np.array([[5.0, 0.5, 0.3], [1.0, 0.5, 0.3]])
    robots = {"r1": (4.0, 0.5)}
    straight = RoutingCoordinator().assign(goals, robots)
    routed = RoutingCoordinator().plan(goals, robots, CoordinationContext(travel_times=times))
    np.testing.assert_array_equal(straight["r1"], goals[0])
    np.testing.assert_array_equal(routed.goals["r1"], goals[1])


def test_routing_solve_for_8_robots_is_fast():
    rng = np.random.default_rng(5)
    goals = np.column_stack([rng.uniform(-9, 9, (30, 2)), np.full(30, 0.3)])
    robots = {f"r{i}": tuple(p) for i, p in enumerate(rng.uniform(-9, 9, (8, 2)))}
    coord = RoutingCoordinator()
    coord.plan(goals, robots, CoordinationContext(travel_times=euclid_times))
    t0 = time.perf_counter()
    coord.plan(
        goals,
        {n: (x + 0.3, y) for n, (x, y) in robots.items()},
        CoordinationContext(travel_times=euclid_times, now_s=1.0),
    )
    assert coord.solves == 2
    assert time.perf_counter() - t0 < 0.5  # budget 0.05 s; generous for a loaded CI machine


def test_other_coordinators_keep_their_interface():
    goals = np.array([[2.0, 0.0, 0.3], [-2.0, 0.0, 0.3]])
    robots = {"r1": (1.0, 0.0), "r2": (-1.0, 0.0)}
    for name in ("voronoi", "burgard"):
        c = make_coordinator(name)
        assert c.goal_source is GoalSource.CLUSTERS and not c.uses_context
        planned = c.plan(goals, robots, CoordinationContext())
        assert isinstance(planned, Assignment) and planned.yaw_rad == {}
        fresh = make_coordinator(name).assign(goals, robots)
        assert {n: tuple(g) for n, g in planned.goals.items()} == {n: tuple(g) for n, g in fresh.items()}
    assert make_coordinator("routing").goal_source is GoalSource.VIEWPOINTS


def _server_with_a_hole(coordinator_name: str, **config):
    """A 4 x 4 m area known free but for an unknown corner (x > 1, y > 1), robots r1 and r2 in it;
    ``config``: more ServerConfig fields."""
    res = 0.05
    server = ServerCore(
        ServerConfig(area_fleet=Aabb((-2.0, -2.0, 0.0), (2.0, 2.0, 0.5)), root_robot="r1", **config),
        make_coordinator(coordinator_name),
    )
    starts = {"r1": Pose2D(-1.0, -1.0, 0.0), "r2": Pose2D(-1.0, 1.0, 0.5)}
    for n, p in starts.items():
        server.on_state(n, p, Pose2D(), 0.0)
    seq = 0
    for y in (np.arange(-44, 44) + 0.5) * res:
        for z in (np.arange(0, 11) + 0.5) * res:
            seq += 1
            end_x = 1.0 if y > 1.0 else 2.3
            ends = np.array([[end_x + 1.0, y - 1.0, z]])  # r1's own frame: the fleet frame moved by (-1, -1)
            server.on_cloud(
                CloudFrame("r1", seq, 0.0, np.array([-1.3, y + 1.0, z]), np.zeros((0, 3)), ends, Pose2D())
            )
    return server, starts


def test_the_server_routes_viewpoints_with_yaws():
    server, starts = _server_with_a_hole("routing")
    out = server.cycle(1.0)
    assert out is not None and out.candidates > 0 and not out.done
    assert server.goal_source is GoalSource.VIEWPOINTS
    given = [n for n, g in out.goals.items() if g is not None]
    assert given and set(out.yaws) == set(given)
    vp = server.merged_planning.viewpoints
    for n in given:  # each goal is a viewpoint (root frame = r1's frame) and its yaw that viewpoint's
        root = starts["r1"].inverse().compose(starts[n])
        g = root.transform_point(out.goals[n][0], out.goals[n][1])
        k = int(np.argmin(np.hypot(vp.xyz[:, 0] - g[0], vp.xyz[:, 1] - g[1])))
        assert np.hypot(vp.xyz[k, 0] - g[0], vp.xyz[k, 1] - g[1]) < 1e-6
        assert math.isclose(
            math.remainder(out.yaws[n] + root.yaw - vp.yaw_rad[k], 2 * math.pi), 0.0, abs_tol=1e-9
        )
    msg = GoalsMsg(1, 1.0, out.goals, out.manual, out.done, goal_yaw_rad=out.yaws or None)
    assert GoalsMsg.decode(msg.encode()).goal_yaw_rad == out.yaws


def test_the_server_keeps_clusters_and_no_yaws_for_voronoi():
    server, _ = _server_with_a_hole("voronoi")
    out = server.cycle(1.0)
    assert server.goal_source is GoalSource.CLUSTERS
    assert out.yaws == {}
    # the merged-map planning serves only the done check there (ServerConfig.done_check_min_gain_voxels)
    thesis_rule, _ = _server_with_a_hole("voronoi", done_check_min_gain_voxels=None)
    assert thesis_rule.merged_planning is None


def test_a_reached_goal_is_released_then_reported_if_it_stays():
    goals = np.array([[2.0, 0.0, 0.3], [-3.0, 0.0, 0.3]])
    yaws = np.array([0.5, 0.0])
    coord = RoutingCoordinator()
    ctx = CoordinationContext(travel_times=euclid_times, goal_yaw_rad=yaws, robot_yaw_rad={"r1": 0.0})
    np.testing.assert_array_equal(coord.plan(goals, {"r1": (1.0, 0.0)}, ctx).goals["r1"], goals[0])
    ctx.now_s, ctx.robot_yaw_rad = 0.5, {"r1": 0.0}  # at the goal, not yet turned to its yaw: kept
    np.testing.assert_array_equal(coord.plan(goals, {"r1": (2.0, 0.0)}, ctx).goals["r1"], goals[0])
    ctx.now_s, ctx.robot_yaw_rad = 1.0, {"r1": 0.45}  # turned: reached, the next goal at once
    out = coord.plan(goals, {"r1": (2.0, 0.0)}, ctx)
    np.testing.assert_array_equal(out.goals["r1"], goals[1])
    assert out.observed == []
    ctx.now_s = 3.5  # still offered after observe_s: seen from up close and unexplorable
    out = coord.plan(goals, {"r1": (1.0, 0.0)}, ctx)
    assert len(out.observed) == 1
    np.testing.assert_array_equal(out.observed[0], goals[0])


def test_a_robot_the_makespan_leaves_idle_takes_the_last_stop_it_reaches_first():
    """Robot 0 is far from everything, so the makespan is its 10 s trip; robot 1 could take every other
    stop within that (the least total travel even prefers it) and robot 2 would wait. Robot 2 takes the
    last stop of robot 1's route, which it reaches sooner; no route ends later than the makespan."""
    from shared.coordination.routing_coordinator import give_idle_robots_tails
    from shared.routing.ortools_routing import Routes, route_costs

    start = np.array([[10.0, 20.0, 20.0], [20.0, 1.0, 2.0], [20.0, 5.0, 1.5]])  # robot x viewpoint (s)
    cost = np.array([[0.0, 20.0, 20.0], [20.0, 0.0, 1.0], [20.0, 1.0, 0.0]])
    routes = Routes([[0], [1, 2], []], route_costs([[0], [1, 2], []], start, cost))
    out, firsts = give_idle_robots_tails(routes, [0, 1, None], start, cost)
    assert out.routes == [[0], [1], [2]] and firsts == [0, 1, 2]
    assert out.makespan_s <= routes.makespan_s
    again, _ = give_idle_robots_tails(out, firsts, start, cost)
    assert again is out  # nobody idle: unchanged
    far = np.array([[10.0, 20.0, 20.0], [20.0, 1.0, 2.0], [20.0, 5.0, 9.0]])  # robot 2 arrives later
    held = Routes([[0], [1, 2], []], route_costs([[0], [1, 2], []], far, cost))
    kept, firsts = give_idle_robots_tails(held, [0, 1, None], far, cost)
    assert kept.routes == [[0], [1, 2], []] and firsts[2] is None


def test_the_solver_is_the_fixed_work_search_unless_ortools_is_asked():
    assert RoutingCoordinator().routing.solver is ortools_routing.RoutingSolver.SEARCH
    asked = RoutingCoordinator(RoutingCoordinatorSettings(solver="ortools"))
    assert asked.routing.solver is ortools_routing.RoutingSolver.ORTOOLS
    with pytest.raises(ValueError, match="solver"):
        RoutingCoordinatorSettings(solver="lkh")


def test_the_same_instance_gets_the_same_goals_on_every_solve():
    """The fleet's routes must not depend on the machine's load: two coordinators, one instance, past the
    exact sizes (30 viewpoints, 4 robots), the same goals."""
    rng = np.random.default_rng(8)
    goals = np.column_stack([rng.uniform(-9, 9, (30, 2)), np.full(30, 0.3)])
    robots = {f"r{i}": tuple(p) for i, p in enumerate(rng.uniform(-9, 9, (4, 2)))}
    plans = [RoutingCoordinator().plan(goals, robots, CoordinationContext(travel_times=euclid_times))
             for _ in range(2)]
    first, second = ({n: tuple(g) for n, g in p.goals.items()} for p in plans)
    assert first == second


def test_warm_up_runs_the_compiled_search_once_and_leaves_no_state(monkeypatch):
    """A server warms its solver before the first robot waits (a cold numba cache compiles for ~20 s)."""
    from shared.routing import makespan_search

    calls = []
    real = makespan_search.search_min_makespan_routes

    def recording(start_cost, cost, *args):
        calls.append(start_cost.shape)
        return real(start_cost, cost, *args)

    monkeypatch.setattr(makespan_search, "search_min_makespan_routes", recording)
    coordinator = RoutingCoordinator()
    coordinator.warm_up()
    assert len(calls) == 1 and calls[0][1] > ortools_routing.EXACT_VRP_MAX_VIEWPOINTS
    assert coordinator.solves == 0 and coordinator.last_routes is None and coordinator.current == {}
    RoutingCoordinator(RoutingCoordinatorSettings(solver="ortools")).warm_up()
    assert len(calls) == 1  # OR-Tools needs no compile


def test_warm_up_does_not_change_the_goals():
    rng = np.random.default_rng(8)
    goals = np.column_stack([rng.uniform(-9, 9, (30, 2)), np.full(30, 0.3)])
    robots = {f"r{i}": tuple(p) for i, p in enumerate(rng.uniform(-9, 9, (4, 2)))}
    cold, warm = RoutingCoordinator(), RoutingCoordinator()
    warm.warm_up()
    plans = [c.plan(goals, robots, CoordinationContext(travel_times=euclid_times)) for c in (cold, warm)]
    first, second = ({n: tuple(g) for n, g in p.goals.items()} for p in plans)
    assert first == second
