"""Stored thesis-suite summaries: the checker finds a difference, and today's code reproduces the first
seconds of each thesis table's systems byte for byte (the whole episodes of the whole suite: ``make golden``,
~20 min; a whole thesis-multi episode takes minutes, too much for every test run).

Re-record the short sample after a change that is meant to alter behaviour (say so in the commit):
``.venv/bin/python tests/services/bench/test_golden.py``."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from services.bench.golden import collect, comparable, differences, main, run_key

STORED = Path(__file__).with_name("golden") / "thesis-seeds-1-3.json"
SHORT = Path(__file__).with_name("golden") / "thesis-seed1-first-20s.json"
SHORT_MAX_SIM_S = 20.0  # sim seconds: every system has started, planned and moved, merged maps included
# Each thesis table's systems on seed 1, cut at SHORT_MAX_SIM_S. Not the oracle: its plan comes from
# OR-Tools' time-limited search (cached per machine), so a fresh plan can differ with the load.
SAMPLE = [
    ("thesis-single", 1, "oens"),
    ("thesis-single", 1, "explore-lite"),
    ("thesis-multi", 2, "oens"),
    ("thesis-multi", 3, "burgard"),
]


def _summary(**changes) -> dict:
    base = {"world": "w", "robots": 2, "strategy": "oens", "seed": 1, "sim_s": 10.0, "wall_s": 3.0}
    return base | changes


def test_comparable_drops_wall_time_and_added_fields():
    s = comparable(_summary(strategy_settings={"a": 1}, cpu_s=1.0, merge=None, collisions_world_total=0))
    assert "wall_s" not in s and "strategy_settings" not in s and "cpu_s" not in s
    assert "merge" not in s and "collisions_world_total" not in s  # gained by the contract after storing
    assert s["sim_s"] == 10.0


def test_differences_name_the_run_and_the_field():
    stored = {run_key(_summary()): comparable(_summary())}
    assert differences(stored, stored) == []
    changed = {run_key(_summary()): comparable(_summary(sim_s=10.5))}
    assert differences(stored, changed) == ["w/oens-2r/seed1: sim_s: stored 10.0, now 10.5"]
    assert differences(stored, {}) == ["w/oens-2r/seed1: not run"]


def test_record_then_check_round_trip(tmp_path):
    run = tmp_path / "bench" / "runs" / "w" / "oens-2r" / "seed1"
    run.mkdir(parents=True)
    (run / "summary.json").write_text(json.dumps(_summary()))
    stored = tmp_path / "stored.json"
    assert main(["record", str(tmp_path / "bench"), str(stored)]) == 0
    assert collect(tmp_path / "bench") == json.loads(stored.read_text())
    assert main(["check", str(stored), str(tmp_path / "bench")]) == 0
    (run / "summary.json").write_text(json.dumps(_summary(seed=1, sim_s=11.0)))
    assert main(["check", str(stored), str(tmp_path / "bench")]) == 1
    assert main(["check", str(stored), str(tmp_path / "empty")]) == 2


def test_stored_copy_covers_the_thesis_suite():
    stored = json.loads(STORED.read_text())
    assert len(stored) == 33  # 11 systems x seeds 1-3
    assert all(set(s) >= {"time_to_explore_s", "per_robot"} for s in stored.values())


def _short_run(world: str, robots: int, strategy: str) -> dict:
    """Return the comparable summary of seed 1 of a system, cut at SHORT_MAX_SIM_S."""
    from services.runner.episode import EpisodeConfig, run_episode
    from services.worlds import load_world

    cfg = EpisodeConfig(load_world(world), robots, strategy, seed=1, max_sim_s=SHORT_MAX_SIM_S)
    return comparable(run_episode(cfg))


@pytest.mark.slow
@pytest.mark.parametrize(("world", "robots", "strategy"), SAMPLE)
def test_todays_code_reproduces_the_stored_first_seconds(world, robots, strategy):
    stored = json.loads(SHORT.read_text())
    summary = _short_run(world, robots, strategy)
    assert summary["sim_s"] == pytest.approx(SHORT_MAX_SIM_S, abs=0.5)  # cut, not done
    assert differences({run_key(summary): stored[run_key(summary)]}, {run_key(summary): summary}) == []


if __name__ == "__main__":
    short = {}
    for system in SAMPLE:
        summary = _short_run(*system)
        short[run_key(summary)] = summary
    SHORT.write_text(json.dumps(short, indent=1, sort_keys=True) + "\n")
    print(f"stored {len(short)} summaries in {SHORT}")
