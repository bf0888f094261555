"""Realistic cloud frames for the server benchmark: robots wander in the simulator and send what their
depth sensors see, expressed in each robot's own frame as the robot service sends it."""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator

import numpy as np

from services.bench.sim_bench import _wander_cmd
from shared.geometry import Pose2D
from shared.merging import CloudFrame
from shared.sensor import ranges_to_points
from shared.world import World
from sim.pybullet_sim import PyBulletSim, SimSettings

EXTRA_START_OFFSETS_M = ((0.0, 1.2), (0.0, 2.4), (0.6, 1.8), (-0.6, 1.8), (0.0, 3.6), (0.6, 3.0))


def with_starts(world: World, n_robots: int) -> World:
    """Return ``world`` with at least ``n_robots`` starts, adding shifted copies of its starts if needed."""
    starts = list(world.starts)
    for dx, dy in EXTRA_START_OFFSETS_M:
        for x, y, yaw in world.starts:
            if len(starts) >= n_robots:
                return dataclasses.replace(world, starts=tuple(starts))
            starts.append((x + dx, y + dy, yaw))
    return dataclasses.replace(world, starts=tuple(starts))


def spawn(sim: PyBulletSim, world: World, n_robots: int) -> dict[str, Pose2D]:
    """Spawn ``n_robots`` at the first starts that are free; return their start poses by name."""
    starts: dict[str, Pose2D] = {}
    for i in range(len(world.starts)):
        if len(starts) == n_robots:
            break
        name = f"r{len(starts) + 1}"
        try:
            sim.add_robot(name, world.start_pose(i))
        except ValueError:
            continue
        starts[name] = world.start_pose(i)
    if len(starts) < n_robots:
        raise ValueError(f"{world.name}: only {len(starts)} free starts for {n_robots} robots")
    return starts


def wander_frames(
    world: World, n_robots: int, sim_s: float, depth_hz: float = 5.0, seed: int = 0
) -> Iterator[tuple[float, dict[str, Pose2D], dict[str, Pose2D], list[CloudFrame]]]:
    """Yield (sim time, start poses, own-frame poses, the frames of that instant) while robots wander."""
    world = with_starts(world, n_robots)
    sim = PyBulletSim(world, SimSettings(), seed)
    try:
        starts = spawn(sim, world, n_robots)
        steps = max(1, round(1.0 / (depth_hz * sim.dt_s)))
        spec, seq = sim.settings.sensor, 0
        while sim.time_s < sim_s:
            poses, frames = {}, []
            seq += 1
            for i, name in enumerate(starts):
                sim.set_cmd_vel(name, *_wander_cmd(world, sim, name, i))
                own = starts[name].inverse().compose(sim.truth(name).pose)
                poses[name] = own
                ranges = sim.depth_frame(name).ranges_m
                origin, hits, ends = ranges_to_points(spec, ranges, own.x, own.y, own.yaw)
                frames.append(
                    CloudFrame(
                        name, seq, sim.time_s, origin, hits.astype(np.float32), ends.astype(np.float32), own
                    )
                )
            yield sim.time_s, starts, poses, frames
            sim.step(steps)
    finally:
        sim.close()
