"""Boundary: an area box in some frame seen from a robot's frame (rotated), masks and widening (Fig. 4.15)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shared.boundary import Boundary
from shared.geometry import Aabb, Pose2D

BOX = Aabb((0.0, 0.0, 0.0), (2.0, 1.0, 0.5))


def test_aabb_local_of_an_unrotated_box_is_the_box_shifted():
    b = Boundary(BOX, Pose2D(1.0, -2.0, 0.0))
    a = b.aabb_local()
    assert a.lo == pytest.approx((1.0, -2.0, 0.0))
    assert a.hi == pytest.approx((3.0, -1.0, 0.5))


def test_aabb_local_of_a_box_turned_90_degrees_swaps_the_sides():
    a = Boundary(BOX, Pose2D(0.0, 0.0, math.pi / 2)).aabb_local()
    # (x, y) -> (-y, x): x spans [-1, 0], y spans [0, 2]; z is untouched.
    assert a.lo == pytest.approx((-1.0, 0.0, 0.0), abs=1e-9)
    assert a.hi == pytest.approx((0.0, 2.0, 0.5), abs=1e-9)


def test_aabb_local_of_a_box_turned_45_degrees_bounds_all_corners():
    T = Pose2D(0.5, 0.5, math.pi / 4)
    a = Boundary(BOX, T).aabb_local()
    corners = T.transform_points(np.array([[0, 0], [2, 0], [0, 1], [2, 1]], dtype=float))
    assert a.lo[:2] == pytest.approx(tuple(corners.min(axis=0)))
    assert a.hi[:2] == pytest.approx(tuple(corners.max(axis=0)))
    # A 45° turn makes the bound strictly larger than the box itself.
    assert a.size[0] * a.size[1] > 2.0 * 1.0 + 0.5


def test_contains_xy_follows_the_rotated_area_not_its_bound():
    T = Pose2D(0.0, 0.0, math.pi / 4)
    b = Boundary(BOX, T)
    inside = T.transform_points(np.array([[1.0, 0.5], [0.1, 0.1], [1.9, 0.9]]))
    outside = T.transform_points(np.array([[1.0, 1.2], [-0.1, 0.5], [2.1, 0.5]]))
    assert b.contains_xy(inside).all()
    assert not b.contains_xy(outside).any()
    # A point inside the local AABB but outside the turned box: the bound's corner.
    a = b.aabb_local()
    corner = np.array([[a.hi[0] - 0.01, a.lo[1] + 0.01]])
    assert not b.contains_xy(corner)[0]


def test_contains_xy_accepts_3d_points():
    b = Boundary(BOX)
    assert b.contains_xy(np.array([[1.0, 0.5, 99.0]]))[0]


def test_column_mask_marks_cells_by_their_centres():
    b = Boundary(Aabb((0.0, 0.0, 0.0), (0.3, 0.2, 1.0)))
    mask = b.column_mask(np.array([0.0, 0.0, 0.0]), 0.1, (5, 4))
    expected = np.zeros((5, 4), dtype=bool)
    expected[:3, :2] = True  # centres 0.05, 0.15, 0.25 in x and 0.05, 0.15 in y
    assert mask.shape == (5, 4)
    np.testing.assert_array_equal(mask, expected)


def test_column_mask_of_a_rotated_area_is_rotated():
    # The 2 x 1 box turned 90°: locally it spans x in [-1, 0], y in [0, 2].
    b = Boundary(BOX, Pose2D(0.0, 0.0, math.pi / 2))
    mask = b.column_mask(np.array([-2.0, -1.0]), 0.5, (8, 8))
    xs = -2.0 + (np.arange(8) + 0.5) * 0.5
    ys = -1.0 + (np.arange(8) + 0.5) * 0.5
    expected = ((xs >= -1.0) & (xs <= 0.0))[:, None] & ((ys >= 0.0) & (ys <= 2.0))[None, :]
    np.testing.assert_array_equal(mask, expected)
    assert mask.sum() == 2 * 4


def test_widened_to_a_goal_inside_leaves_the_boundary_unchanged():
    b = Boundary(BOX, Pose2D(1.0, 1.0, 0.3))
    x, y = b.T_local_box.transform_point(1.0, 0.5)  # the box's centre, in the local frame
    assert b.widened_to(x, y, 0.2) is b


def test_widened_to_a_goal_near_the_edge_grows_so_the_margin_fits():
    b = Boundary(BOX)
    w = b.widened_to(1.95, 0.5, 0.2)  # inside, but the 0.2 m margin square is not
    assert w.box.hi[0] == pytest.approx(2.15)
    assert w.box.lo == pytest.approx(BOX.lo)


def test_widened_to_a_goal_outside_includes_it_with_the_margin():
    T = Pose2D(-1.0, 2.0, math.pi / 2)
    b = Boundary(BOX, T)
    goal_box = (3.0, -1.0)  # outside the box on both axes, given in the box's frame
    gx, gy = T.transform_point(*goal_box)
    w = b.widened_to(gx, gy, 0.5)
    assert w.T_local_box == T
    assert w.box.lo == pytest.approx((0.0, -1.5, 0.0))
    assert w.box.hi == pytest.approx((3.5, 1.0, 0.5))
    assert w.contains_xy(np.array([[gx, gy]]))[0]
    assert w.box.contains(*goal_box, margin_m=-0.5 + 1e-9)
    # The original boundary did not hold it.
    assert not b.contains_xy(np.array([[gx, gy]]))[0]
