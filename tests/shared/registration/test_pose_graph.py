"""The pose graph: robots placed through a third, cycles checked, a bad edge left out."""

from __future__ import annotations

import math

from shared.geometry import Pose2D
from shared.registration.pose_graph import Edge, place


def _close(a: Pose2D, b: Pose2D, tol_m: float = 1e-3) -> bool:
    return math.hypot(a.x - b.x, a.y - b.y) < tol_m and abs(a.yaw - b.yaw) < 1e-3


TRUTH = {
    "r1": Pose2D(), "r2": Pose2D(4.0, 1.0, 0.5), "r3": Pose2D(8.0, -2.0, 2.0), "r4": Pose2D(1.0, 5.0, -1.0)
}
NO_BIAS = Pose2D()


def _edge(a: str, b: str, w: float = 100.0, bias: Pose2D = NO_BIAS) -> Edge:
    return Edge(a, b, TRUTH[a].inverse().compose(TRUTH[b]).compose(bias), w)


def test_two_robots_that_do_not_overlap_are_placed_through_a_third() -> None:
    # r3 overlaps only r2, r4 only r3: neither overlaps the root.
    out = place("r1", [_edge("r1", "r2"), _edge("r2", "r3"), _edge("r4", "r3")])
    assert set(out.poses) == {"r1", "r2", "r3", "r4"} and not out.inconsistent
    for n, T in out.poses.items():
        assert _close(T, TRUTH[n]), n


def test_an_unconnected_robot_is_not_placed() -> None:
    out = place("r1", [_edge("r1", "r2"), _edge("r3", "r4")])
    assert set(out.poses) == {"r1", "r2"}


def test_an_inconsistent_cycle_leaves_its_robots_out() -> None:
    bad = _edge("r1", "r3", w=10.0, bias=Pose2D(1.0, 0.0, 0.3))  # the weakest edge of the cycle is wrong
    out = place("r1", [_edge("r1", "r2"), _edge("r2", "r3"), bad])
    assert out.inconsistent == [bad]
    assert "r3" not in out.poses and _close(out.poses["r2"], TRUTH["r2"])


def test_consistent_noisy_cycle_is_refined_between_its_edges() -> None:
    noisy = _edge("r1", "r3", bias=Pose2D(0.04, 0.0, 0.0))
    out = place("r1", [_edge("r1", "r2"), _edge("r2", "r3"), noisy])
    assert not out.inconsistent
    err = math.hypot(out.poses["r3"].x - TRUTH["r3"].x, out.poses["r3"].y - TRUTH["r3"].y)
    assert 0.005 < err < 0.04  # pulled part-way toward the direct edge
