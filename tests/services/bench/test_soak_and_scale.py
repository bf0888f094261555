"""The soak's cases, limits, verdicts and report, and the scaling report's speedup and bend, on made-up
summaries (the episodes themselves are the reports' business, not the tests')."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from services.bench.scale_report import system_rows, write_scale_report
from services.bench.soak import SoakCase, generous_limit_s, soak_cases, spread, verdicts, write_soak_report
from services.bench.suite import scale_strategies, scale_systems
from services.cli import EXIT_BAD_INPUT, main

WORLDS = {"small": (4, 25.0), "hall": (3, 100.0), "campus": (8, 400.0)}


def test_cases_take_turns_cycle_robot_counts_and_visit_the_heavy_world_less():
    cases = soak_cases(WORLDS, 30)
    assert len(cases) == 30
    small = [(c.robots, c.seed) for c in cases if c.world == "small"]
    assert small[:5] == [(1, 1), (4, 1), (2, 1), (3, 1), (1, 2)]
    assert max(c.robots for c in cases if c.world == "hall") == 3
    heavy = [c for c in cases if c.world == "campus"]
    assert 0 < len(heavy) < len(small) / 2  # one turn in four
    assert [c.robots for c in heavy][:2] == [1, 8]  # its largest fleet on its second turn
    assert len({(c.world, c.robots, c.seed) for c in cases}) == 30  # no case twice


def test_spread_takes_the_counts_from_both_ends():
    assert spread(1) == [1]
    assert spread(4) == [1, 4, 2, 3]
    assert spread(5) == [1, 5, 2, 4, 3]
    assert sorted(spread(8)) == list(range(1, 9))


def test_limits_are_generous_and_shrink_with_robots():
    assert generous_limit_s(25.0, 1) == 300.0  # the floor
    assert generous_limit_s(400.0, 1) == 4800.0
    assert generous_limit_s(400.0, 4) < generous_limit_s(400.0, 1)


def test_verdicts_name_what_went_wrong():
    ok = {"done_reason": "no_goals", "explored_percent": 99.0, "collisions_total": 0}
    assert verdicts(ok) == []
    assert verdicts({**ok, "explored_percent": 84.5}) == ["early_done"]
    assert verdicts({**ok, "done_reason": "timeout"}) == ["timeout"]
    assert verdicts({**ok, "collisions_total": 2}) == ["collision"]
    assert verdicts({**ok, "done_reason": "crash"}) == ["crash"]
    assert verdicts({**ok, "robot_events": {"r1": {"faults": 1}}}) == ["crash"]  # a barrier caught it


def test_the_report_lists_every_failed_case_with_its_command(tmp_path: Path):
    cases = [SoakCase("small", 2, "oens", 3, 300.0), SoakCase("hall", 1, "oens", 1, 1200.0)]
    results = []
    for case, extra in zip(cases, ({"done_reason": "timeout"}, {"done_reason": "no_goals"}), strict=True):
        s = {"explored_percent": 73.8, "collisions_total": 0, "time_to_explore_s": 300.0, **extra,
             **case.__dict__, "command": case.command()}
        s["verdicts"] = verdicts(s)
        results.append(s)
    text = write_soak_report(results, tmp_path, "octofleet bench --suite soak", 60.0, planned=3).read_text()
    assert "2 of 3 planned" in text
    command = "octofleet run --world small --robots 2 --strategy oens --seed 3 --max-sim-s 300"
    assert f"`{command}`: timeout" in text
    assert "early_done" in text and (tmp_path / "episodes.csv").is_file()


def _run(tmp_path: Path, strategy: str, robots: int, seed: int, time_s: float, held_s: float) -> dict:
    run_dir = f"runs/{strategy}-{robots}r/seed{seed}"
    (tmp_path / run_dir).mkdir(parents=True)
    (tmp_path / run_dir / "timeline.csv").write_text(f"sim_s,explored_percent\n0,0\n{0.8 * time_s},95.5\n")
    events = {f"r{i}": {"yields": 2, "goals_finished": 5, "held_by_robot_s": held_s} for i in range(robots)}
    return {"world": "campus-20x20", "strategy": strategy, "robots": robots, "seed": seed,
            "done_reason": "no_goals", "time_to_explore_s": time_s, "explored_percent": 99.0, "sim_s": time_s,
            "collisions_total": 0, "wall_s": 1.0, "run_dir": run_dir, "robot_events": events}


def test_scale_rows_give_speedup_efficiency_and_the_bend(tmp_path: Path):
    runs = [_run(tmp_path, "oens", 1, 1, 800.0, 0.0), _run(tmp_path, "oens", 2, 1, 440.0, 10.0),
            _run(tmp_path, "oens", 4, 1, 400.0, 80.0)]
    rows = system_rows(runs, tmp_path)
    assert rows[("oens", 1)]["t95_s"] == 640.0
    assert abs(rows[("oens", 4)]["held_by_robot_share"] - 80.0 / 400.0) < 1e-9
    text = write_scale_report(runs, tmp_path, "octofleet bench --suite scale", 1.0).read_text()
    assert "| oens | 2 | 1 | 440.0 |" in text and "1.82 | 0.91" in text  # speedup, efficiency at 2
    assert "bends at N=4" in text and (tmp_path / "scale.png").is_file()
    assert json.dumps(rows[("oens", 4)]["events"])  # the events are plain numbers


def test_the_scale_report_opens_with_the_oracles_defects_and_the_counts_it_did_not_run(tmp_path: Path):
    runs = [_run(tmp_path, "oracle", 1, 1, 700.0, 0.0), _run(tmp_path, "tour", 1, 1, 650.0, 0.0),
            _run(tmp_path, "tour", 2, 1, 400.0, 0.0)]
    text = write_scale_report(runs, tmp_path, "octofleet bench --suite scale", 1.0).read_text()
    head = text.split("Command:")[0]
    assert "Defect of the oracle: tour (1 robot(s)) is faster to explore than the oracle: 650.0 s" in head
    assert "faster to 95 % than the oracle: 520.0 s vs 560.0 s" in head
    assert "The oracle did not run with 2 robot(s)" in head


def test_a_scale_report_whose_oracle_is_fastest_everywhere_opens_with_its_command(tmp_path: Path):
    runs = [_run(tmp_path, "oracle", 1, 1, 500.0, 0.0), _run(tmp_path, "tour", 1, 1, 650.0, 0.0)]
    text = write_scale_report(runs, tmp_path, "octofleet bench --suite scale", 1.0).read_text()
    assert "Defect" not in text and text.splitlines()[2].startswith("Command:")


def test_scale_systems_cover_every_count_and_skip_unregistered_strategies():
    names = scale_strategies(["oens", "burgard", "oracle", "explore-lite"])
    assert names == ["oens", "burgard", "oracle"]
    systems = scale_systems(names, [1, 2, 4, 8])
    assert len(systems) == 12 and {s.world for s in systems} == {"campus-20x20"}


@pytest.mark.parametrize(
    "argv",
    [
        ["bench", "--suite", "soak", "--episodes", "0", "--out", "x"],
        ["bench", "--suite", "soak", "--world", "no-such-world", "--out", "x"],
        ["bench", "--suite", "soak", "--strategies", "oens,burgard", "--out", "x"],
        ["bench", "--suite", "soak"],
        ["bench", "--suite", "scale", "--robots", "9", "--out", "x"],
        ["bench", "--suite", "scale", "--strategies", "nope", "--out", "x"],
    ],
)
def test_bad_soak_and_scale_arguments_exit_2(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    """Bad input prints one error line and exits 2 before any episode runs."""
    assert main(argv) == EXIT_BAD_INPUT
    assert capsys.readouterr().err.startswith("octofleet: error:")
