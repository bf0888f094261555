"""The Open3D raycaster agrees with pybullet's and with analytic geometry."""

from __future__ import annotations

import math

import numpy as np
import pybullet as p
import pytest

from shared.geometry import Aabb, Pose2D
from shared.world import Arena, Box, Cylinder, Sphere, World
from sim.pybullet_sim import PyBulletSim, SimSettings, obstacle_gap_m
from sim.raycast import (
    PYBULLET_MAX_RAYS_PER_BATCH,
    Open3dRaycaster,
    PyBulletRaycaster,
    RobotCylinder,
    ray_cylinder_distance,
    world_mesh,
)


def _world() -> World:
    """Return a 6 x 4 m arena with a yawed box, a cylinder and a sphere."""
    return World(
        name="raycast-test",
        description="",
        arena=Arena((0.0, 0.0), (6.0, 4.0)),
        evaluation=Aabb((0.0, 0.0, 0.0), (6.0, 4.0, 2.0)),
        obstacles=(
            Box((3.0, 2.0, 0.5), (0.6, 1.2, 1.0), 30.0),
            Cylinder((1.5, 3.0, 0.5), 0.3, 1.0),
            Sphere((4.5, 1.0, 0.4), 0.4),
        ),
        starts=((1.0, 1.0, 0.0), (5.0, 3.0, 180.0), (1.0, 2.0, 0.0)),
    )


def test_world_mesh_is_closed_triangles() -> None:
    """The mesh has float32 vertices and in-range uint32 triangle indices."""
    v, t = world_mesh(_world())
    assert v.dtype == np.float32 and t.dtype == np.uint32
    assert t.max() < len(v)


def test_open3d_matches_pybullet_on_static_world() -> None:
    """Random rays from inside the arena give the same distances in both casters."""
    world = _world()
    sim = PyBulletSim(world, SimSettings(raycaster="pybullet"), seed=0)
    try:
        rng = np.random.default_rng(1)
        n = PYBULLET_MAX_RAYS_PER_BATCH + 6000  # exercises the chunking
        origins = np.column_stack(
            [rng.uniform(0.2, 5.8, n), rng.uniform(0.2, 3.8, n), rng.uniform(0.05, 1.5, n)]
        )
        # Bullet ignores a body that holds the ray's origin, Open3D does not: start outside obstacles.
        outside = [
            all(obstacle_gap_m(ob, x, y, z - 1e-3, z + 1e-3) > 1e-2 for ob in world.obstacles)
            for x, y, z in origins
        ]
        origins = origins[outside]
        n = len(origins)
        dirs = rng.normal(size=(n, 3))
        dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
        ref = PyBulletRaycaster(sim._client, 10.0).cast(origins, dirs)
        got = Open3dRaycaster(world).cast(origins, dirs)
        got = np.where(got <= 10.0, got, np.inf)
        both = np.isfinite(ref) & np.isfinite(got)
        close = np.zeros(n, dtype=bool)
        close[both] = np.abs(ref[both] - got[both]) < 1e-3
        close |= np.isinf(ref) & np.isinf(got)
        assert close.mean() >= 0.99
    finally:
        sim.close()


def test_sim_frames_match_between_casters_with_robots() -> None:
    """Noise-free depth frames agree between casters, other robots included.

    Bullet's convex ray test reads round shapes 1-3 mm short, hence 3 mm here rather than 1 mm."""
    world = _world()
    sims = [
        PyBulletSim(world, SimSettings(sensor_noise=False, raycaster=rc), seed=0)
        for rc in ("open3d", "pybullet")
    ]
    try:
        for sim in sims:
            sim.add_robot("r1", Pose2D(1.0, 1.0, math.radians(20.0)))
            sim.add_robot("r2", Pose2D(2.2, 1.5, 0.0))
            sim.add_robot("r3", Pose2D(5.0, 3.0, math.pi))
        for name in ("r1", "r2", "r3"):
            a, b = (sim.depth_frame(name).ranges_m for sim in sims)
            assert (np.abs(a - b) < 3e-3).mean() >= 0.99, name
    finally:
        for sim in sims:
            sim.close()


def test_ray_cylinder_side_cap_and_inside() -> None:
    """Analytic cylinder hits: side, top cap, miss above, and no hit from inside."""
    cyl = RobotCylinder(2.0, 0.0, 0.5, 0.0, 1.0)
    origins = np.array([[0.0, 0.0, 0.5], [2.0, 0.0, 3.0], [0.0, 0.0, 2.0], [2.0, 0.0, 0.5]])
    dirs = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    t = ray_cylinder_distance(origins, dirs, cyl)
    assert t[0] == pytest.approx(1.5)
    assert t[1] == pytest.approx(2.0)
    assert np.isinf(t[2]) and np.isinf(t[3])


def _inside(points: np.ndarray, cyl: RobotCylinder) -> np.ndarray:
    """Return which points lie inside the closed cylinder."""
    r2 = (points[:, 0] - cyl.x_m) ** 2 + (points[:, 1] - cyl.y_m) ** 2
    return (r2 <= cyl.radius_m**2) & (points[:, 2] >= cyl.z_lo_m) & (points[:, 2] <= cyl.z_hi_m)


def test_ray_cylinder_entry_is_the_first_point_inside_on_random_rays() -> None:
    """Marching each ray in 1 mm steps finds the body where the analytic entry says, and nowhere before."""
    rng = np.random.default_rng(7)
    cyl = RobotCylinder(0.3, -0.2, 0.25, 0.05, 0.6)
    origins = rng.uniform([-1.5, -1.5, -0.3], [1.5, 1.5, 1.0], size=(400, 3))
    origins = origins[~_inside(origins, cyl)]
    # Aimed at points round the body, so that many enter it and many pass close by.
    dirs = rng.uniform([0.0, -0.5, -0.1], [0.6, 0.1, 0.75], size=(len(origins), 3)) - origins
    dirs[::9, 2] = 0.0  # level rays: they can only enter through the side
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    t = ray_cylinder_distance(origins, dirs, cyl)
    step_m, steps = 0.001, np.arange(0.0, 4.0, 0.001)
    entered = 0
    for o, d, ti in zip(origins, dirs, t, strict=True):
        inside = _inside(o + steps[:, None] * d, cyl)
        if np.isinf(ti):
            assert not inside.any()
        else:
            entered += 1
            first = steps[np.argmax(inside)]
            assert inside.any() and abs(first - ti) <= 2 * step_m
    assert 50 < entered < len(origins) - 50


def test_pybullet_raycaster_misses_everything_is_inf() -> None:
    """Rays into the empty sky read inf."""
    client = p.connect(p.DIRECT)
    try:
        t = PyBulletRaycaster(client, 5.0).cast(np.zeros((3, 3)), np.tile([0.0, 0.0, 1.0], (3, 1)))
        assert np.isinf(t).all()
    finally:
        p.disconnect(physicsClientId=client)
