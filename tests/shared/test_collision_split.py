"""The evaluator says what a collision touched: another robot (one stands close enough to touch) or the
world."""

from __future__ import annotations

from shared.evaluation import FleetMeasures
from shared.measures import fleet_fields


def _state(x: float, y: float, collisions: int) -> tuple:
    return (x, y, 0.0, 0.0, 0.0, 0.0, collisions)


def test_a_contact_beside_another_robot_is_a_robot_collision_else_a_world_one():
    fm = FleetMeasures(robot_radius_m=0.18)
    fm.add_truth(0.0, {"r1": _state(0.0, 0.0, 0), "r2": _state(0.37, 0.0, 0), "r3": _state(5.0, 5.0, 0)})
    # r1 and r2 touch (0.37 m apart, two radii 0.36 m); r3 alone bumps a wall, twice in one sample.
    fm.add_truth(0.05, {"r1": _state(0.0, 0.0, 1), "r2": _state(0.37, 0.0, 1), "r3": _state(5.0, 5.0, 2)})
    # r1 later grazes a wall with r2 far away: the count rises again, and that one is the world's.
    fm.add_truth(0.10, {"r1": _state(0.0, 0.0, 2), "r2": _state(2.0, 0.0, 1), "r3": _state(5.0, 5.0, 2)})
    r = fm.robots
    assert (r["r1"].collisions_robot, r["r1"].collisions_world) == (1, 1)
    assert (r["r2"].collisions_robot, r["r2"].collisions_world) == (1, 0)
    assert (r["r3"].collisions_robot, r["r3"].collisions_world) == (0, 2)
    f = fleet_fields(fm.ordered())
    assert (f["collisions_total"], f["collisions_robot_total"], f["collisions_world_total"]) == (5, 2, 3)
    assert f["per_robot"][0]["collisions_robot"] == 1 and f["per_robot"][0]["collisions_world"] == 1


def test_a_robot_well_clear_is_no_robot_collision():
    fm = FleetMeasures(robot_radius_m=0.18)
    fm.add_truth(0.0, {"r1": _state(0.0, 0.0, 0), "r2": _state(0.6, 0.0, 0)})
    fm.add_truth(0.05, {"r1": _state(0.0, 0.0, 1), "r2": _state(0.6, 0.0, 0)})
    assert (fm.robots["r1"].collisions_robot, fm.robots["r1"].collisions_world) == (0, 1)
