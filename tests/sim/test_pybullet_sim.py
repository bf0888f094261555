"""PyBulletSim: sensing against analytic geometry, contacts, limits, odometry, SLAM and determinism."""

from __future__ import annotations

import math

import numpy as np
import pytest

from services.bench.sim_bench import bench_sim
from shared.geometry import Aabb, Pose2D
from shared.sensor import ray_directions
from shared.world import Arena, Box, Cylinder, Sphere, World
from sim.pybullet_sim import PyBulletSim, SimSettings

QUIET = SimSettings(sensor_noise=False)


def _world(obstacles=(), size_m: float = 20.0) -> World:
    """Return a square arena of side ``size_m`` with the given obstacles."""
    return World(
        name="sim-test",
        description="",
        arena=Arena((0.0, 0.0), (size_m, size_m)),
        evaluation=Aabb((0.0, 0.0, 0.0), (size_m, size_m, 2.0)),
        obstacles=tuple(obstacles),
        starts=((2.0, 2.0, 0.0),),
    )


@pytest.fixture
def make_sim():
    """Yield a factory of sims that are all closed after the test."""
    sims: list[PyBulletSim] = []

    def make(world: World, settings: SimSettings = QUIET, seed: int = 0) -> PyBulletSim:
        sims.append(PyBulletSim(world, settings, seed))
        return sims[-1]

    yield make
    for sim in sims:
        sim.close()


def _centre_rays(sim: PyBulletSim) -> tuple[np.ndarray, np.ndarray]:
    """Return the flat indices and unit directions of the 2 x 2 rays at the image centre."""
    spec = sim.settings.sensor
    rows, cols = spec.height_px // 2 - 1 + np.array([0, 1]), spec.width_px // 2 - 1 + np.array([0, 1])
    idx = (rows[:, None] * spec.width_px + cols[None, :]).ravel()
    return idx, ray_directions(spec)[idx]


def _sensor_x_m(sim: PyBulletSim, name: str) -> float:
    """Return the world x of robot ``name``'s sensor when it faces +x."""
    return sim.truth(name).pose.x + sim.settings.sensor.mount_forward_m


# ---- depth sensor ----------------------------------------------------------------------------------


def test_centre_rays_read_box_face_distance(make_sim) -> None:
    """A robot facing a box face reads the face distance along each centre ray (no noise)."""
    face_x_m = 4.0
    sim = make_sim(_world([Box((face_x_m + 0.5, 10.0, 0.25), (1.0, 6.0, 0.5))]))
    sim.add_robot("r", Pose2D(2.0, 10.0, 0.0))
    frame = sim.depth_frame("r").ranges_m
    assert frame.shape == (60, 80) and frame.dtype == np.float32
    idx, d = _centre_rays(sim)
    gap_m = face_x_m - _sensor_x_m(sim, "r")
    expected = gap_m / d[:, 0]
    np.testing.assert_allclose(frame.ravel()[idx], expected, atol=1e-3)


def test_floor_and_empty_rays(make_sim) -> None:
    """Bottom-row rays hit the floor at the analytic distance; top-row rays over a low box read max range."""
    sim = make_sim(_world([Box((4.5, 10.0, 0.25), (1.0, 6.0, 0.5))]))
    sim.add_robot("r", Pose2D(2.0, 10.0, 0.0))
    spec = sim.settings.sensor
    frame = sim.depth_frame("r").ranges_m
    d = ray_directions(spec).reshape(spec.height_px, spec.width_px, 3)
    floor_m = spec.mount_height_m / -d[-1, :, 2]
    np.testing.assert_allclose(frame[-1], floor_m, atol=1e-3)
    assert np.all(frame[0] == np.float32(spec.max_range_m))


def test_min_range_reads_zero(make_sim) -> None:
    """Returns closer than the min range read 0."""
    sim = make_sim(_world([Box((2.0 + 0.18 + 0.1 + 0.5, 10.0, 0.5), (1.0, 6.0, 1.0))]))
    sim.add_robot("r", Pose2D(2.0, 10.0, 0.0))
    frame = sim.depth_frame("r").ranges_m
    idx, _ = _centre_rays(sim)
    assert np.all(frame.ravel()[idx] == 0.0)


