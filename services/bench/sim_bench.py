"""Real-time-factor benchmarks: PyBulletSim alone (robots wander, depth sensors cast, physics steps), and
the in-process runner playing an exploration episode (sim, robots, server, evaluator in lockstep).

Run: ``.venv/bin/python -m services.bench.sim_bench [world] [n_robots ...]`` (default: thesis-multi,
1 and 3 robots).
"""

from __future__ import annotations

import math
import sys
import time

from services.worlds import load_world
from shared.geometry import wrap_angle
from shared.world import World
from sim.pybullet_sim import PyBulletSim, SimSettings

WALL_MARGIN_M = 0.8  # closer than this to the arena edge, a robot turns back towards the centre


def _wander_cmd(world: World, sim: PyBulletSim, name: str, index: int) -> tuple[float, float]:
    """Return (v m/s, w rad/s): a slow varying curve, turning in place towards the centre near walls."""
    pose = sim.truth(name).pose
    (x0, y0), (x1, y1) = world.arena.min_xy, world.arena.max_xy
    near_wall = min(pose.x - x0, x1 - pose.x, pose.y - y0, y1 - pose.y) < WALL_MARGIN_M
    if near_wall:
        to_centre = math.atan2((y0 + y1) / 2 - pose.y, (x0 + x1) / 2 - pose.x)
        err = wrap_angle(to_centre - pose.yaw)
        return (0.3 if abs(err) < 0.5 else 0.0), math.copysign(1.0, err)
    return 0.3, 0.5 * math.sin(0.4 * sim.time_s + index)


def bench_sim(
    world: World, n_robots: int, sim_seconds: float = 20.0, sensor_hz: float = 5.0, seed: int = 0
) -> dict:
    """Run ``n_robots`` for ``sim_seconds``, depth frames at ``sensor_hz``; return the real-time factor."""
    sim = PyBulletSim(world, SimSettings(), seed)
    try:
        names = [f"robot{i + 1}" for i in range(n_robots)]
        for i, name in enumerate(names):
            sim.add_robot(name, world.start_pose(i))
        steps_per_frame = max(1, round(1.0 / (sensor_hz * sim.dt_s)))
        n_frames = math.ceil(sim_seconds / (steps_per_frame * sim.dt_s))
        t0 = time.perf_counter()
        for _ in range(n_frames):
            for i, name in enumerate(names):
                sim.set_cmd_vel(name, *_wander_cmd(world, sim, name, i))
                sim.depth_frame(name)
            sim.step(steps_per_frame)
        wall_s = time.perf_counter() - t0
        collisions = sum(sim.truth(name).collisions for name in names)
        return {
            "robots": n_robots,
            "sim_s": sim.time_s,
            "wall_s": wall_s,
            "rtf": sim.time_s / wall_s,
            "collisions": collisions,
        }
    finally:
        sim.close()


def bench_episode(
    world: World, n_robots: int, strategy: str = "oens", seed: int = 1, sim_seconds: float = 120.0
) -> dict:
    """Play the first ``sim_seconds`` of an episode with the in-process runner (``octofleet run``'s loop);
    return its real-time factor in wall and in CPU time, and how far it explored. The ground truth's sweep
    (cached per world) is made before the clock starts."""
    from services.runner.episode import EpisodeConfig, _close, _run, build_episode

    ep = build_episode(EpisodeConfig(world, n_robots, strategy, seed, max_sim_s=sim_seconds))
    try:
        t0, cpu0 = time.perf_counter(), time.process_time()
        reason = _run(ep)
        wall_s, cpu_s = time.perf_counter() - t0, time.process_time() - cpu0
        explored = ep.evaluator.refresh()
        sim_s = ep.sim.time_s
    finally:
        _close(ep)
    return {
        "world": world.name,
        "robots": n_robots,
        "strategy": strategy,
        "sim_s": sim_s,
        "wall_s": wall_s,
        "cpu_s": cpu_s,
        "rtf": sim_s / wall_s,
        "rtf_cpu": sim_s / cpu_s,
        "explored_percent": explored,
        "end": reason,
    }


def main(argv: list[str]) -> None:
    """Print the benchmark for a world name or path and robot counts."""
    world = load_world(argv[0] if argv else "thesis-multi")
    counts = [int(a) for a in argv[1:]] or [1, 3]
    for n in counts:
        r = bench_sim(world, n)
        print(
            f"{world.name}: {r['robots']} robot(s): {r['sim_s']:.1f} sim s in {r['wall_s']:.2f} wall s, "
            f"RTF {r['rtf']:.1f}, {r['collisions']} collisions"
        )


if __name__ == "__main__":
    main(sys.argv[1:])
