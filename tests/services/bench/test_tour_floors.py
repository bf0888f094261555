"""Issue 13's floors in the bench report: tour against explore-lite with one robot, and against oens and
burgard with fleets of 2 and 3, met or missed by the runs' means."""

from __future__ import annotations

from pathlib import Path

from services.bench.aggregate import group_runs
from services.bench.report import write_report
from services.bench.tour_floors import fleet_floor_lines, one_robot_floor_lines
from tests.services.bench.summaries import run_summary


def _run(strategy: str, robots: int, seed: int, t: float, t95: float = 0.0, ep: float = 99.5) -> dict:
    """Return a run's summary; its time to 95 % is 0.6 of its time unless given."""
    return run_summary(strategy, seed, t, t95 or 0.6 * t, ep, robots)


def test_one_robot_floor_is_met_at_half_explore_lites_time_and_enough_explored():
    runs = [_run("explore-lite", 1, 1, 100.0, 60.0, 98.0), _run("tour", 1, 1, 40.0, 30.0)]
    lines = one_robot_floor_lines(group_runs(runs))
    assert len(lines) == 2
    assert "Measured: 0.40 (40.0 s vs 100.0 s)" in lines[0] and lines[0].endswith(": met.")
    assert "Measured: 0.50 (30.0 s over 1 of 1 runs vs 60.0 s over 1 of 1" in lines[1]
    assert lines[1].endswith(": met.")


def test_one_robot_floor_is_missed_when_slow_or_when_it_explores_too_little():
    lite = [_run("explore-lite", 1, 1, 100.0, 60.0, 98.0)]
    slow = one_robot_floor_lines(group_runs(lite + [_run("tour", 1, 1, 80.0, 50.0)]))
    assert "**missed**" in slow[0] and "**missed**" in slow[1]
    short = one_robot_floor_lines(group_runs(lite + [_run("tour", 1, 1, 40.0, 30.0, ep=98.9)]))
    assert "**missed**" in short[0]  # fast, but under 99 % explored


def test_the_time_to_95_line_says_how_many_runs_reached_95_percent():
    lite = [_run("explore-lite", 1, 1, 100.0, 60.0, 98.0), _run("explore-lite", 1, 2, 90.0, 70.0, 98.0)]
    lite[1].pop("time_to_95_percent_s")  # that run never reached 95 %
    lines = one_robot_floor_lines(group_runs(lite + [_run("tour", 1, 1, 40.0, 30.0)]))
    assert "vs 60.0 s over 1 of 2;" in lines[1]


def test_the_charged_tour_is_checked_by_the_same_floor():
    runs = [_run("explore-lite", 1, 1, 100.0), _run("tour+charge-compute", 1, 1, 70.0)]
    lines = one_robot_floor_lines(group_runs(runs))
    assert lines[0].startswith("- Floor (issue 13): tour+charge-compute time")
    assert "**missed**" in lines[0]


def test_fleet_floor_needs_tour_faster_than_both_baselines_at_each_size():
    runs = [_run("oens", 2, 1, 100.0), _run("burgard", 2, 1, 90.0), _run("tour", 2, 1, 95.0)]
    runs += [_run("oens", 3, 1, 80.0), _run("burgard", 3, 1, 70.0), _run("tour", 3, 1, 50.0)]
    lines = fleet_floor_lines(group_runs(runs))
    assert len(lines) == 2
    assert "with 2 robots" in lines[0] and "**missed**" in lines[0]  # burgard is faster
    assert "with 3 robots" in lines[1] and lines[1].endswith(": met.")


def test_no_floor_line_without_the_systems_it_compares():
    runs = [_run("oens", 1, 1, 100.0), _run("tour", 2, 1, 50.0), _run("oens", 2, 1, 60.0)]
    assert one_robot_floor_lines(group_runs(runs)) == [] and fleet_floor_lines(group_runs(runs)) == []


def test_the_report_shows_the_floors_under_their_table(tmp_path: Path):
    runs = [_run("explore-lite", 1, s, 100.0) for s in (1, 2)] + [_run("tour", 1, s, 45.0) for s in (1, 2)]
    report = write_report(runs, tmp_path, "cmd", 1.0, 1, bounds={}, draw=False).read_text()
    assert "- Floor (issue 13): tour time ≤ 0.5 × explore-lite's" in report
