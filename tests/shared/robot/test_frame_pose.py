"""A depth frame is integrated where the robot was when the frame was taken, not where the last odometry
(up to a period older) left it: turning at 1.2 rad/s, a 20 Hz odometry period is 3.4°."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from shared.control.pose_fusion import FusionMode
from shared.geometry import Aabb, Pose2D
from shared.robot.robot_system import RobotConfig, RobotSystem
from shared.strategies.oens import Oens

TURN_RADPS = 1.2
ODOM_PERIOD_S = 0.05


def robot() -> RobotSystem:
    """Return a robot at the origin with no simulator."""
    return RobotSystem(RobotConfig("r1", Pose2D(), Aabb((-3.0, -3.0, 0.0), (3.0, 3.0, 0.5))), Oens())


def no_returns(r: RobotSystem) -> np.ndarray:
    """Return a frame of max-range readings (nothing seen) for ``r``'s sensor."""
    return np.full(r.cfg.sensor.n_rays, r.cfg.sensor.max_range_m + 1.0)


def test_a_frame_taken_after_the_last_odometry_is_placed_at_its_stamp():
    r = robot()
    r.on_odometry(Pose2D(1.0, 0.0, 0.3), stamp_s=2.0, v_mps=0.0, w_radps=TURN_RADPS)
    frame = r.on_depth(2.0 + ODOM_PERIOD_S, no_returns(r))
    assert frame.pose.yaw == pytest.approx(0.3 + TURN_RADPS * ODOM_PERIOD_S)
    assert r.pose.yaw == pytest.approx(0.3)  # the control pose stays the odometry's


def test_a_frame_taken_with_the_odometry_is_placed_at_it():
    r = robot()
    r.on_odometry(Pose2D(1.0, 0.5, -0.2), stamp_s=2.0, v_mps=0.4, w_radps=TURN_RADPS)
    frame = r.on_depth(2.0, no_returns(r))
    assert frame.pose.as_tuple() == pytest.approx((1.0, 0.5, -0.2))


def test_the_frame_origin_follows_the_stamped_pose():
    r = robot()
    r.on_odometry(Pose2D(0.0, 0.0, 0.0), stamp_s=0.0, v_mps=0.0, w_radps=TURN_RADPS)
    frame = r.on_depth(ODOM_PERIOD_S, no_returns(r))
    yaw = TURN_RADPS * ODOM_PERIOD_S
    fwd = r.cfg.sensor.mount_forward_m
    assert frame.origin[:2] == pytest.approx([fwd * math.cos(yaw), fwd * math.sin(yaw)])



def drifted_frame_pose(fusion: FusionMode) -> Pose2D:
    """Return the pose of a frame taken 0.45 s after a SLAM fix while driving along +x at 0.4 m/s, with the
    odometry heading 0.5 rad off the truth (100 m at the sim's 0.005 rad/m)."""
    drift_rad, v_mps, dt_s = 0.5, 0.4, 0.45  # dt_s: a 2 Hz SLAM period, less a step
    r = RobotSystem(replace(robot().cfg, fusion=fusion), Oens())
    r.on_odometry(Pose2D(3.0, 2.0, drift_rad), stamp_s=10.0, v_mps=v_mps)
    r.on_slam(Pose2D(1.0, 0.0, 0.0))  # the truth at the fix
    step_m = v_mps * dt_s
    r.on_odometry(Pose2D(3.0 + step_m * math.cos(drift_rad), 2.0 + step_m * math.sin(drift_rad), drift_rad),
                  stamp_s=10.0 + dt_s, v_mps=v_mps)
    return r.on_depth(10.0 + dt_s, no_returns(r)).pose


def test_a_frame_after_a_slam_fix_is_placed_on_the_true_path_when_the_odometry_yaw_has_drifted():
    truth = (1.0 + 0.4 * 0.45, 0.0, 0.0)
    assert drifted_frame_pose(FusionMode.RIGID).as_tuple() == pytest.approx(truth, abs=1e-9)
    summed = drifted_frame_pose(FusionMode.COMPONENTWISE)  # the thesis's sum: 8.9 cm off after 18 cm
    assert math.hypot(summed.x - truth[0], summed.y - truth[1]) > 0.08
