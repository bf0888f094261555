"""How well one robot's own map matches the world: run an in-process episode for T sim s, project the
robot's map in the walls' band (0.10-0.45 m) to 2D, and compare it with the world file's geometry.

    PYTHONPATH=<tree> python docs/results/pose/map_accuracy.py WORLD STRATEGY SEED T_S

Prints the occupied cells' distance to the nearest true surface (median, p90, share beyond 10 cm) and the
number of FREE cells whose centre lies inside an obstacle or outside the arena (a wall cleared away).
A diagnostic for docs/results/pose/FINDINGS.md, not a test: it reads the robot's state from outside.
"""

from __future__ import annotations

import sys

import numpy as np

from services.runner.episode import EpisodeConfig, run_episode
from services.worlds import load_world
from shared.robot.robot_system import RobotSystem
from shared.world import obstacle_footprint_contains
from sim.pybullet_sim import obstacle_gap_m

BAND_M = (0.10, 0.45)
FAR_M = 0.10  # an occupied cell this far from every true surface is misplaced
EDGE_M = 0.05  # a FREE cell centre this far outside the arena lies in its wall
EXTENT_M = 15.0  # the projected square's half side, in the robot's frame

systems: list[RobotSystem] = []
_init = RobotSystem.__init__


def _keep(self, *a, **k):
    _init(self, *a, **k)
    systems.append(self)


def main(world_name: str, strategy: str, seed: int, t_s: float) -> None:
    RobotSystem.__init__ = _keep
    world = load_world(world_name)
    summary = run_episode(EpisodeConfig(world, 1, strategy, seed, max_sim_s=t_s))
    robot, start = systems[0], world.start_pose(0)
    cells, origin = robot.map.project_2d(*BAND_M, (-EXTENT_M, -EXTENT_M), (EXTENT_M, EXTENT_M))
    res = robot.map.resolution_m
    lo, hi = world.arena.min_xy, world.arena.max_xy

    def centres(state: int) -> np.ndarray:
        i, j = np.nonzero(cells == state)
        local = np.column_stack([origin[0] + (i + 0.5) * res, origin[1] + (j + 0.5) * res])
        return np.array([start.transform_point(x, y) for x, y in local]).reshape(-1, 2)

    def gap_m(x: float, y: float) -> float:
        obstacles = min([obstacle_gap_m(o, x, y, *BAND_M) for o in world.obstacles] + [np.inf])
        walls = max(min(x - lo[0], hi[0] - x, y - lo[1], hi[1] - y), 0.0)  # walls stand outside the floor
        return min(obstacles, walls)

    def inside(x: float, y: float) -> bool:
        in_arena = lo[0] - EDGE_M < x < hi[0] + EDGE_M and lo[1] - EDGE_M < y < hi[1] + EDGE_M
        return not in_arena or any(obstacle_footprint_contains(o, x, y, *BAND_M) for o in world.obstacles)

    gaps = np.array([gap_m(x, y) for x, y in centres(1)])
    wrong_free = sum(inside(x, y) for x, y in centres(0))
    print(
        f"{world_name} {strategy} seed {seed} at {t_s:g} s: explored {summary['explored_percent']:.2f} %, "
        f"occupied cells {len(gaps)}, gap to the true surface median {np.median(gaps) * 100:.1f} cm, "
        f"p90 {np.percentile(gaps, 90) * 100:.1f} cm, "
        f"beyond {FAR_M * 100:.0f} cm {np.mean(gaps > FAR_M) * 100:.1f} %; "
        f"FREE cells inside obstacles or walls {wrong_free}"
    )


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2], int(sys.argv[3]), float(sys.argv[4]))
