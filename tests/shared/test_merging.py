"""Map merging: eq. 4.1 frame transforms and the filter that keeps robots out of the static map."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shared.geometry import Pose2D
from shared.merging import CloudFrame, near_robots, relative_transform, split_robot_hits

ROOT0 = Pose2D(1.0, 2.0, math.radians(30))  # initial poses in the fleet (world) frame
R2_0 = Pose2D(-3.0, 0.5, math.radians(-120))


def _frame(robot: str = "r2") -> CloudFrame:
    return CloudFrame(
        robot,
        4,
        1.5,
        np.array([0.05, 0.0, 0.35]),
        np.array([[1.0, 0.5, 0.2], [2.0, -1.0, 0.4]]),
        np.array([[3.0, 0.0, 0.35]]),
        Pose2D(0.0, 0.0, 0.0),
    )


def test_relative_transform_agrees_with_the_fleet_frame():
    T = relative_transform(ROOT0, R2_0)
    p_r2 = np.array([[0.7, -0.4, 0.3]])
    via_root = ROOT0.transform_points(T.transform_points(p_r2))
    direct = R2_0.transform_points(p_r2)
    np.testing.assert_allclose(via_root, direct, atol=1e-12)


def test_relative_transform_of_the_root_itself_is_identity():
    assert relative_transform(ROOT0, ROOT0).as_tuple() == pytest.approx((0.0, 0.0, 0.0), abs=1e-12)


def test_frame_round_trip_robot_to_root_and_back():
    T = relative_transform(ROOT0, R2_0)
    f = _frame()
    back = f.transformed(T).transformed(T.inverse())
    np.testing.assert_allclose(back.origin, f.origin, atol=1e-12)
    np.testing.assert_allclose(back.hits, f.hits, atol=1e-12)
    np.testing.assert_allclose(back.ends, f.ends, atol=1e-12)
    assert back.pose.as_tuple() == pytest.approx(f.pose.as_tuple(), abs=1e-12)
    assert (back.robot, back.seq, back.stamp_s) == (f.robot, f.seq, f.stamp_s)


def test_transformed_frame_moves_every_part():
    T = Pose2D(10.0, 0.0, math.pi / 2)
    f = _frame().transformed(T)
    np.testing.assert_allclose(f.origin, [10.0, 0.05, 0.35], atol=1e-12)
    np.testing.assert_allclose(f.hits, [[9.5, 1.0, 0.2], [11.0, 2.0, 0.4]], atol=1e-12)
    np.testing.assert_allclose(f.ends, [[10.0, 3.0, 0.35]], atol=1e-12)
    assert f.pose.as_tuple() == pytest.approx((10.0, 0.0, math.pi / 2))


def test_split_robot_hits_turns_hits_on_a_robot_into_free_ends():
    origin = np.array([0.0, 0.0, 0.35])
    hits = np.array([[2.0, 0.0, 0.3], [2.1, 0.1, 0.1], [2.0, 0.0, 0.8], [0.0, 3.0, 0.3]])
    static, free_ends = split_robot_hits(origin, hits, [(2.2, 0.0)], 0.3, 0.55)
    np.testing.assert_array_equal(static, hits[[2, 3]])  # above the robot, and elsewhere
    assert len(free_ends) == 2
    # Pulled back 0.1 m along the ray, towards the sensor.
    d = np.linalg.norm(hits[:2] - origin, axis=1)
    np.testing.assert_allclose(np.linalg.norm(free_ends - origin, axis=1), d - 0.1, atol=1e-6)
    np.testing.assert_allclose(np.cross(free_ends - origin, hits[:2] - origin), 0.0, atol=1e-6)


def test_split_robot_hits_without_robots_keeps_everything():
    hits = np.array([[1.0, 0.0, 0.3]])
    static, free_ends = split_robot_hits(np.zeros(3), hits, [], 0.3, 0.55)
    np.testing.assert_array_equal(static, hits)
    assert free_ends.shape == (0, 3)
    static, free_ends = split_robot_hits(np.zeros(3), hits, [(5.0, 5.0)], 0.3, 0.55)
    np.testing.assert_array_equal(static, hits)
    assert free_ends.shape == (0, 3)


def test_near_robots_finds_a_robot_just_outside_the_points_box():
    points = np.array([[1.0, 0.0, 0.2], [1.2, 0.1, 0.3], [5.0, 0.0, 0.2]])
    # The robot at (1.2, 0.35) is outside the box of the points (y <= 0.1) but within 0.3 m of one.
    near = near_robots(points, [(1.2, 0.35), (9.0, 9.0)], 0.3, 0.55)
    assert near.tolist() == [False, True, False]
    assert not near_robots(np.zeros((0, 3)), [(0.0, 0.0)], 0.3, 0.55).any()
    assert not near_robots(points, [], 0.3, 0.55).any()
