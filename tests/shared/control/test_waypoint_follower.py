import math

import pytest

from shared.control.waypoint_follower import ControlLimits, Mode, Route, WaypointFollower
from shared.geometry import Pose2D, wrap_angle

DT = 0.05


def step(pose, v, w, dt=DT):
    """Unicycle integration (midpoint heading)."""
    yaw_mid = pose.yaw + 0.5 * w * dt
    return Pose2D(
        pose.x + v * math.cos(yaw_mid) * dt,
        pose.y + v * math.sin(yaw_mid) * dt,
        wrap_angle(pose.yaw + w * dt),
    )


def run(follower, pose, seconds, blocked=lambda t: False):
    """Simulate; return the final pose and the (t, mode, v, w) trace."""
    trace = []
    for i in range(int(seconds / DT)):
        t = i * DT
        v, w = follower.update(pose, DT, blocked_ahead=blocked(t))
        trace.append((t, follower.mode, v, w))
        pose = step(pose, v, w)
        if follower.done and abs(v) < 1e-9 and abs(w) < 1e-9:
            break
    return pose, trace


def test_idle_without_task():
    f = WaypointFollower(ControlLimits())
    assert f.done and f.mode == Mode.IDLE
    assert f.update(Pose2D(), DT) == (0.0, 0.0)


def test_rotates_in_place_first_when_facing_away():
    f = WaypointFollower(ControlLimits())
    f.set_path([(2.0, 0.0)])
    pose, trace = run(f, Pose2D(0.0, 0.0, math.pi), 1.0)
    assert trace[0][1] == Mode.ROTATE
    turning = [r for r in trace if r[1] == Mode.ROTATE]
    assert len(turning) > 5 and all(r[2] == 0.0 for r in turning)
    assert abs(pose.x) < 1e-6


def test_reaches_waypoints_in_simulation():
    f = WaypointFollower(ControlLimits())
    path = [(1.0, 0.0), (1.0, 1.0), (0.0, 1.5)]
    f.set_path(path)
    pose, trace = run(f, Pose2D(0.0, 0.0, 0.0), 60.0)
    assert f.done and f.remaining_waypoints == []
    assert pose.distance_to(*path[-1]) <= f.waypoint_tolerance_m + 0.02
    assert Mode.FORWARD in {r[1] for r in trace} and Mode.ROTATE in {r[1] for r in trace}


def test_respects_speed_and_acceleration_limits():
    lim = ControlLimits(
        max_speed_mps=0.3, max_yaw_rate_radps=0.8, max_accel_mps2=0.5, max_yaw_accel_radps2=1.5
    )
    f = WaypointFollower(lim)
    f.set_path([(3.0, 0.0), (3.0, -2.0), (-1.0, -1.0)])
    _, trace = run(f, Pose2D(0.0, 0.0, 2.0), 80.0)
    last_v = last_w = 0.0
    for _, _, v, w in trace:
        assert abs(v) <= lim.max_speed_mps + 1e-12 and abs(w) <= lim.max_yaw_rate_radps + 1e-12
        assert abs(v - last_v) <= lim.max_accel_mps2 * DT + 1e-12
        assert abs(w - last_w) <= lim.max_yaw_accel_radps2 * DT + 1e-12
        last_v, last_w = v, w
    assert max(v for _, _, v, _ in trace) == pytest.approx(lim.max_speed_mps)


def test_stops_when_blocked_ahead_but_may_rotate():
    lim = ControlLimits()
    f = WaypointFollower(lim)
    f.set_path([(5.0, 0.0)])
    _, trace = run(f, Pose2D(), 8.0, blocked=lambda t: t >= 3.0)
    before = [v for t, _, v, _ in trace if t < 3.0]
    after = [v for t, _, v, _ in trace if t >= 3.0]
    assert before[-1] == pytest.approx(lim.max_speed_mps)
    assert all(b <= a for a, b in zip(after[:-1], after[1:], strict=True))
    stop_steps = math.ceil(lim.max_speed_mps / (lim.max_accel_mps2 * DT))
    assert all(v == 0.0 for v in after[stop_steps:])
    assert not f.done
    f.rotate_by(1.0)
    assert f.update(Pose2D(), DT, blocked_ahead=True)[1] > 0.0


def test_backward_mode_reverses_along_path():
    f = WaypointFollower(ControlLimits())
    f.set_path([(-0.8, 0.0)], reverse=True)
    pose, trace = run(f, Pose2D(0.0, 0.0, 0.0), 20.0)
    assert trace[0][1] == Mode.BACKWARD
    assert all(v <= 0.0 for _, _, v, _ in trace)
    assert pose.distance_to(-0.8, 0.0) <= f.waypoint_tolerance_m + 0.02
    assert abs(pose.yaw) < 0.1  # it backed up without turning round


