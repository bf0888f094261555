"""The look-ahead: on hand-made maps, what the LookAhead guard sees in the corridor ahead; then in both
directions on a RobotSystem with no simulator (another robot behind a robot that backs up stops it, as one
ahead stops it driving forward)."""

from __future__ import annotations

import pytest

from shared.control.waypoint_follower import ControlLimits
from shared.geometry import Aabb, Pose2D
from shared.mapping.voxel_map import VoxelMap
from shared.robot.look_ahead import LookAhead, Verdict
from shared.robot.neighbours import Neighbour
from shared.robot.robot_system import Phase, RobotConfig, RobotSystem
from shared.robot.safety import Corridor, SweptArea
from shared.strategies.oens import Oens
from tests.shared.robot.map_builders import RADIUS_M, RES, corridor_probe, free_box, wall_x, wall_y

DT = 0.05
FAR_WP = (1.5, 0.0)  # a waypoint beyond the braking distance, straight ahead of the origin


def free_strip() -> VoxelMap:
    """A known-free strip along x, 1 m wide, around the origin."""
    vmap = VoxelMap(RES)
    free_box(vmap, -1.0, 2.0, -0.5, 0.5)
    return vmap


def guard(vmap: VoxelMap, swept: SweptArea | None = None) -> LookAhead:
    return LookAhead(corridor_probe(vmap, swept), RADIUS_M, ControlLimits())


def robot(name: str, x: float, y: float) -> tuple[str, Neighbour]:
    return name, Neighbour((x, y), 0.0)


# ---- the LookAhead guard on hand-made maps ----------------------------------------------------------


def test_the_corridor_reaches_the_braking_distance_or_the_next_waypoint():
    la, lim = guard(VoxelMap(RES)), ControlLimits()
    stop_m = lim.max_speed_mps**2 / (2.0 * lim.max_accel_mps2)
    assert la.length_m(Pose2D(), FAR_WP) == pytest.approx(RADIUS_M + stop_m + 0.1)
    assert la.length_m(Pose2D(), (0.05, 0.0)) == pytest.approx(RADIUS_M + 0.05 + 0.05)
    assert la.length_m(Pose2D(), None) == pytest.approx(RADIUS_M + 0.05)


def test_a_known_free_corridor_is_clear():
    assert guard(free_strip()).check(Pose2D(), 1, FAR_WP, []) == Verdict(Corridor.CLEAR)


def test_a_wall_within_the_braking_distance_blocks():
    vmap = free_strip()
    wall_x(vmap, 0.35, -0.5, 0.5, from_x=-1.0)
    assert guard(vmap).check(Pose2D(), 1, FAR_WP, []) == Verdict(Corridor.BLOCKED)


def test_a_wall_beyond_the_next_waypoint_does_not_block():
    vmap = free_strip()
    wall_x(vmap, 0.35, -0.5, 0.5, from_x=-1.0)
    assert guard(vmap).check(Pose2D(), 1, (0.05, 0.0), []).state is Corridor.CLEAR


def test_the_corridor_toward_the_next_waypoint_is_watched_while_turning():
    """Facing +x with the next waypoint to the left: a wall on the left blocks, none ahead."""
    vmap = free_strip()
    wall_y(vmap, 0.35, -0.5, 0.5, from_y=-0.5)
    la = guard(vmap)
    assert la.check(Pose2D(), 1, FAR_WP, []).state is Corridor.CLEAR
    assert la.check(Pose2D(), 1, (0.0, 1.5), []).state is Corridor.BLOCKED


def test_an_unseen_corridor_is_unknown_unless_the_body_swept_it():
    assert guard(VoxelMap(RES)).check(Pose2D(), 1, FAR_WP, []).state is Corridor.UNKNOWN
    swept = SweptArea(RES, 0.25)  # wider than the corridor's 0.2 m half-width: it covers it all
    for k in range(12):
        swept.add(0.05 * k, 0.0)
    assert guard(VoxelMap(RES), swept).check(Pose2D(), 1, FAR_WP, []).state is Corridor.CLEAR


def test_the_nearest_robot_in_the_corridor_is_named():
    la = guard(free_strip())
    v = la.check(Pose2D(), 1, FAR_WP, [robot("r2", 0.55, 0.0), robot("r3", 0.35, 0.1)])
    assert v == Verdict(Corridor.BLOCKED, "r3")


def test_robots_beside_or_behind_the_corridor_are_not_in_the_way():
    la = guard(free_strip())
    # Centres 0.46 m (two radii + 0.1 m) or more off the axis pass.
    assert la.check(Pose2D(), 1, FAR_WP, [robot("r2", 0.4, 0.47)]).robot is None
    assert la.check(Pose2D(), 1, FAR_WP, [robot("r2", -0.4, 0.0)]).robot is None
    assert la.check(Pose2D(), -1, (-1.5, 0.0), [robot("r2", -0.4, 0.0)]).robot == "r2"


# ---- on a RobotSystem ------------------------------------------------------------------------------


def backing_robot(other_xy: tuple[float, float] | None, seen_behind: bool = True) -> list[float]:
    """Return the speeds of a robot at the origin backing toward (-1, 0), with a neighbour at ``other_xy``;
    the floor behind it is known free when ``seen_behind``."""
    return backing_run(other_xy, seen_behind)[1]


def backing_run(other_xy: tuple[float, float] | None, seen_behind: bool) -> tuple[RobotSystem, list[float],
                                                                                  list[float]]:
    """Return the robot of ``backing_robot``, its speeds and its turn rates."""
    r = RobotSystem(RobotConfig("r1", Pose2D(), Aabb((-3.0, -3.0, 0.0), (3.0, 3.0, 0.5))), Oens())
    if seen_behind:
        free_box(r.map, -1.5, 0.5, -0.5, 0.5)
    r.on_odometry(Pose2D())
    r.phase = Phase.BACKOUT
    r.follower.set_path([(-1.0, 0.0)], reverse=True)
    speeds, turns = [], []
    for k in range(40):
        if other_xy is not None:
            r.on_neighbour("r2", Pose2D(), Pose2D(*other_xy), k * DT)
        v, w = r.tick(k * DT, DT)
        speeds.append(v)
        turns.append(w)
    return r, speeds, turns


def test_backing_up_goes_on_when_nothing_is_behind():
    assert min(backing_robot(None)) < -0.05


def test_a_robot_behind_stops_the_backing_robot():
    speeds = backing_robot((-0.6, 0.0))
    assert speeds[-1] == 0.0
    assert min(speeds) > -0.05  # at most a tick or two of motion before the look-ahead sees it


def test_a_robot_does_not_back_into_floor_it_has_not_seen_it_turns_to_face_it():
    """Nothing known behind (its sensor looks ahead): no backward motion beyond a tick; it turns in place to
    face the way instead, and drives that path forwards (hostel-unseen, burgard, 2 robots, seed 1)."""
    r, speeds, turns = backing_run(None, seen_behind=False)
    assert min(speeds) > -0.05
    assert max(abs(w) for w in turns) > 0.1
    assert r.faced_unseen_way >= 1 and not r.follower.reversing
    assert r.follower.remaining_waypoints == [(-1.0, 0.0)]


def test_a_robot_ahead_does_not_stop_backing():
    assert min(backing_robot((0.6, 0.0))) < -0.05
