"""Several unplaced robots placed from their sightings together: a robot is placed when every most complete
interpretation places it alike; where they differ it waits, and a search that runs out places nobody."""

from __future__ import annotations

import math
from collections.abc import Mapping

from shared.geometry import Pose2D
from shared.server.joint_sightings import JointSearchSettings, agreed_placements

ROOT = {"a": Pose2D()}
AT_1, AT_1_TURNED, AT_2 = Pose2D(1.0, 0.0, 0.0), Pose2D(1.0, 0.0, math.pi), Pose2D(2.0, 0.0, 0.0)


def _row(n: str, state: Mapping[str, Pose2D]) -> list[Pose2D]:
    """The row a-b-c, 1 m apart, at rest: a saw b; b saw a body each side; c saw only b."""
    others = {k: v for k, v in state.items() if k != "a"}
    if n == "b":
        return [] if others.get("c") == AT_1 else [AT_1, AT_1_TURNED]  # c at 1 leaves b nowhere
    if n == "c":
        return [AT_2] if "b" in others else [AT_1]  # alone, c's sighting of b reads as a's of c
    return []


def test_the_far_robot_of_a_row_is_placed_and_the_middle_one_waits():
    out = agreed_placements(ROOT, ["b", "c"], _row)
    assert not out.exhausted
    assert set(out.placements) == {"c"} and out.placements["c"] == AT_2


def test_one_robot_with_one_candidate_is_placed():
    out = agreed_placements(ROOT, ["b"], lambda n, state: [AT_1])
    assert out.placements == {"b": AT_1}


def test_one_robot_with_two_candidates_waits():
    out = agreed_placements(ROOT, ["b"], lambda n, state: [AT_1, AT_1_TURNED])
    assert out.placements == {}


def test_no_candidates_place_nobody():
    assert agreed_placements(ROOT, ["b", "c"], lambda n, state: []).placements == {}


def test_a_robot_that_one_complete_interpretation_leaves_out_waits():
    """b and c each fit the one body a saw, and neither leaves room for the other: b is not placed."""
    def cands(n: str, state: Mapping[str, Pose2D]) -> list[Pose2D]:
        return [] if len(state) > 1 else [AT_1]

    out = agreed_placements(ROOT, ["b", "c"], cands)
    assert out.placements == {}


def test_a_search_that_runs_out_places_nobody():
    def endless(n: str, state: Mapping[str, Pose2D]) -> list[Pose2D]:
        return [Pose2D(float(k), float(len(state)), 0.0) for k in range(3)]

    out = agreed_placements(ROOT, ["b", "c", "d", "e"], endless, JointSearchSettings(max_states=10))
    assert out.exhausted and out.placements == {} and out.states == 10