def test_blocked_ahead_allows_backing_out():
    f = WaypointFollower(ControlLimits())
    f.set_path([(-0.5, 0.0)], reverse=True)
    v, _ = f.update(Pose2D(), DT, blocked_ahead=True)
    assert v < 0.0


def test_blocked_behind_stops_backing_but_not_driving_forward():
    f = WaypointFollower(ControlLimits())
    f.set_path([(-0.5, 0.0)], reverse=True)
    for _ in range(20):
        v, _ = f.update(Pose2D(), DT)
    assert v < 0.0
    for _ in range(40):  # brakes at max_accel, then stays stopped
        v, _ = f.update(Pose2D(), DT, blocked_behind=True)
    assert v == 0.0
    f.set_path([(0.5, 0.0)])
    assert f.update(Pose2D(), DT, blocked_behind=True)[0] > 0.0


@pytest.mark.parametrize("angle", [2 * math.pi, -math.pi / 2, 0.01])
def test_rotate_by_turns_the_requested_angle(angle):
    f = WaypointFollower(ControlLimits())
    f.rotate_by(angle)
    pose = Pose2D(0.0, 0.0, 0.5)
    turned = 0.0
    for _ in range(400):
        v, w = f.update(pose, DT)
        assert v == 0.0
        new = step(pose, v, w)
        turned += wrap_angle(new.yaw - pose.yaw)
        pose = new
        if f.done and w == 0.0:
            break
    assert f.done
    assert turned == pytest.approx(angle, abs=0.06)


def test_clear_brakes_to_idle():
    f = WaypointFollower(ControlLimits())
    f.set_path([(5.0, 0.0)])
    pose, _ = run(f, Pose2D(), 2.0)
    v_before = f.last_command[0]
    f.clear()
    assert f.done
    v, _ = f.update(pose, DT)
    assert v == pytest.approx(v_before - f.limits.max_accel_mps2 * DT) and f.mode == Mode.IDLE


def test_mode_direction_is_the_sign_of_the_drive():
    assert [m.direction for m in (Mode.FORWARD, Mode.BACKWARD, Mode.ROTATE, Mode.IDLE)] == [1, -1, 0, 0]


def test_following_a_route_is_setting_its_path():
    f = WaypointFollower()
    f.follow(Route([(-1.0, 0.0)], reverse=True))
    assert f.remaining_waypoints == [(-1.0, 0.0)]
    v, _ = f.update(Pose2D(), DT)
    assert v < 0.0 and f.mode is Mode.BACKWARD


def test_the_next_waypoint_is_the_first_beyond_the_tolerance():
    """A fresh plan starts at the robot's own cell; the waypoint it drives toward is the one after."""
    f = WaypointFollower()
    pose = Pose2D(0.0, 0.0, 0.0)
    assert f.next_waypoint(pose) is None
    f.set_path([(0.03, 0.0), (1.0, 0.0), (2.0, 0.0)])
    assert f.next_waypoint(pose) == (1.0, 0.0)
    assert f.next_waypoint(Pose2D(1.0, 0.05, 0.0)) == (0.03, 0.0)  # in order: the first is still ahead
    f.set_path([(1.0, 0.0), (2.0, 0.0)])
    assert f.next_waypoint(Pose2D(1.0, 0.05, 0.0)) == (2.0, 0.0)
    f.set_path([(2.0, 0.0)])
    assert f.next_waypoint(Pose2D(2.0, 0.0, 0.0)) is None


def test_align_turns_in_place_to_face_the_next_waypoint_exactly_then_drives_on():
    f = WaypointFollower()
    f.set_path([(2.0, 0.0)])
    pose = Pose2D(0.0, 0.0, 0.3)  # within the heading tolerance: it would drive on at an angle
    assert f.update(pose, 0.05)[0] > 0.0 and f.mode is Mode.FORWARD and not f.aligned(pose)
    f.align()
    yaw = 0.3
    for _ in range(200):
        v, w = f.update(Pose2D(0.0, 0.0, yaw), 0.05)
        if f.mode is not Mode.ROTATE:
            break
        yaw += w * 0.05
    assert abs(yaw) <= WaypointFollower.ROTATION_TOLERANCE_RAD + 0.05 and f.aligned(Pose2D(0.0, 0.0, yaw))
    assert f.mode is Mode.FORWARD
    f.set_path([(0.0, 2.0)])  # a new path drops the request
    assert not f._align
