"""The merge record: a robot's first acceptance is kept through a withdrawal, the standing one is not."""

from __future__ import annotations

from services.evaluator.merge_score import MergeScore

TRUE_START = (1.0, 2.0, 0.5)


def test_first_acceptance_survives_a_withdrawal_and_a_new_acceptance():
    m = MergeScore()
    m.on_truth(0.0, {"r2": TRUE_START})
    m.on_frames(10.0, {"r2": "merged"}, {"r2": TRUE_START}, {"r2": 9.0}, {"r2": 0})
    m.on_frames(300.0, {"r2": "withdrawn"}, {}, {}, {"r2": 1})
    withdrawn = m.summary()["r2"]
    assert withdrawn["accepted_at_s"] is None and withdrawn["first_accepted_at_s"] == 9.0
    m.on_frames(350.0, {"r2": "merged"}, {"r2": TRUE_START}, {"r2": 349.0}, {"r2": 1})
    again = m.summary()["r2"]
    assert again["accepted_at_s"] == 349.0 and again["time_to_merge_s"] == 349.0
    assert again["first_accepted_at_s"] == 9.0 and again["first_time_to_merge_s"] == 9.0
    assert again["withdrawn"] == 1 and again["wrong_accepted"] == 0


def test_a_robot_never_merged_has_no_first_acceptance():
    m = MergeScore()
    m.on_truth(0.0, {"r2": TRUE_START})
    m.on_frames(10.0, {"r2": "unmerged"}, {}, {}, {"r2": 0})
    s = m.summary()["r2"]
    assert s["first_accepted_at_s"] is None and s["first_time_to_merge_s"] is None
