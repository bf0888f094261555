"""Planar transforms and boxes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shared.geometry import Aabb, Pose2D, wrap_angle


@pytest.mark.parametrize(
    ("a", "expected"),
    [
        (0.0, 0.0),
        (math.pi, -math.pi),
        (-math.pi, -math.pi),
        (3 * math.pi / 2, -math.pi / 2),
        (7.0, 7.0 - 2 * math.pi),
    ],
)
def test_wrap_angle(a, expected):
    assert wrap_angle(a) == pytest.approx(expected)


def test_compose_moves_then_turns():
    a = Pose2D(1.0, 2.0, math.pi / 2)
    b = Pose2D(1.0, 0.0, math.pi / 2)
    c = a.compose(b)
    assert (c.x, c.y) == pytest.approx((1.0, 3.0))
    assert c.yaw == pytest.approx(-math.pi)  # pi wraps to -pi


def test_inverse_composes_to_identity_both_ways():
    a = Pose2D(-0.7, 3.1, 2.5)
    for c in (a.compose(a.inverse()), a.inverse().compose(a)):
        assert c.as_tuple() == pytest.approx((0.0, 0.0, 0.0), abs=1e-12)


def test_transform_points_matches_compose_and_keeps_z():
    T = Pose2D(0.5, -1.0, 0.8)
    pts = np.array([[1.0, 2.0, 0.3], [-1.5, 0.25, 1.1]])
    out = T.transform_points(pts)
    for p, q in zip(pts, out, strict=True):
        c = T.compose(Pose2D(p[0], p[1], 0.0))
        assert q[:2] == pytest.approx((c.x, c.y))
        assert q[2] == p[2]
        assert T.transform_point(p[0], p[1]) == pytest.approx((c.x, c.y))
    back = T.inverse().transform_points(out)
    np.testing.assert_allclose(back, pts, atol=1e-12)
    assert pts[0, 0] == 1.0  # the input is not modified


def test_distance_to():
    assert Pose2D(1.0, 1.0, 2.0).distance_to(4.0, 5.0) == pytest.approx(5.0)


def test_aabb_rejects_bad_corners():
    with pytest.raises(ValueError):
        Aabb((0.0, 0.0, 0.0), (1.0, 0.0, 1.0))
    with pytest.raises(ValueError):
        Aabb((0.0, 0.0), (1.0, 1.0))
    with pytest.raises(ValueError):
        Aabb((0.0, 0.0, 0.0), (math.nan, 1.0, 1.0))


def test_aabb_contains_with_margin_and_z():
    b = Aabb((0.0, 0.0, 0.0), (2.0, 1.0, 0.5))
    assert b.contains(1.0, 0.5)
    assert b.contains(2.0, 1.0)  # closed
    assert not b.contains(2.1, 0.5)
    assert b.contains(2.1, 0.5, margin_m=0.2)
    assert not b.contains(1.9, 0.5, margin_m=-0.2)
    assert not b.contains(1.0, 0.5, z=0.6)
    assert b.contains(1.0, 0.5, z=0.4)


def test_aabb_union_point_and_size():
    b = Aabb((0.0, 0.0, 0.0), (2.0, 1.0, 0.5)).union_point(3.0, -1.0, 0.5)
    assert b.lo == pytest.approx((0.0, -1.5, 0.0))
    assert b.hi == pytest.approx((3.5, 1.0, 0.5))
    assert b.size == pytest.approx((3.5, 2.5, 0.5))


def test_aabb_transformed_by_a_quarter_turn():
    b = Aabb((0.0, 0.0, 0.0), (2.0, 1.0, 0.5)).transformed(Pose2D(1.0, 1.0, math.pi / 2))
    assert b.lo == pytest.approx((0.0, 1.0, 0.0), abs=1e-9)
    assert b.hi == pytest.approx((1.0, 3.0, 0.5), abs=1e-9)


def test_polyline_projections_give_each_point_s_parameter_and_distance_per_segment():
    from shared.geometry import polyline_projections

    pts = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0]])
    t, d = polyline_projections(pts, np.array([[1.0, 0.5], [3.0, 3.0]]))
    assert t.shape == d.shape == (2, 2)
    np.testing.assert_allclose(t, [[0.5, 0.25], [1.0, 1.0]])  # past a segment's end: clipped to it
    np.testing.assert_allclose(d, [[0.5, 1.0], [np.hypot(1.0, 3.0), np.hypot(1.0, 1.0)]])
