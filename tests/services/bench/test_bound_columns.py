"""Bench reports: the lower-bound rows in every table, the oracle's and the bound's defects in the first
lines, and the thesis report re-written from its runs.csv."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from services.bench.aggregate import bound_rows, group_runs, oracle_defects
from services.bench.report import read_runs_csv, rewrite_report, write_report
from shared.lower_bound import LowerBound
from tests.services.bench.summaries import run_summary as _run

BOUND = LowerBound(np.linspace(0.0, 20.0, 101, dtype=np.float32))  # 95 % at 19 s, 100 % at 20 s


def test_every_table_has_the_bound_for_95_and_done_and_each_systems_ratio(tmp_path: Path):
    runs = [_run("oracle", 1, 40.0, 30.0), _run("oracle", 2, 44.0, 34.0), _run("oens", 1, 60.0, 38.0)]
    report = write_report(runs, tmp_path, "cmd", 1.0, 1, bounds={("w", 1): BOUND}, draw=False).read_text()
    assert "| Lower bound to 95 % (s) | 19.00 | 19.00 |" in report
    assert "| Lower bound to 100 % (s) | 20.00 | 20.00 |" in report
    assert "| Time to 95 % / lower bound | 1.68 ± 0.15 | 2.00 ± 0.00 |" in report
    assert "| Lower bound at done (s) | 19.80 ± 0.00 |" in report  # 99 % explored: the 100th of 101 voxels
    assert "Defect" not in report  # the oracle is the fastest, and no run beats the bound


def test_a_strategy_faster_than_the_oracle_is_reported_first_as_the_oracles_defect(tmp_path: Path):
    runs = [_run("oracle", 1, 80.0, 50.0), _run("explore-lite", 1, 60.0, 40.0)]
    lines = write_report(runs, tmp_path, "cmd", 1.0, 1, bounds={("w", 1): BOUND}, draw=False).read_text()
    head = lines.splitlines()[:6]
    assert "**Defects found by this report:**" in head
    assert sum("Defect of the oracle: explore-lite" in line for line in head) == 2  # to explore and to 95 %


def test_a_run_faster_than_the_bound_is_a_defect_of_the_bound():
    groups = group_runs([_run("oracle", 1, 10.0, 5.0), _run("oens", 1, 30.0, 25.0)])
    defects = oracle_defects(groups, {("w", 1): BOUND})
    assert defects == ["Defect of the lower bound: oracle (1 robot(s), w) seed 1 is faster than the bound."]
    rows = dict(bound_rows(groups, {}))
    assert rows["Lower bound to 95 % (s)"] == ["–", "–"]  # no bound known: a dash, not a crash


def test_the_report_is_rewritten_from_runs_csv_without_rerunning(tmp_path: Path, monkeypatch):
    runs = [_run("oracle", 1, 40.0, 30.0), _run("oens", 1, 60.0, 38.0)]
    command = "octofleet bench --workers 2"
    write_report(runs, tmp_path, command, 60.0, 2, bounds={("w", 1): BOUND}, draw=False)
    (tmp_path / "manifest.json").write_text(json.dumps({"command": command, "wall_s": 60}))
    before = (tmp_path / "runs.csv").read_text()
    assert read_runs_csv(tmp_path / "runs.csv")[0]["collisions_total"] == 0
    monkeypatch.setattr("services.bench.report.world_bounds", lambda groups: {("w", 1): BOUND})
    text = rewrite_report(tmp_path).read_text()
    assert "on 2 worker process(es)" in text and "Lower bound to 95 % (s)" in text
    assert (tmp_path / "runs.csv").read_text() == before  # the committed runs are not re-formatted


def test_voxels_no_place_could_see_are_reported_as_a_defect_of_the_bound():
    groups = group_runs([_run("oracle", 1, 40.0, 30.0)])
    blind = LowerBound(BOUND.times_s, unwitnessed=3)
    assert any("3 explorable voxels had no place" in d for d in oracle_defects(groups, {("w", 1): blind}))


def test_a_run_faster_than_the_oracles_run_of_its_seed_is_a_defect_though_the_mean_is_not():
    runs = [_run("oracle", 1, 40.0, 30.0), _run("oracle", 2, 40.0, 30.0),
            _run("tour", 1, 60.0, 25.0), _run("tour", 2, 60.0, 36.0), _run("tour", 3, 30.0, 40.0)]
    defects = [d for d in oracle_defects(group_runs(runs), {}) if "oracle" in d]
    assert defects == [
        "Defect of the oracle, seed by seed: tour (1 robot(s), w) is faster to 95 % than the oracle's run of "
        "the same seed on seed 1 (25.0 s vs 30.0 s) (table w)."
    ]  # seed 3 has no oracle run of its own to compare with
