"""Two robots whose paths cross, each stopped only by its look-ahead, never touch: the cause of the
8-robot collisions. Each robot hears of the other at 5 Hz (so its report is up to 0.2 s old) and its command
takes effect one control period late, as in the episode. Judged on the other robot's reported centre alone,
the look-ahead saw a robot driving into the corridor too late to brake; it now also watches the track that
robot may drive before it could stop (its velocity from its last two reports), the arc toward its own next
waypoint, and a bubble around itself."""

from __future__ import annotations

import math

import numpy as np

from shared.control.waypoint_follower import ControlLimits, Mode, Route, WaypointFollower
from shared.geometry import Pose2D
from shared.robot.look_ahead import LookAhead, LookAheadSettings
from shared.robot.neighbours import NeighbourTable, TrackSettings
from shared.robot.safety import Corridor

RADIUS_M = 0.18
CONTROL_DT_S = 0.05
STATE_PERIOD_S = 0.2
# Judged on the reported centre alone: no track ahead of the other robot, no bubble, as before the fix.
CENTRE_ONLY = LookAheadSettings(track=TrackSettings(lead_s=0.0, brake_mps2=1e9), robot_bubble_extra_m=-1.0)


class _FreeMap:
    """A probe on a map that is known free everywhere: only robots can stop the look-ahead."""

    def points(self, pose: Pose2D, direction: int, length_m: float) -> np.ndarray:
        return np.zeros((0, 2))

    def state(self, pts: np.ndarray) -> Corridor:
        return Corridor.CLEAR


def _closest_approach_m(crossing_deg: float, offset_m: float, settings: LookAheadSettings) -> float:
    """Drive r0 along +x through the origin and r1 through it at ``crossing_deg``, r1 ``offset_m`` later
    on its way; return the least centre distance over 20 s."""
    a = math.radians(crossing_deg)
    c, s = math.cos(a), math.sin(a)
    poses = [Pose2D(-3.0, 0.0, 0.0), Pose2D(-(3.0 + offset_m) * c, -(3.0 + offset_m) * s, a)]
    goals = [(3.0, 0.0), ((3.0 - offset_m) * c, (3.0 - offset_m) * s)]
    limits = ControlLimits()
    followers = [WaypointFollower(limits) for _ in poses]
    for f, g in zip(followers, goals, strict=True):
        f.follow(Route([g]))
    look = LookAhead(_FreeMap(), RADIUS_M, limits, settings)
    tables = [NeighbourTable(f"r{i}", Pose2D(), 2.0) for i in range(2)]
    late = [(0.0, 0.0), (0.0, 0.0)]
    closest, t = math.inf, 0.0
    for step in range(400):
        t = step * CONTROL_DT_S
        if step % round(STATE_PERIOD_S / CONTROL_DT_S) == 0:
            tables[1].report("r0", Pose2D(), poses[0], t)
            tables[0].report("r1", Pose2D(), poses[1], t)
        cmds = []
        for f, p, table in zip(followers, poses, tables, strict=True):
            d = f.mode.direction
            blocked = d != 0 and look.check(p, d, f.next_waypoint(p), table.live(t)).robot is not None
            back = f.mode is Mode.BACKWARD
            cmds.append(f.update(p, CONTROL_DT_S, blocked_ahead=blocked and not back,
                                 blocked_behind=blocked and back))
        for i, ((v, w), p) in enumerate(zip(late, poses, strict=True)):  # last period's command acts now
            step_m = v * CONTROL_DT_S
            poses[i] = Pose2D(p.x + step_m * math.cos(p.yaw), p.y + step_m * math.sin(p.yaw),
                              p.yaw + w * CONTROL_DT_S)
        late = cmds
        closest = min(closest, poses[0].distance_to(poses[1].x, poses[1].y))
    return closest


# Crossings at these angles (degrees between the paths), both robots reaching the crossing together.
CASES = [(40.0, 0.0), (45.0, 0.0), (55.0, 0.0), (90.0, 0.0), (130.0, -0.2), (20.0, 0.0)]


def test_judged_on_the_reported_centre_alone_crossing_robots_collide():
    """The reproduction: without the predicted track, crossings at 45 and 55 degrees end in contact."""
    closest = [_closest_approach_m(a, o, CENTRE_ONLY) for a, o in CASES[1:3]]
    assert max(closest) < 2 * RADIUS_M


def test_crossing_robots_keep_apart():
    """With the track, the arc and the bubble, no crossing brings the bodies within 5 cm of touching."""
    closest = [_closest_approach_m(a, o, LookAheadSettings()) for a, o in CASES]
    assert min(closest) > 2 * RADIUS_M + 0.05