def test_noise_is_kinect_like(make_sim) -> None:
    """With noise on, centre readings scatter around the truth by about the model's sigma."""
    sim = make_sim(_world([Box((4.5, 10.0, 0.25), (1.0, 6.0, 0.5))]), SimSettings(), seed=3)
    sim.add_robot("r", Pose2D(2.0, 10.0, 0.0))
    idx, d = _centre_rays(sim)
    expected = (4.0 - _sensor_x_m(sim, "r")) / d[:, 0]
    errs = np.array([sim.depth_frame("r").ranges_m.ravel()[idx] - expected for _ in range(200)])
    spec = sim.settings.sensor
    sigma_m = spec.noise_a_m + spec.noise_b_per_m * (expected.mean() - spec.min_range_m) ** 2
    assert abs(errs.mean()) < sigma_m / 2
    assert 0.7 * sigma_m < errs.std() < 1.3 * sigma_m


def test_robots_see_each_other(make_sim) -> None:
    """A robot in front reads its centre distance minus its radius."""
    sim = make_sim(_world())
    sim.add_robot("a", Pose2D(2.0, 10.0, 0.0))
    sim.add_robot("b", Pose2D(4.0, 10.0, 1.0))
    idx, d = _centre_rays(sim)
    gap_m = 4.0 - sim.settings.robot_radius_m - _sensor_x_m(sim, "a")
    np.testing.assert_allclose(sim.depth_frame("a").ranges_m.ravel()[idx], gap_m / d[:, 0], atol=1e-3)


def test_depth_rays_turn_with_the_robot(make_sim) -> None:
    """A robot facing +y sees a box placed along +y like one facing +x sees it along +x."""
    box_x = Box((4.5, 10.0, 0.25), (1.0, 6.0, 0.5))
    box_y = Box((10.0, 4.5, 0.25), (6.0, 1.0, 0.5))
    a, b = make_sim(_world([box_x])), make_sim(_world([box_y]))
    a.add_robot("r", Pose2D(2.0, 10.0, 0.0))
    b.add_robot("r", Pose2D(10.0, 2.0, math.pi / 2))
    np.testing.assert_allclose(a.depth_frame("r").ranges_m, b.depth_frame("r").ranges_m, atol=1e-3)


# ---- physics -----------------------------------------------------------------------------------------


def test_cannot_cross_a_wall_and_counts_the_collision(make_sim) -> None:
    """Full speed into the arena wall for 10 s: the robot stays inside and the counter increments."""
    sim = make_sim(_world(size_m=4.0))
    sim.add_robot("r", Pose2D(3.0, 2.0, math.radians(20.0)))
    r_m = sim.settings.robot_radius_m
    for _ in range(int(10.0 / sim.dt_s)):
        sim.set_cmd_vel("r", 5.0, 0.0)
        sim.step()
        assert sim.truth("r").pose.x + r_m <= 4.0 + 0.01
    truth = sim.truth("r")
    assert truth.pose.x + r_m == pytest.approx(4.0, abs=0.01)
    assert truth.collisions >= 1


def test_cannot_pass_an_obstacle(make_sim) -> None:
    """Driving into a cylinder stops the robot at contact distance and counts once."""
    sim = make_sim(_world([Cylinder((5.0, 10.0, 0.5), 0.4, 1.0)]))
    sim.add_robot("r", Pose2D(2.0, 10.0, 0.0))
    sim.set_cmd_vel("r", 0.4, 0.0)
    sim.step(int(15.0 / sim.dt_s))
    truth = sim.truth("r")
    assert truth.pose.x == pytest.approx(5.0 - 0.4 - sim.settings.robot_radius_m, abs=0.01)
    assert truth.collisions == 1


