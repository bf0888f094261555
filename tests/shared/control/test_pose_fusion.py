import math

import pytest

from shared.control.pose_fusion import PoseFusion
from shared.geometry import Pose2D


def test_delta_starts_at_zero():
    f = PoseFusion()
    f.on_odometry(Pose2D(1.0, 2.0, 0.5))
    assert f.fused() == Pose2D(1.0, 2.0, 0.5)


def test_hand_computed_correction():
    f = PoseFusion()
    f.on_odometry(Pose2D(2.0, 1.0, 0.3))
    f.on_slam(Pose2D(2.5, 0.8, 0.2))  # Δ = (0.5, -0.2, -0.1)
    assert f.delta.as_tuple() == pytest.approx((0.5, -0.2, -0.1))
    f.on_odometry(Pose2D(3.0, 1.5, 0.4))
    assert f.fused().as_tuple() == pytest.approx((3.5, 1.3, 0.3))
    f.on_slam(Pose2D(3.4, 1.5, 0.4))  # new Δ = (0.4, 0, 0), replaces the old one
    f.on_odometry(Pose2D(4.0, 2.0, 1.0))
    assert f.fused().as_tuple() == pytest.approx((4.4, 2.0, 1.0))


def test_yaw_wraps_around():
    f = PoseFusion()
    f.on_odometry(Pose2D(0.0, 0.0, 3.0))
    f.on_slam(Pose2D(0.0, 0.0, -3.0))  # -3 - 3 = -6 -> 2π - 6 ≈ 0.2832
    assert f.delta.yaw == pytest.approx(2 * math.pi - 6.0)
    f.on_odometry(Pose2D(0.0, 0.0, 3.1))  # 3.1 + 0.2832 = 3.3832 -> 3.3832 - 2π ≈ -2.9
    assert f.fused().yaw == pytest.approx(3.1 + 2 * math.pi - 6.0 - 2 * math.pi)
    assert -math.pi <= f.fused().yaw < math.pi


def test_slam_before_odometry_uses_zero_odometry():
    f = PoseFusion()
    f.on_slam(Pose2D(1.0, 1.0, 1.0))
    assert f.fused() == Pose2D(1.0, 1.0, 1.0)
