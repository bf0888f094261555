import math

import pytest

from shared.control.pose_fusion import MAX_POSE_PROPAGATION_S, FusionMode, PoseFusion
from shared.geometry import Pose2D


def test_delta_starts_at_zero():
    f = PoseFusion()
    f.on_odometry(Pose2D(1.0, 2.0, 0.5))
    assert f.fused() == Pose2D(1.0, 2.0, 0.5)


def test_hand_computed_componentwise_correction():
    f = PoseFusion(FusionMode.COMPONENTWISE)  # the thesis's arithmetic as written
    f.on_odometry(Pose2D(2.0, 1.0, 0.3))
    f.on_slam(Pose2D(2.5, 0.8, 0.2))  # Δ = (0.5, -0.2, -0.1)
    assert f.delta.as_tuple() == pytest.approx((0.5, -0.2, -0.1))
    f.on_odometry(Pose2D(3.0, 1.5, 0.4))
    assert f.fused().as_tuple() == pytest.approx((3.5, 1.3, 0.3))
    f.on_slam(Pose2D(3.4, 1.5, 0.4))  # new Δ = (0.4, 0, 0), replaces the old one
    f.on_odometry(Pose2D(4.0, 2.0, 1.0))
    assert f.fused().as_tuple() == pytest.approx((4.4, 2.0, 1.0))


def test_hand_computed_rigid_correction():
    f = PoseFusion()
    f.on_odometry(Pose2D(2.0, 1.0, 0.3))
    f.on_slam(Pose2D(2.5, 0.8, 0.2))  # the SLAM fix: yaw correction -0.1
    assert f.fused().as_tuple() == pytest.approx((2.5, 0.8, 0.2))
    f.on_odometry(Pose2D(3.0, 1.5, 0.4))  # odometry moved (1.0, 0.5): turned by -0.1 it is (1.0449, 0.3977)
    c, s = math.cos(-0.1), math.sin(-0.1)
    assert f.fused().as_tuple() == pytest.approx((2.5 + c * 1.0 - s * 0.5, 0.8 + s * 1.0 + c * 0.5, 0.3))


def test_rigid_fusion_follows_a_drifted_odometry_where_the_componentwise_sum_does_not():
    # The robot drives 0.2 m along +x; its wheel odometry has drifted 0.5 rad in yaw (100 m at 0.005 rad/m).
    truth = Pose2D(0.2, 0.0, 0.0)
    odom0, odom1 = Pose2D(0.0, 0.0, 0.5), Pose2D(0.2 * math.cos(0.5), 0.2 * math.sin(0.5), 0.5)
    fused = {}
    for mode in FusionMode:
        f = PoseFusion(mode)
        f.on_odometry(odom0)
        f.on_slam(Pose2D())  # the truth at the fix
        f.on_odometry(odom1)
        fused[mode] = f.fused()
    assert fused[FusionMode.RIGID].as_tuple() == pytest.approx(truth.as_tuple(), abs=1e-12)
    summed = fused[FusionMode.COMPONENTWISE]
    off_m = math.hypot(summed.x - truth.x, summed.y - truth.y)
    assert off_m > 0.09  # 2 sin(0.25) * 0.2 m = 9.9 cm: the componentwise sum moves the robot the wrong way


@pytest.mark.parametrize("mode", list(FusionMode))
def test_yaw_wraps_around(mode):
    f = PoseFusion(mode)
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


def test_fused_at_without_stamps_is_the_latest_pose():
    f = PoseFusion()
    f.on_odometry(Pose2D(1.0, 0.0, 0.0))
    assert f.fused_at(5.0) == f.fused()


@pytest.mark.parametrize("mode", list(FusionMode))
def test_fused_at_moves_the_odometry_by_its_twist_to_the_stamp(mode):
    f = PoseFusion(mode)
    f.on_odometry(Pose2D(0.0, 0.0, 0.0), stamp_s=10.0, v_mps=0.0, w_radps=1.2)
    f.on_slam(Pose2D(0.5, 0.0, 0.1))  # Δ = (0.5, 0, 0.1)
    p = f.fused_at(10.05)  # a frame taken one 20 Hz odometry period later, turning in place
    assert p.as_tuple() == pytest.approx((0.5, 0.0, 0.1 + 1.2 * 0.05))
    back = f.fused_at(9.95)
    assert back.yaw == pytest.approx(0.1 - 1.2 * 0.05)


def test_fused_at_follows_an_arc():
    f = PoseFusion()
    f.on_odometry(Pose2D(0.0, 0.0, 0.0), stamp_s=0.0, v_mps=1.0, w_radps=math.pi)
    p = f.fused_at(0.2)  # a constant twist drives a circle of radius v/ω: compare with the exact arc
    r, th = 1.0 / math.pi, math.pi * 0.2
    assert (p.x, p.y, p.yaw) == pytest.approx((r * math.sin(th), r * (1 - math.cos(th)), th), abs=1e-9)


def test_fused_at_caps_a_far_stamp_and_counts_it():
    f = PoseFusion()
    f.on_odometry(Pose2D(0.0, 0.0, 0.0), stamp_s=0.0, v_mps=1.0, w_radps=0.0)
    p = f.fused_at(100.0)
    assert p.x == pytest.approx(MAX_POSE_PROPAGATION_S)
    assert f.propagation_capped == 1