def test_robots_collide_with_each_other(make_sim) -> None:
    """Two robots driving head-on stop at contact, and both count a collision."""
    sim = make_sim(_world())
    sim.add_robot("a", Pose2D(2.0, 10.0, 0.0))
    sim.add_robot("b", Pose2D(4.0, 10.0, math.pi))
    for name in ("a", "b"):
        sim.set_cmd_vel(name, 0.4, 0.0)
    sim.step(int(8.0 / sim.dt_s))
    a, b = sim.truth("a"), sim.truth("b")
    assert b.pose.x - a.pose.x == pytest.approx(2 * sim.settings.robot_radius_m, abs=0.01)
    assert a.collisions >= 1 and b.collisions >= 1


def test_speed_and_accel_limits(make_sim) -> None:
    """A 5 m/s, 10 rad/s command ramps under the accel limits and saturates at the speed limits."""
    sim = make_sim(_world())
    s = sim.settings
    sim.add_robot("r", Pose2D(10.0, 10.0, 0.0))
    sim.set_cmd_vel("r", 5.0, 10.0)
    vs, ws, accs = [], [], []
    for _ in range(int(2.0 / sim.dt_s)):
        sim.step()
        t = sim.truth("r")
        vs.append(t.v_mps)
        ws.append(t.w_radps)
        accs.append(t.a_mps2)
    vs, ws = np.array(vs), np.array(ws)
    assert vs.max() <= s.max_speed_mps + 1e-6 and ws.max() <= s.max_yaw_rate_radps + 1e-6
    assert np.all(np.diff(vs) <= s.max_accel_mps2 * s.physics_dt_s + 1e-6)
    assert np.all(np.abs(accs) <= s.max_accel_mps2 + 1e-3)
    assert vs[int(0.25 / s.physics_dt_s) - 1] == pytest.approx(0.25 * s.max_accel_mps2, abs=1e-3)
    assert vs[-1] == pytest.approx(s.max_speed_mps, abs=1e-6)


def test_circle_follows_the_unicycle_model(make_sim) -> None:
    """A steady (v, w) drives a circle of radius v / w, as a differential drive does."""
    sim = make_sim(_world())
    sim.add_robot("r", Pose2D(10.0, 10.0, 0.0))
    sim.set_cmd_vel("r", 0.3, 0.6)
    sim.step(int(1.0 / sim.dt_s))  # past the ramps
    xy = []
    for _ in range(60):
        sim.step(6)
        xy.append(sim.truth("r").pose.as_tuple()[:2])
    xy = np.array(xy)
    # Algebraic circle fit: x² + y² + D x + E y + F = 0.
    A = np.column_stack([xy, np.ones(len(xy))])
    D, E, F = np.linalg.lstsq(A, -(xy**2).sum(axis=1), rcond=None)[0]
    centre = np.array([-D / 2, -E / 2])
    np.testing.assert_allclose(np.linalg.norm(xy - centre, axis=1), 0.5, atol=1e-3)


# ---- odometry and SLAM -------------------------------------------------------------------------------


def _drive_curve(sim: PyBulletSim, name: str, seconds: float) -> None:
    """Drive a slow S-curve for ``seconds``."""
    for k in range(int(seconds / 0.5)):
        sim.set_cmd_vel(name, 0.3, 0.5 * math.sin(0.3 * k))
        sim.step(int(0.5 / sim.dt_s))


def test_odometry_starts_at_origin_in_start_frame(make_sim) -> None:
    """Odometry and SLAM are about (0, 0, 0) at the start, whatever the world start pose."""
    sim = make_sim(_world(), SimSettings())
    sim.add_robot("r", Pose2D(5.0, 6.0, 2.0))
    assert sim.odometry("r").pose.as_tuple() == (0.0, 0.0, 0.0)
    slam = sim.slam_pose("r").pose
    assert math.hypot(slam.x, slam.y) < 0.05 and abs(slam.yaw) < 0.03


