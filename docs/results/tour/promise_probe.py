"""What tour's viewpoints promise and what the trips deliver, checked against the truth.

For every goal a one-robot tour episode chooses, record the voxels its gain counts (the rays of its yaw
on the strategy's copy of the map); when the robot leaves the goal (reached, or switched), print how many
the robot's map now knows, and of the rest how many the truth holds explorable by any pose. Obstacles
near undeliverable voxels are named. Usage:

    python docs/results/tour/promise_probe.py WORLD SEED MAX_SIM_S
"""

from __future__ import annotations

import math
import sys

import numpy as np

from services.runner.episode import EpisodeConfig, _close, build_episode
from services.worlds import load_world
from shared.mapping import UNKNOWN

NEAR_OBSTACLE_M = 0.8  # name an obstacle whose centre lies this close to an undeliverable voxel
REPORT_MIN_VOXELS = 30  # detail a reached goal's undeliverable voxels from this many
REACHED_M = 0.3  # a goal left this close was reached


def main(world_name: str, seed: int, max_sim_s: float) -> None:
    """Run the episode and print one line per goal (see the module doc)."""
    world = load_world(world_name)
    ep = build_episode(EpisodeConfig(world=world, robots=1, strategy="tour", seed=seed, max_sim_s=max_sim_s))
    robot, strat = ep.robots[0].system, ep.robots[0].system.strategy
    start = world.start_pose(0)
    cos, sin = math.cos(start.yaw), math.sin(start.yaw)
    truth = ep.evaluator.tracker.truth

    def to_world(p: np.ndarray) -> np.ndarray:
        x = start.x + cos * p[:, 0] - sin * p[:, 1]
        return np.column_stack([x, start.y + sin * p[:, 0] + cos * p[:, 1], p[:, 2]])

    def explorable(pw: np.ndarray) -> np.ndarray:
        idx = np.floor(pw / truth.resolution_m).astype(np.int64) - np.asarray(truth.lo_index)
        ok = np.all((idx >= 0) & (idx < np.asarray(truth.mask.shape)), axis=1)
        out = np.zeros(len(pw), dtype=bool)
        out[ok] = truth.mask[idx[ok, 0], idx[ok, 1], idx[ok, 2]]
        return out

    current = None  # (goal, chosen at s, promised voxel centres in the robot's frame)
    now = 0.0
    try:
        while now < max_sim_s:
            ep.sim.step()
            now = ep.sim.time_s
            for svc in ep.services():
                svc.step(now)
            goal = robot.goal
            if current is not None and (goal is None or np.hypot(*(goal[:2] - current[0][:2])) > 0.05):
                _report(current, now, robot, world, to_world, explorable)
                current = None
            if goal is not None and current is None and (yaw := strat.goal_yaw(goal)) is not None:
                f = strat.finder.frontier
                seen = strat.finder.caster.seen(f, float(goal[0]), float(goal[1]), yaw)
                current = (goal.copy(), now, f.lo_corner_m + (np.argwhere(seen) + 0.5) * f.resolution_m)
            if ep.evaluator.fleet_done():
                break
        print(f"end {now:.1f} s, explored {ep.evaluator.refresh():.2f} %")
    finally:
        _close(ep)


def _report(current, now_s, robot, world, to_world, explorable) -> None:
    """Print one goal's line: promised, delivered, and of the rest explorable or not."""
    goal, t0, pts = current
    known = robot.map.states_at(pts) != UNKNOWN
    can = explorable(to_world(pts))
    dist = math.hypot(goal[0] - robot.pose.x, goal[1] - robot.pose.y)
    print(f"{t0:6.1f} s +{now_s - t0:5.1f} s promised {len(pts):4d} delivered {known.sum():4d} "
          f"undelivered explorable {(~known & can).sum():4d} unexplorable {(~known & ~can).sum():4d} "
          f"left at {dist:.2f} m")
    bad = to_world(pts)[~known & ~can]
    if len(bad) >= REPORT_MIN_VOXELS and dist < REACHED_M:
        for o in world.obstacles:
            if np.min(np.hypot(bad[:, 0] - o.center[0], bad[:, 1] - o.center[1])) < NEAR_OBSTACLE_M:
                print(f"        near {o}")


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]), float(sys.argv[3]))
