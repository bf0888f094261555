"""RobotSystem driven closed-loop on PyBulletSim: exploring alone, never colliding, never retrying an
unreachable goal, server goals over local ones, the stage-1 fallback and return, and boundary widening.

The loop mirrors the sim service's rates: physics at 120 Hz, control and odometry at 20 Hz, depth at 5 Hz,
SLAM at 2 Hz. Truth is read only to judge the robot.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pytest

from shared.evaluation import ExploredTracker
from shared.exploration.goal_set import GoalSet
from shared.geometry import Aabb, Pose2D
from shared.robot.robot_system import Phase, RobotConfig, RobotSystem
from shared.strategies.oens import Oens
from shared.world import Arena, Box, Cylinder, World
from sim.pybullet_sim import PyBulletSim, SimSettings, obstacle_gap_m
from sim.truth import TruthSettings, explorable_volume

pytestmark = pytest.mark.slow

NAME = "r1"
RADIUS_M = 0.18
CONTROL_EVERY = 6  # physics steps at 120 Hz: 20 Hz
DEPTH_EVERY = 24  # 5 Hz
SLAM_EVERY = 60  # 2 Hz


def room_world(obstacles=(), size_m: float = 4.0, start=(0.8, 0.8, 30.0), name: str = "rs-room") -> World:
    """A square room with the evaluation box over all of it."""
    return World(
        name=name,
        description="",
        arena=Arena((0.0, 0.0), (size_m, size_m)),
        evaluation=Aabb((0.0, 0.0, 0.0), (size_m, size_m, 0.5)),
        obstacles=tuple(obstacles),
        starts=(start,),
    )


SMALL_ROOM = room_world(
    [
        Box((2.6, 2.4, 0.25), (0.5, 0.7, 0.5), yaw_deg=15.0),
        Cylinder((1.2, 2.9, 0.3), 0.2, 0.6),
    ]
)


@dataclass
class Run:
    """One robot on a sim, stepped in lockstep; records truth and the planner's goals."""

    world: World
    cfg_overrides: dict = field(default_factory=dict)
    seed: int = 1

    def __post_init__(self) -> None:
        self.sim = PyBulletSim(self.world, SimSettings(), seed=self.seed)
        self.start = self.world.start_pose(0)
        self.sim.add_robot(NAME, self.start)
        cfg = RobotConfig(NAME, self.start, self.world.evaluation, **self.cfg_overrides)
        self.robot = RobotSystem(cfg, Oens(), seed=self.seed)
        self.frames = []
        self.steps = 0
        self.min_gap_m = math.inf
        self.plan_goals: list[tuple[float, np.ndarray]] = []  # (sim time, goal) of every planner call
        self.unreachable_marks: list[tuple[float, np.ndarray]] = []
        self._wrap_planner()
        self._wrap_unreachable()
        self.goals_msg = None  # callable(now) -> goals dict, or None: no server

    def _wrap_planner(self) -> None:
        planner, run = self.robot.planner, self
        plan = planner.plan

        def counting_plan(vmap, boundary, start_xy, goal_xy, *args, **kwargs):
            run.plan_goals.append((run.now, np.array(goal_xy, dtype=float)))
            return plan(vmap, boundary, start_xy, goal_xy, *args, **kwargs)

        planner.plan = counting_plan

    def _wrap_unreachable(self) -> None:
        gs, run = self.robot.unreachable, self
        add = gs.add

        def marking_add(goal, *args, **kwargs):
            added = add(goal, *args, **kwargs)
            if added:
                run.unreachable_marks.append((run.now, np.asarray(goal, dtype=float)))
            return added

        gs.add = marking_add

    @property
    def now(self) -> float:
        return self.sim.time_s

    def step(self) -> None:
        r, sim = self.robot, self.sim
        if self.steps % CONTROL_EVERY == 0:
            now = sim.time_s
            r.on_odometry(sim.odometry(NAME).pose)
            if self.steps % SLAM_EVERY == 0:
                r.on_slam(sim.slam_pose(NAME).pose)
            if self.steps % DEPTH_EVERY == 0:
                f = sim.depth_frame(NAME)
                self.frames.append(r.on_depth(f.stamp_s, f.ranges_m))
            if self.goals_msg is not None:
                msg = self.goals_msg(now)
                if msg is not None:
                    r.on_goals(now, msg, [], False)
            v, w = r.tick(now, CONTROL_EVERY * sim.dt_s)
            sim.set_cmd_vel(NAME, v, w)
        sim.step()
        self.steps += 1
        self.min_gap_m = min(self.min_gap_m, self.truth_gap_m())

    def run_until(self, t_s: float, stop=lambda run: False) -> None:
        while self.sim.time_s < t_s and not stop(self):
            self.step()

    def truth_gap_m(self) -> float:
        """Return the true planar distance from the robot's centre to the nearest obstacle or wall."""
        p = self.sim.truth(NAME).pose
        a = self.world.arena
        walls = min(p.x - a.min_xy[0], a.max_xy[0] - p.x, p.y - a.min_xy[1], a.max_xy[1] - p.y)
        obs = [obstacle_gap_m(ob, p.x, p.y, 0.0, 0.46) for ob in self.world.obstacles]
        return min([walls, *obs])

    def truth_own(self) -> Pose2D:
        """Return the true pose in the robot's own (start) frame."""
        return self.start.inverse().compose(self.sim.truth(NAME).pose)

    def explored_fraction(self) -> float:
        """Return the share of the world's explorable voxels that the robot's own frames cover."""
        vol = explorable_volume(self.world, TruthSettings())
        tracker = ExploredTracker(vol)
        tracker.set_initial_pose(NAME, self.start)
        for f in self.frames:
            tracker.add_frame(f)
        return tracker.explored_percent() / 100.0

    def close(self) -> None:
        self.sim.close()