def test_noise_free_odometry_is_truth_in_start_frame(make_sim) -> None:
    """With all noise off, odometry equals the true pose expressed in the start frame."""
    settings = SimSettings(odom_trans_noise_frac=0.0, odom_yaw_noise_frac=0.0, odom_yaw_bias_radpm=0.0)
    sim = make_sim(_world(), settings)
    start = Pose2D(10.0, 8.0, 2.0)
    sim.add_robot("r", start)
    _drive_curve(sim, "r", 20.0)
    rel = start.inverse().compose(sim.truth("r").pose)
    odo = sim.odometry("r")
    assert odo.pose.x == pytest.approx(rel.x, abs=1e-3) and odo.pose.y == pytest.approx(rel.y, abs=1e-3)
    assert odo.pose.yaw == pytest.approx(rel.yaw, abs=1e-6)
    assert odo.v_mps == pytest.approx(sim.truth("r").v_mps, abs=1e-6)


def test_odometry_drifts_and_slam_stays_close(make_sim) -> None:
    """After a 40 s drive, odometry has drifted by centimetres; SLAM stays within a few sigma."""
    sim = make_sim(_world(), SimSettings(), seed=7)
    start = Pose2D(10.0, 8.0, 0.5)
    sim.add_robot("r", start)
    _drive_curve(sim, "r", 40.0)
    rel = start.inverse().compose(sim.truth("r").pose)
    odo, slam = sim.odometry("r").pose, sim.slam_pose("r").pose
    assert math.hypot(odo.x - rel.x, odo.y - rel.y) > 0.02
    assert math.hypot(slam.x - rel.x, slam.y - rel.y) < 0.05
    assert abs(slam.yaw - rel.yaw) < 0.025


# ---- determinism -------------------------------------------------------------------------------------


def _run(make_sim, seed: int) -> tuple[list, list]:
    """Run a two-robot scenario; return (truth/odom/slam states, depth frames)."""
    world = _world([Box((6.0, 10.0, 0.5), (1.0, 2.0, 1.0), 15.0), Sphere((4.0, 13.0, 0.4), 0.5)])
    sim = make_sim(world, SimSettings(), seed)
    sim.add_robot("a", Pose2D(2.0, 10.0, 0.0))
    sim.add_robot("b", Pose2D(3.0, 12.0, -0.5))
    states, frames = [], []
    for k in range(20):
        sim.set_cmd_vel("a", 0.4, 0.3 * math.sin(k))
        sim.set_cmd_vel("b", 0.3, -0.2)
        sim.step(30)
        for name in ("a", "b"):
            states.append((sim.truth(name), sim.odometry(name), sim.slam_pose(name)))
            frames.append(sim.depth_frame(name).ranges_m)
    return states, frames


def test_same_seed_is_bit_identical(make_sim) -> None:
    """Same seed and commands: identical truth, odometry, SLAM and frames."""
    (s1, f1), (s2, f2) = _run(make_sim, 5), _run(make_sim, 5)
    assert s1 == s2
    assert all(np.array_equal(a, b) for a, b in zip(f1, f2, strict=True))


def test_different_seeds_differ_in_noise_only(make_sim) -> None:
    """Different seeds: same true motion, different odometry, SLAM and frame noise."""
    (s1, f1), (s2, f2) = _run(make_sim, 5), _run(make_sim, 6)
    assert [s[0] for s in s1] == [s[0] for s in s2]
    assert [s[1] for s in s1] != [s[1] for s in s2]
    assert [s[2] for s in s1] != [s[2] for s in s2]
    assert not np.array_equal(f1[-1], f2[-1])


# ---- API ---------------------------------------------------------------------------------------------


def test_start_overlapping_is_rejected(make_sim) -> None:
    """Starts overlapping an obstacle, the walls or another robot raise ValueError."""
    sim = make_sim(
        _world([Box((5.0, 5.0, 0.5), (1.0, 1.0, 1.0), 45.0), Cylinder((10.0, 10.0, 0.5), 0.3, 1.0)])
    )
    with pytest.raises(ValueError, match="obstacle 0"):
        sim.add_robot("r", Pose2D(5.0 + 0.7071 + 0.1, 5.0, 0.0))
    with pytest.raises(ValueError, match="obstacle 1"):
        sim.add_robot("r", Pose2D(10.45, 10.0, 0.0))
    with pytest.raises(ValueError, match="walls"):
        sim.add_robot("r", Pose2D(0.1, 10.0, 0.0))
    sim.add_robot("r", Pose2D(5.0 + 0.7071 + 0.2, 5.0, 0.0))
    with pytest.raises(ValueError, match="robot 'r'"):
        sim.add_robot("q", Pose2D(5.0 + 0.7071 + 0.4, 5.0, 0.0))
    with pytest.raises(ValueError, match="already exists"):
        sim.add_robot("r", Pose2D(15.0, 15.0, 0.0))


