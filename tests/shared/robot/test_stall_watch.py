"""The stall watch: pushing without moving for ``stall_s``, and the back-off away from what it pushes."""

from __future__ import annotations

import pytest

from shared.geometry import Pose2D
from shared.robot.stall_watch import StallSettings, StallWatch

DT, STALL_S = 0.05, 1.5


def push(watch: StallWatch, poses, v_mps: float, t0: float = 0.0) -> list[float]:
    """Feed one pose per step with the speed command ``v_mps``; return the times a stall was reported."""
    return [t0 + k * DT for k, p in enumerate(poses) if watch.update(t0 + k * DT, p, v_mps)]


def test_pushing_in_place_stalls_after_stall_s_and_then_starts_afresh():
    stalls = push(StallWatch(STALL_S), [Pose2D()] * 80, 0.3)
    assert stalls == [pytest.approx(STALL_S), pytest.approx(2 * STALL_S + DT)]


def test_moving_is_no_stall():
    poses = [Pose2D(0.02 * k, 0.0, 0.0) for k in range(80)]  # 0.4 m/s, beyond 0.03 m per reference
    assert push(StallWatch(STALL_S), poses, 0.3) == []


def test_creeping_forward_is_still_a_stall():
    poses = [Pose2D(0.0005 * k, 0.0, 0.0) for k in range(40)]  # 1 cm/s: under 0.03 m in 1.5 s
    assert push(StallWatch(STALL_S), poses, 0.3) == [pytest.approx(STALL_S)]


def test_a_slow_command_is_no_pushing_and_resets_the_watch():
    watch = StallWatch(STALL_S)
    assert push(watch, [Pose2D()] * 20, 0.3) == []  # 1 s of pushing
    assert not watch.update(1.0, Pose2D(), StallSettings().min_speed_mps / 2)
    assert push(watch, [Pose2D()] * 20, 0.3, t0=1.05) == []  # another 1 s: no stall yet


def test_it_backs_off_against_the_command():
    watch, d = StallWatch(STALL_S), StallSettings().back_off_m
    ahead = watch.back_off(Pose2D(1.0, 1.0, 0.0), 0.3)
    assert ahead.reverse and ahead.waypoints == [pytest.approx((1.0 - d, 1.0))]
    behind = watch.back_off(Pose2D(1.0, 1.0, 0.0), -0.3)
    assert not behind.reverse and behind.waypoints == [pytest.approx((1.0 + d, 1.0))]
