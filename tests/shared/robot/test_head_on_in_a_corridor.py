"""Two robots meet head-on in a corridor (PyBullet, real sensors). In a 1.5 m corridor they pass each other.
In a 1.0 m corridor they cannot: the right of way makes one back into an alcove, and both reach their goals
without contact and without a goal given up. With yielding switched off the same meeting costs a goal,
which is what the right of way is for."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest

from shared.geometry import Aabb
from shared.robot.right_of_way import RightOfWaySettings
from shared.robot.robot_system import RobotConfig, RobotSystem
from shared.strategies.oens import Oens
from shared.world import Arena, Box, World
from sim.pybullet_sim import PyBulletSim, SimSettings

pytestmark = pytest.mark.slow

CONTROL_EVERY, DEPTH_EVERY, SLAM_EVERY = 6, 24, 60  # physics steps at 120 Hz: 20, 5 and 2 Hz
WIDE = World(
    name="wide-corridor",
    description="",
    arena=Arena((0.0, 0.0), (8.0, 1.5)),
    evaluation=Aabb((0.0, 0.0, 0.0), (8.0, 1.5, 0.5)),
    obstacles=(),
    starts=((1.0, 0.75, 0.0), (7.0, 0.75, 180.0)),
)
NARROW = World(
    name="narrow-corridor",
    description="",
    arena=Arena((0.0, 0.0), (8.0, 2.2)),
    evaluation=Aabb((0.0, 0.0, 0.0), (8.0, 2.2, 0.5)),
    obstacles=(  # the corridor is y 0..1; an alcove 1 m wide opens north at x 5.2..6.2
        Box((2.6, 1.6, 0.5), (5.2, 1.2, 1.0)),
        Box((7.1, 1.6, 0.5), (1.8, 1.2, 1.0)),
    ),
    starts=((1.0, 0.5, 0.0), (7.0, 0.5, 180.0)),
)


@dataclass
class Meeting:
    """What happened: closest approach to the goals, goals reported before reaching them, contacts, the
    closest robot-robot distance and the number of yields."""

    goal_gap_m: dict
    reports: dict
    collisions: int
    min_separation_m: float
    yields: int


DEFAULT_ROW = RightOfWaySettings()


def meet(world: World, row: RightOfWaySettings = DEFAULT_ROW, t_end_s: float = 150.0) -> Meeting:
    """Run the two robots, each told by a (fake) server to go to the other's start, trading states."""
    sim = PyBulletSim(world, SimSettings(), seed=3)
    robots, goals_world = {}, {}
    for i, name in enumerate(("r1", "r2")):
        start = world.start_pose(i)
        sim.add_robot(name, start)
        cfg = RobotConfig(name, start, world.evaluation, right_of_way=row)
        robots[name] = RobotSystem(cfg, Oens(), seed=i)
        other = world.start_pose(1 - i)
        goals_world[name] = (other.x + 0.2 * math.cos(other.yaw), other.y)
    to_own = {n: r.cfg.initial_pose_fleet.inverse() for n, r in robots.items()}
    goals_own = {n: to_own[n].transform_point(*g) for n, g in goals_world.items()}
    gap = {n: math.inf for n in robots}
    reports = {n: 0 for n in robots}
    min_sep, steps = math.inf, 0
    try:
        while sim.time_s < t_end_s and min(gap.values()) > 0.0:
            if steps % CONTROL_EVERY == 0:
                _control_tick(sim, robots, goals_own, steps)
                for n, r in robots.items():
                    p = sim.truth(n).pose
                    gap[n] = min(gap[n], math.hypot(p.x - goals_world[n][0], p.y - goals_world[n][1]))
                    if gap[n] >= 0.4:  # once there, the goal is reported as done: that is no give-up
                        reports[n] += len(r.take_unreachable_reports())
                if all(g < 0.4 for g in gap.values()) or any(reports.values()):
                    break  # both there, or a goal given up: what every test asks is decided
            sim.step()
            steps += 1
            a, b = sim.truth("r1").pose, sim.truth("r2").pose
            min_sep = min(min_sep, math.hypot(a.x - b.x, a.y - b.y))
        collisions = sum(sim.truth(n).collisions for n in robots)
        return Meeting(gap, reports, collisions, min_sep, sum(r.yields for r in robots.values()))
    finally:
        sim.close()


def _control_tick(sim: PyBulletSim, robots: dict, goals_own: dict, steps: int) -> None:
    now = sim.time_s
    for n, r in robots.items():
        r.on_odometry(sim.odometry(n).pose)
        if steps % SLAM_EVERY == 0:
            r.on_slam(sim.slam_pose(n).pose)
        if steps % DEPTH_EVERY == 0:
            f = sim.depth_frame(n)
            r.on_depth(f.stamp_s, f.ranges_m)
        r.on_goals(now, {k: (*g, 0.1) for k, g in goals_own.items()}, [], False)
        for m, other in robots.items():
            if m != n:
                goal = None if other.goal is None else tuple(other.goal)
                r.on_neighbour(m, other.cfg.initial_pose_fleet, other.pose, now, goal, other.waiting_on)
    for n, r in robots.items():
        sim.set_cmd_vel(n, *r.tick(now, CONTROL_EVERY * sim.dt_s))


def test_in_a_wide_corridor_they_pass_without_yielding():
    m = meet(WIDE)
    assert max(m.goal_gap_m.values()) < 0.4, m
    assert m.reports == {"r1": 0, "r2": 0} and m.collisions == 0
    assert m.yields == 0


@pytest.fixture(scope="module")
def with_right_of_way() -> Meeting:
    return meet(NARROW)


def test_in_a_narrow_corridor_one_yields_and_both_get_through(with_right_of_way):
    m = with_right_of_way
    assert max(m.goal_gap_m.values()) < 0.4, m
    assert m.yields >= 1


def test_no_goal_is_given_up_and_nothing_touches(with_right_of_way):
    m = with_right_of_way
    assert m.reports == {"r1": 0, "r2": 0}
    assert m.collisions == 0
    assert m.min_separation_m > 0.36


def test_without_yielding_the_meeting_costs_a_goal():
    m = meet(NARROW, RightOfWaySettings(yield_after_s=np.inf), t_end_s=90.0)
    assert m.yields == 0
    assert sum(m.reports.values()) >= 1 or max(m.goal_gap_m.values()) >= 0.4, m