def test_low_sphere_blocks_but_high_box_does_not(make_sim) -> None:
    """Only obstacles within the robot's height block its footprint."""
    sim = make_sim(_world([Sphere((5.0, 5.0, 0.2), 0.3), Box((10.0, 10.0, 1.5), (1.0, 1.0, 0.5))]))
    with pytest.raises(ValueError, match="obstacle 0"):
        sim.add_robot("r", Pose2D(5.4, 5.0, 0.0))
    sim.add_robot("r", Pose2D(10.0, 10.0, 0.0))


def test_robot_bookkeeping(make_sim) -> None:
    """Names in spawn order, removal, unknown names and bad commands."""
    sim = make_sim(_world())
    sim.add_robot("b", Pose2D(2.0, 2.0, 0.0))
    sim.add_robot("a", Pose2D(4.0, 2.0, 0.0))
    assert sim.robot_names() == ["b", "a"]
    with pytest.raises(ValueError):
        sim.set_cmd_vel("a", math.nan, 0.0)
    with pytest.raises(ValueError):
        sim.set_cmd_vel("a", 0.0, math.inf)
    with pytest.raises(KeyError):
        sim.set_cmd_vel("zz", 0.0, 0.0)
    sim.remove_robot("b")
    assert sim.robot_names() == ["a"]
    for call in (sim.truth, sim.odometry, sim.slam_pose, sim.depth_frame, sim.remove_robot):
        with pytest.raises(KeyError):
            call("b")
    sim.add_robot("b", Pose2D(2.0, 2.0, 0.0))


def test_time_and_close(make_sim) -> None:
    """time_s counts fixed steps; close is idempotent."""
    sim = make_sim(_world())
    sim.step(12)
    assert sim.dt_s == pytest.approx(1 / 120) and sim.time_s == pytest.approx(0.1)
    sim.close()
    sim.close()


def test_two_sims_coexist(make_sim) -> None:
    """Two sims in one process do not share bodies."""
    a, b = make_sim(_world()), make_sim(_world())
    a.add_robot("r", Pose2D(2.0, 2.0, 0.0))
    b.add_robot("r", Pose2D(8.0, 8.0, 0.0))
    a.set_cmd_vel("r", 0.4, 0.0)
    a.step(120)
    b.step(120)
    assert a.truth("r").pose.x > 2.2 and b.truth("r").pose.as_tuple() == (8.0, 8.0, 0.0)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"physics_dt_s": 0.0},
        {"max_speed_mps": -1.0},
        {"robot_radius_m": math.nan},
        {"odom_trans_noise_frac": -0.1},
        {"raycaster": "magic"},
        {"physics_dt_s": 0.5},
    ],
)
def test_settings_validation(kwargs) -> None:
    """Bad settings raise ValueError naming the field."""
    with pytest.raises(ValueError, match=next(iter(kwargs))):
        SimSettings(**kwargs)


def test_bench_runs_and_reports() -> None:
    """bench_sim returns the figures for a short run (no timing assertions)."""
    world = _world([Box((6.0, 6.0, 0.5), (1.0, 1.0, 1.0))], size_m=10.0)
    world = World(
        world.name, "", world.arena, world.evaluation, world.obstacles, ((2.0, 2.0, 0.0), (3.0, 2.0, 90.0))
    )
    r = bench_sim(world, 2, sim_seconds=2.0)
    assert r["robots"] == 2 and r["sim_s"] == pytest.approx(2.0) and r["wall_s"] > 0 and r["rtf"] > 0