@pytest.fixture
def runs():
    made: list[Run] = []

    def make(world: World, **kwargs) -> Run:
        made.append(Run(world, **kwargs))
        return made[-1]

    yield make
    for r in made:
        r.close()


def _done(run: Run) -> bool:
    return run.robot.phase is Phase.DONE


# ---- exploring alone --------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def explored_alone():
    run = Run(SMALL_ROOM)
    try:
        run.run_until(400.0, _done)
        yield run
    finally:
        run.close()


def test_explores_a_small_room_alone_to_done(explored_alone):
    run = explored_alone
    assert run.robot.phase is Phase.DONE, f"not done after {run.now:.0f} s"
    assert run.robot.mode == "done"
    assert run.robot.client.goals_received == 0
    assert run.explored_fraction() >= 0.9


def test_never_hits_anything_while_exploring(explored_alone):
    run = explored_alone
    assert run.sim.truth(NAME).collisions == 0
    assert run.min_gap_m > RADIUS_M
    assert run.robot.stalls == 0


def test_unreachable_goals_are_never_retried(explored_alone):
    run = explored_alone
    _assert_no_retry(run)


def _assert_no_retry(run: Run) -> None:
    tol = run.robot.unreachable.tolerance_m
    for t_mark, goal in run.unreachable_marks:
        gone = GoalSet(tol)
        gone.add(goal)
        retried = [t for t, g in run.plan_goals if t > t_mark and gone.contains(g)]
        assert not retried, f"goal {goal} marked unreachable at {t_mark:.2f} s, planned again at {retried}"


def test_goals_in_a_closed_pen_are_given_up_and_never_retried(runs):
    """A pen of low walls: the sensor sees over them, the robot cannot get in."""
    pen = [
        Box((2.8, 2.2, 0.15), (1.0, 0.1, 0.3)),
        Box((2.8, 3.2, 0.15), (1.0, 0.1, 0.3)),
        Box((2.35, 2.7, 0.15), (0.1, 1.1, 0.3)),
        Box((3.25, 2.7, 0.15), (0.1, 1.1, 0.3)),
    ]
    run = runs(room_world(pen, name="rs-pen"))
    run.run_until(400.0, _done)
    assert run.robot.phase is Phase.DONE, f"not done after {run.now:.0f} s"
    assert len(run.robot.unreachable) >= 1
    _assert_no_retry(run)
    # No goal was tried more than max_goal_tries times in a row without progress (cheap sanity check).
    assert len(run.plan_goals) < 2000
    assert run.sim.truth(NAME).collisions == 0


# ---- the server link --------------------------------------------------------------------------------


SCAN_S = 2 * math.pi / 1.2 + 2.0  # a full scan turn at the yaw-rate limit, with its ramps: a robot
# finishes a scan (or its start scan) before it takes a new goal


def _mode_is(mode: str):
    return lambda run: run.robot.mode == mode


