"""The peek on hand-made maps: where the robot moves to look at an unknown corridor, and how often."""

from __future__ import annotations

import math

import pytest

from shared.geometry import Pose2D
from shared.mapping.voxel_map import VoxelMap
from shared.robot.peek import Peek
from tests.shared.robot.map_builders import RES, corridor_probe, free_box, wall_x

BACK_M, INTERVAL_S = 0.3, 6.0


def peek_on(vmap: VoxelMap) -> Peek:
    return Peek(corridor_probe(vmap), BACK_M, INTERVAL_S)


def test_it_backs_straight_up_when_the_way_back_is_known_free():
    vmap = VoxelMap(RES)
    free_box(vmap, -1.0, 0.3, -0.5, 0.5)
    route = peek_on(vmap).move(0.0, Pose2D())
    assert route.reverse
    assert route.waypoints == [pytest.approx((-BACK_M, 0.0))]


def test_with_the_way_back_unseen_it_turns_to_a_known_free_heading():
    """Only a strip to the robot's left is known free: it peeks forward along +y."""
    vmap = VoxelMap(RES)
    free_box(vmap, -0.3, 0.3, -0.3, 1.0)
    route = peek_on(vmap).move(0.0, Pose2D())
    assert not route.reverse
    assert route.waypoints == [pytest.approx((0.0, BACK_M), abs=1e-9)]


def test_a_wall_behind_makes_it_turn_as_well():
    vmap = VoxelMap(RES)
    free_box(vmap, -1.0, 1.0, -0.5, 1.0)
    wall_x(vmap, -0.35, -0.5, 1.0, from_x=1.0)
    (x, y), = peek_on(vmap).move(0.0, Pose2D()).waypoints
    assert math.hypot(x, y) == pytest.approx(BACK_M)
    assert x > -0.35 + 0.18  # not into the wall


def test_no_move_when_no_way_is_known_free():
    peek = peek_on(VoxelMap(RES))
    assert peek.move(0.0, Pose2D()) is None
    assert peek.may_peek(0.1, Pose2D())  # nothing was done, so nothing to wait for


def test_it_peeks_again_only_later_and_elsewhere():
    vmap = VoxelMap(RES)
    free_box(vmap, -1.0, 0.3, -0.5, 0.5)
    peek = peek_on(vmap)
    assert peek.may_peek(0.0, Pose2D())
    assert peek.move(0.0, Pose2D()) is not None
    peek.track(Pose2D(-BACK_M, 0.0, 0.0))  # it drove the peek
    moved = Pose2D(0.2, 0.0, 0.0)  # more than the 0.15 m minimum away
    assert not peek.may_peek(INTERVAL_S - 0.1, moved)  # too soon
    assert not peek.may_peek(INTERVAL_S + 1.0, Pose2D(0.1, 0.0, 0.0))  # too near
    assert peek.may_peek(INTERVAL_S, moved)


def test_a_peek_cut_short_lets_it_peek_again_from_the_same_place():
    """Another robot stopped the peek 0.1 m on (a third of its way): the floor it meant to see may never
    have come into view, so after the interval it may peek again from where it peeked."""
    vmap = VoxelMap(RES)
    free_box(vmap, -1.0, 0.3, -0.5, 0.5)
    peek = peek_on(vmap)
    assert peek.move(0.0, Pose2D()) is not None
    peek.track(Pose2D(-0.1, 0.0, 0.0))
    peek.track(Pose2D(0.0, 0.0, 0.0))  # back where it peeked
    assert not peek.may_peek(INTERVAL_S - 0.1, Pose2D())  # the interval still holds
    assert peek.may_peek(INTERVAL_S, Pose2D())
    peek.move(INTERVAL_S, Pose2D())
    peek.track(Pose2D(-0.2, 0.0, 0.0))  # this one got two thirds of the way
    assert not peek.may_peek(2.0 * INTERVAL_S + 1.0, Pose2D())

