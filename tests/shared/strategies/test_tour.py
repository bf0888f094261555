"""The tour strategy: its TSP order against exhaustive search, goal keeping without flapping, and the
robot turning to a goal's yaw instead of scanning."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from shared.exploration.viewpoints import Viewpoints
from shared.geometry import Aabb, Pose2D, wrap_angle
from shared.robot.client_module import GoalSource
from shared.robot.goal_pursuit import ActiveGoal
from shared.robot.phase import Phase
from shared.robot.robot_system import RobotConfig, RobotSystem
from shared.routing.ortools_routing import open_path_cost
from shared.strategies import make_strategy
from shared.strategies.tour import GoalKeeper, Plan, Tour, TourSettings
from tests.shared.exploration.scan_world import scan

AREA = Aabb((-3.0, -3.0, 0.0), (3.0, 3.0, 0.5))


def _tour_on_open_floor(settings: TourSettings | None = None) -> Tour:
    tour = Tour(settings)
    free = np.ones((60, 60), dtype=bool)  # 6 x 6 m at 10 cm, nothing in the way
    tour.set_cost_grid(free, (-3.0, -3.0), 0.1)
    return tour


def _viewpoints(xy: np.ndarray, yaw: np.ndarray) -> Viewpoints:
    k = len(xy)
    xyz = np.column_stack([xy, np.full(k, 0.35)])
    return Viewpoints(xyz, yaw, np.full(k, 100, dtype=np.int64), np.arange(k, dtype=np.int64))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_tour_order_is_the_exhaustive_optimum_of_its_cost_matrix(seed):
    rng = np.random.default_rng(seed)
    k = 6
    xy = rng.uniform(-2.5, 2.5, (k, 2))
    yaw = rng.uniform(-math.pi, math.pi, k)
    tour = _tour_on_open_floor(TourSettings(refine_clusters=1, global_tour_clusters=0))
    vps = _viewpoints(xy, yaw)
    pose = Pose2D(-2.0, -2.0, 0.3)
    plan = tour._tour(vps, pose)
    t_robot = tour._times_from_robot(pose, xy, yaw)
    reps = np.argsort(t_robot, kind="stable")  # all six fit the tour
    cost = tour._tour_costs(vps, reps, t_robot)
    best = min(
        open_path_cost([0, *perm], cost) for perm in itertools.permutations(range(1, k + 1))
    )
    order = [int(np.flatnonzero(np.all(np.isclose(xy, g[:2]), axis=1))[0]) for g in plan.goals]
    node_of = {int(v): i + 1 for i, v in enumerate(reps)}
    assert sorted(order) == list(range(k))  # every cluster once
    assert open_path_cost([0] + [node_of[v] for v in order], cost) == pytest.approx(best, abs=1e-9)


def test_a_global_tour_sweeps_every_cluster_where_the_local_one_takes_the_six_best_by_rate():
    """Twelve clusters along a corridor, the far ones worth more: the local tour takes the six best by
    gain per second and leaves the small near ones for later; the global tour takes all twelve and visits
    them in one sweep from the robot, each on the way to the next."""
    xs = np.linspace(-2.4, 2.6, 12)
    xy = np.column_stack([xs, np.zeros(12)])
    vps = Viewpoints(np.column_stack([xy, np.full(12, 0.35)]), np.zeros(12),
                     np.linspace(60, 600, 12).astype(np.int64), np.arange(12, dtype=np.int64))
    pose = Pose2D(-2.8, 0.0, 0.0)
    local = _tour_on_open_floor(TourSettings(refine_clusters=1, global_tour_clusters=0))._tour(vps, pose)
    assert len(local.goals) == TourSettings().max_tour_clusters  # 6
    glob = _tour_on_open_floor(TourSettings(refine_clusters=1, global_tour_clusters=24))._tour(vps, pose)
    assert glob.goals[:, 0].tolist() == pytest.approx(xs.tolist())
    assert glob.goals[0, 0] < local.goals[0, 0]  # the near small pocket first, on the way


def test_refinement_picks_the_cheaper_viewpoint_of_a_cluster():
    tour = _tour_on_open_floor()
    # one cluster, two viewpoints of equal gain: one 1 m ahead of the robot, one 4 m behind it
    xy = np.array([[1.0, 0.0], [-2.0, 0.0]])
    vps = Viewpoints(np.column_stack([xy, [0.35, 0.35]]), np.zeros(2), np.array([100, 100]), np.array([0, 0]))
    plan = tour._tour(vps, Pose2D(0.0, 0.0, 0.0))
    assert plan.goals[0, :2].tolist() == [1.0, 0.0]


def test_goal_keeper_does_not_flap_between_two_equal_goals():
    keeper = GoalKeeper(hysteresis_s=3.0, collapse_fraction=0.25)
    a = np.array([1.0, 0.0, 0.35])
    keeper.set(a, 0.0, 200)
    rng = np.random.default_rng(4)
    switches = 0
    for _ in range(50):  # each round the other goal looks as good, give or take rounding noise
        new_cost = 20.0 + rng.normal(0.0, 0.3)
        keep_cost = 20.0 + rng.normal(0.0, 0.3)
        if not keeper.choose(new_cost, keep_cost, current_gain=190, min_gain=50):
            switches += 1
    assert switches == 0
    # a clearly better tour, or a collapsed gain, does replace it
    assert not keeper.choose(10.0, 20.0, current_gain=190, min_gain=50)
    assert not keeper.choose(20.0, 20.0, current_gain=40, min_gain=50)
    assert not keeper.choose(20.0, 20.0, current_gain=45, min_gain=10)  # below a quarter of 200


def test_still_useful_keeps_the_current_goal_between_equal_alternatives():
    tour = _tour_on_open_floor()
    a, b = np.array([1.5, 0.0, 0.35]), np.array([-1.5, 0.0, 0.35])
    tour.keeper.set(a, 0.0, 100)
    flips = 0
    pose = Pose2D(0.0, 0.0, math.pi / 2)  # halfway between, facing neither
    for first in (b, a, b, a, b):  # the round's tour alternates between the two mirrored goals
        other = b if first is a else a
        plan = tour.kept_plan(pose, first, 0.0 if first is a else math.pi, 100, _plan([other], [0.0]))
        kept = tour.kept_plan(pose, a, 0.0, 100, plan)
        assert [g[0] for g in kept.goals] == [a[0], b[0]]
        flips += not tour.keeper.choose(plan.cost_s, kept.cost_s, 100, 50)
    assert flips == 0


def _plan(goals, yaws):
    g = np.asarray(goals, dtype=float)
    return Plan(g, np.asarray(yaws, dtype=float), np.full(len(g), 100), 0.0)


class _YawStrategy(Tour):
    """A tour whose goals all carry one yaw."""

    def goal_yaw(self, goal):
        return 1.0


def test_robot_turns_to_the_goal_yaw_instead_of_scanning():
    robot = RobotSystem(RobotConfig("r1", Pose2D(), AREA), _YawStrategy())
    robot.on_odometry(Pose2D(0.5, 0.0, 0.2))
    robot.pursuit.active = ActiveGoal(GoalSource.LOCAL, np.array([0.5, 0.0, 0.35]), yaw_rad=1.0)
    robot.phase = Phase.FOLLOW
    robot._motion_done(0.0)
    assert robot.phase is Phase.TURN
    assert robot.follower._rotation_left_rad == pytest.approx(wrap_angle(1.0 - 0.2))
    # a goal without a yaw, for a strategy that scans, still scans a full circle
    oens = RobotSystem(RobotConfig("r1", Pose2D(), AREA), make_strategy("oens"))
    oens.pursuit.active = ActiveGoal(GoalSource.LOCAL, np.array([0.5, 0.0, 0.35]))
    oens.phase = Phase.FOLLOW
    oens._motion_done(0.0)
    assert oens.phase is Phase.SCAN
    assert oens.follower._rotation_left_rad == pytest.approx(2.0 * math.pi)


def test_a_tour_robot_drives_an_arc_to_a_waypoint_60_degrees_off_where_oens_turns_in_place():
    waypoint = (math.cos(math.radians(60.0)), math.sin(math.radians(60.0)))
    modes = {}
    for name in ("tour", "oens"):
        robot = RobotSystem(RobotConfig("r1", Pose2D(), AREA), make_strategy(name))
        robot.follower.set_path([waypoint])
        for _ in range(5):  # 0.5 s from standing: the speed ramps up
            v, w = robot.follower.update(Pose2D(), 0.1)
        modes[name] = (robot.follower.mode.value, v > 0.0, w > 0.0)
    assert modes == {"tour": ("forward", True, True), "oens": ("rotate", False, True)}


def test_tour_is_registered_with_the_routing_coordinator_and_no_arrival_scan():
    s = make_strategy("tour")
    assert s.name == "tour" and s.coordinator == "routing" and s.scan_on_arrival is False
    with pytest.raises(ValueError):
        TourSettings(min_gain_voxels=0)


def _tour_after_one_look_east():
    """A tour's first round in a room the robot at x = -1.5 has seen one frame of: (tour, ctx, goals)."""
    from shared.boundary import Boundary
    from shared.exploration.goal_set import GoalSet
    from shared.mapping.voxel_map import VoxelMap
    from shared.strategies.base import ExplorationContext

    vmap = VoxelMap(0.05)
    scan(vmap, -1.5, 0.0, 0.0)
    tour = Tour()
    ctx = ExplorationContext(vmap, Pose2D(-1.5, 0.0, 0.0), Boundary(AREA), GoalSet(0.15), 0.0,
                             np.random.default_rng(0))
    return tour, ctx, tour.candidates(ctx)


def test_a_viewpoint_reached_that_still_promises_its_gain_is_dropped_as_observed():
    tour, ctx, goals = _tour_after_one_look_east()
    assert len(goals) > 0 and tour.goal_yaw(goals[0]) is not None
    tour.on_finished(goals[0], ctx)  # nothing new was seen from it: its promise was not kept
    assert ctx.unreachable.contains(goals[0])
    assert ctx.unreachable.dropped_counts()["observed_unexplorable"] == 1


def test_a_viewpoint_whose_promise_the_last_frames_kept_is_not_dropped_as_observed():
    tour, ctx, goals = _tour_after_one_look_east()
    goal, yaw = goals[0], tour.goal_yaw(goals[0])
    for dyaw in np.radians([-20.0, 0.0, 20.0]):  # the frames from the viewpoint, after the round's copy
        scan(ctx.map, float(goal[0]), float(goal[1]), yaw + dyaw)
    tour.on_finished(goal, ctx)
    assert not ctx.unreachable.contains(goal)
    assert ctx.unreachable.dropped_counts()["observed_unexplorable"] == 0