def test_a_server_goal_outranks_the_local_goal(runs):
    run = runs(SMALL_ROOM, cfg_overrides={"server_timeout_s": 3.0})
    run.run_until(10.0, _mode_is("local"))
    assert run.robot.mode == "local"
    server_goal = (2.3, -1.0, 0.25)  # own frame: world (3.3, 1.1), away from the local goals' corner
    run.goals_msg = lambda now: {NAME: server_goal, "r9": (9.0, 9.0, 0.0)}
    sent_at = run.now
    run.run_until(sent_at + SCAN_S + 1.5, _mode_is("server"))
    assert run.robot.mode == "server"
    np.testing.assert_allclose(run.robot.goal, server_goal)
    run.run_until(run.now + 40.0, lambda r: r.truth_own().distance_to(*server_goal[:2]) < 0.4)
    assert run.truth_own().distance_to(*server_goal[:2]) < 0.4
    assert run.sim.truth(NAME).collisions == 0


def test_server_silence_falls_back_to_local_and_server_goals_resume(runs):
    timeout_s = 3.0
    run = runs(SMALL_ROOM, cfg_overrides={"server_timeout_s": timeout_s})
    first, second = (2.3, -1.0, 0.25), (0.6, 1.8, 0.25)  # world (3.3, 1.1) and about (0.4, 2.6)
    schedule = {"goal": first, "on": True}
    run.goals_msg = lambda now: {NAME: schedule["goal"]} if schedule["on"] else None
    run.run_until(SCAN_S + 1.5, _mode_is("server"))
    assert run.robot.mode == "server"
    run.run_until(run.now + 1.0)
    assert run.robot.mode == "server"  # still on its way to a goal ~2.5 m away
    # The server goes silent. Until the timeout the robot does not explore alone ...
    schedule["on"] = False
    silent_at = run.now
    run.run_until(silent_at + timeout_s - 0.1, _mode_is("local"))
    assert run.robot.mode != "local"
    assert run.robot.client.server_alive(run.now)
    # ... then it does (at its next planning step, or after a scan it is turning).
    run.run_until(silent_at + timeout_s + SCAN_S + 1.5, _mode_is("local"))
    assert run.robot.mode == "local"
    assert not run.robot.client.server_alive(run.now)
    assert run.robot.goal is not None
    run.run_until(run.now + 3.0)
    # The server comes back with another goal: the robot takes it.
    schedule.update(goal=second, on=True)
    back_at = run.now
    run.run_until(back_at + SCAN_S + 1.5, _mode_is("server"))
    assert run.robot.mode == "server"
    np.testing.assert_allclose(run.robot.goal, second)
    assert run.sim.truth(NAME).collisions == 0


def test_a_server_goal_outside_the_area_widens_the_boundary(runs):
    # The robot's own area is the room's lower-left quarter only.
    base = room_world(name="rs-widen")
    world = World(base.name, "", base.arena, Aabb((0.0, 0.0, 0.0), (2.0, 2.0, 0.5)), (), base.starts)
    run = runs(world)
    run.run_until(8.0)
    before = run.robot.maps.boundary
    goal_world = (3.2, 3.0)
    gx, gy = run.start.inverse().transform_point(*goal_world)
    assert not before.contains_xy(np.array([[gx, gy]]))[0]
    run.goals_msg = lambda now: {NAME: (gx, gy, 0.25)}
    run.run_until(run.now + 0.1)
    after = run.robot.maps.boundary
    margin = run.robot.cfg.boundary_margin_m
    assert after is not before
    assert after.contains_xy(np.array([[gx, gy]]))[0]
    assert after.box.contains(*goal_world, margin_m=-margin + 1e-6)
    # The original area is still inside.
    assert after.box.contains(0.0, 0.0) and after.box.contains(2.0, 2.0)
    # The robot accepts the goal (it is not reported unreachable) and drives there.
    run.run_until(run.now + SCAN_S + 1.5, _mode_is("server"))
    assert run.robot.mode == "server"
    assert not run.robot.pursuit.unreachable_reports
    run.run_until(run.now + 60.0, lambda r: r.sim.truth(NAME).pose.distance_to(*goal_world) < 0.4)
    assert run.sim.truth(NAME).pose.distance_to(*goal_world) < 0.4
    assert run.sim.truth(NAME).collisions == 0
