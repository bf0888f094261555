"""The episode runner: determinism, the summary contract, timeline.csv, and ``octofleet run``'s CLI."""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from services.runner.episode import EpisodeConfig, run_episode
from services.worlds import load_world

pytestmark = pytest.mark.slow

WORLD_YAML = """\
format: octofleet-world/1
name: tiny-room
description: A 3 x 3 m room with one box, for runner tests.
arena:
  min: [0.0, 0.0]
  max: [3.0, 3.0]
evaluation:
  min: [0.2, 0.2, 0.0]
  max: [2.8, 2.8, 0.5]
obstacles:
  - {shape: box, center: [1.9, 1.9, 0.2], size: [0.4, 0.4, 0.4]}
starts:
  - [0.6, 0.6, 30]
  - [2.4, 0.6, 120]
"""

SUMMARY_FIELDS = [
    "world",
    "robots",
    "strategy",
    "seed",
    "done_reason",
    "time_to_explore_s",
    "explored_percent",
    "explored_volume_m3",
    "explorable_volume_m3",
    "path_length_total_m",
    "path_length_mean_m",
    "path_length_sd_m",
    "lateral_stress_total",
    "tangential_stress_total",
    "collisions_total",
    "sim_s",
    "wall_s",
    "per_robot",
    "strategy_settings",
    # Gained later (the contract only gains fields), in this order after the original ones.
    "merge",
    "collisions_robot_total",
    "collisions_world_total",
    "goals_dropped",
    "compute_charged",
]
GAINED_FIELDS = SUMMARY_FIELDS[SUMMARY_FIELDS.index("merge") :]
PER_ROBOT_FIELDS = {
    "name", "path_length_m", "lateral_stress", "tangential_stress", "collisions", "collisions_robot",
    "collisions_world",
}
MAX_SIM_S = 25.0  # sim seconds: both robots have scanned and driven, the server has run its cycles


@pytest.fixture(scope="module")
def cache_dir(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("octofleet-cache")


@pytest.fixture(scope="module")
def world_file(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("worlds") / "tiny-room.yaml"
    path.write_text(WORLD_YAML)
    return path


@pytest.fixture(scope="module")
def two_runs(cache_dir, world_file, tmp_path_factory):
    """Two runs of the same seed (2 robots, with the server), each writing its outputs."""
    mp = pytest.MonkeyPatch()
    mp.setenv("OCTOFLEET_CACHE", str(cache_dir))
    try:
        world = load_world(str(world_file))
        outs = [tmp_path_factory.mktemp(f"run{k}") for k in range(2)]
        cfg = EpisodeConfig(world=world, robots=2, strategy="oens", seed=3, max_sim_s=MAX_SIM_S)
        summaries = [run_episode(cfg, out) for out in outs]
    finally:
        mp.undo()
    return summaries, outs


def test_same_seed_gives_an_identical_summary_apart_from_wall_time(two_runs):
    (a, b), outs = two_runs
    assert a["sim_s"] > 0
    assert {k: v for k, v in a.items() if k != "wall_s"} == {k: v for k, v in b.items() if k != "wall_s"}
    # The timelines agree row by row as well.
    rows = [(out / "timeline.csv").read_text() for out in outs]
    assert rows[0] == rows[1]


def test_summary_has_the_contract_fields(two_runs):
    (s, _), outs = two_runs
    assert list(s)[: len(SUMMARY_FIELDS)] == SUMMARY_FIELDS
    assert set(GAINED_FIELDS) <= set(s)
    assert s["world"] == "tiny-room" and s["robots"] == 2 and s["strategy"] == "oens" and s["seed"] == 3
    assert s["done_reason"] in ("explored", "no_goals", "timeout")
    if s["done_reason"] == "timeout":
        assert s["sim_s"] == pytest.approx(MAX_SIM_S, abs=0.05)
    assert s["sim_s"] <= MAX_SIM_S + 0.05
    assert 0.0 <= s["explored_percent"] <= 100.0
    assert 0.0 < s["explored_volume_m3"] <= s["explorable_volume_m3"]
    assert s["explored_percent"] == pytest.approx(
        100.0 * s["explored_volume_m3"] / s["explorable_volume_m3"], abs=0.5
    )
    assert [r["name"] for r in s["per_robot"]] == ["r1", "r2"]
    for r in s["per_robot"]:
        assert set(r) >= PER_ROBOT_FIELDS
    total = sum(r["path_length_m"] for r in s["per_robot"])
    assert s["path_length_total_m"] == pytest.approx(total, abs=1e-5)
    assert s["path_length_mean_m"] == pytest.approx(s["path_length_total_m"] / 2, abs=1e-5)
    assert s["collisions_total"] == sum(r["collisions"] for r in s["per_robot"])
    assert s["collisions_total"] == s["collisions_robot_total"] + s["collisions_world_total"]
    assert s["path_length_total_m"] > 0.5  # the robots moved
    assert s["wall_s"] > 0
    assert s["strategy_settings"]["strategy"] == "oens"
    assert s["strategy_settings"]["settings"]["unknown_fraction"] == 0.5
    assert s["strategy_settings"]["coordinator"] == "voronoi"  # two robots: the server ran
    assert s["strategy_settings"]["coordinator_settings"]["exclusive_m"] == 1.0
    assert json.loads((outs[0] / "summary.json").read_text()) == s


def test_timeline_columns_and_rows(two_runs):
    (s, _), outs = two_runs
    with (outs[0] / "timeline.csv").open() as fh:
        reader = csv.DictReader(fh)
        rows = list(reader)
        columns = reader.fieldnames
    expected = ["sim_s", "explored_percent"] + [
        f"{r}_{q}" for r in ("r1", "r2") for q in ("x", "y", "yaw", "v", "w")
    ]
    assert columns == expected
    times = [float(r["sim_s"]) for r in rows]
    assert times == sorted(times)
    assert len(rows) >= MAX_SIM_S * 2 * 0.9 or s["done_reason"] != "timeout"  # 2 Hz
    explored = [float(r["explored_percent"]) for r in rows]
    assert explored == sorted(explored)  # explored never shrinks
    assert float(rows[0]["r1_x"]) == pytest.approx(0.6, abs=0.01)
    assert float(rows[0]["r2_y"]) == pytest.approx(0.6, abs=0.01)


# ---- the CLI, as a real subprocess -------------------------------------------------------------------


OCTOFLEET = Path(sys.executable).with_name("octofleet")  # the console script in the venv


def _octofleet(
    args: list[str], cache_dir: Path, timeout_s: float = 120.0, command: list[str] | None = None
) -> subprocess.CompletedProcess:
    env = {**os.environ, "OCTOFLEET_CACHE": str(cache_dir)}
    return subprocess.run(
        [*(command or [str(OCTOFLEET)]), *args],
        capture_output=True,
        text=True,
        timeout=timeout_s,
        env=env,
        cwd=Path(__file__).resolve().parents[3],
    )


def test_run_prints_the_summary_as_the_last_stdout_line(cache_dir, world_file, tmp_path):
    out = tmp_path / "out"
    args = ["run", "--world", str(world_file), "--robots", "1", "--seed", "2", "--max-sim-s", "5"]
    r = _octofleet([*args, "--out", str(out)], cache_dir)
    assert r.returncode == 0, r.stderr
    last = r.stdout.strip().splitlines()[-1]
    summary = json.loads(last)
    assert isinstance(summary, dict)
    assert list(summary) == SUMMARY_FIELDS
    assert summary["robots"] == 1 and summary["seed"] == 2
    assert json.loads((out / "summary.json").read_text())["sim_s"] == summary["sim_s"]
    assert (out / "timeline.csv").exists()


@pytest.mark.parametrize(
    ("case", "args", "message"),
    [
        ("bad-world-file", ["--world", "{bad}", "--robots", "1"], "bad.yaml"),
        ("missing-world", ["--world", "no-such-world-anywhere", "--robots", "1"], "no-such-world-anywhere"),
        ("too-many-robots", ["--world", "{good}", "--robots", "3"], "starts"),
        ("unknown-strategy", ["--world", "{good}", "--strategy", "no-such-strategy"], "no-such-strategy"),
        ("negative-max-sim-s", ["--world", "{good}", "--max-sim-s", "-5"], "--max-sim-s"),
    ],
)
def test_run_bad_input_exits_2(case, args, message, cache_dir, world_file, tmp_path, monkeypatch, capsys):
    """In-process (the console script's own exit code: the two subprocess tests around this one)."""
    from services.cli import main

    monkeypatch.setenv("OCTOFLEET_CACHE", str(cache_dir))
    bad = tmp_path / "bad.yaml"
    bad.write_text(WORLD_YAML.replace("format: octofleet-world/1", "format: octofleet-world/9"))
    args = [a.replace("{bad}", str(bad)).replace("{good}", str(world_file)) for a in args]
    if "--max-sim-s" not in args:
        args += ["--max-sim-s", "2"]
    try:
        code = main(["run", *args])
    except SystemExit as exc:  # argparse's own errors
        code = exc.code
    out, err = capsys.readouterr()
    assert code == 2, (case, out, err)
    assert message in err
    assert out.strip() == "" or not out.strip().splitlines()[-1].startswith("{")


def test_python_dash_m_services_cli_bad_input_exits_2(cache_dir):
    r = _octofleet(
        ["run", "--world", "no-such-world-anywhere"],
        cache_dir,
        command=[sys.executable, "-m", "services.cli"],
    )
    assert r.returncode == 2, r.stderr


def test_strategy_and_coordinator_settings_reach_the_robots_and_the_server(cache_dir, world_file):
    from services.runner.episode import _close, build_episode
    from services.strategy_settings import StrategyOverrides
    from shared.world import parse_world

    world = parse_world(world_file.read_text(), str(world_file))
    overrides = StrategyOverrides(
        strategy={"unknown_fraction": "0.7", "min_goal_distance_m": "0.6"},
        coordinator={"exclusive_m": "2.5"},
    )
    ep = build_episode(EpisodeConfig(world, 2, "oens", 3, overrides=overrides))
    try:
        for robot in ep.robots:
            strategy = robot.system.strategy
            assert strategy.clusters.unknown_fraction == 0.7 and strategy.min_goal_distance_m == 0.6
        assert ep.server.core.coordinator.exclusive_m == 2.5
        assert ep.server.core.cfg.clusters.unknown_fraction == 0.7  # Algorithm 1 on the merged map too
    finally:
        _close(ep)


def test_a_tour_fleet_s_server_searches_viewpoints_as_its_robots_do(cache_dir, world_file):
    """The merged map's viewpoint search takes the strategy's settings (gain threshold, rays, samples), so
    a fleet is done by the rule its robots would apply alone, and a --strategy-set reaches it."""
    from services.runner.episode import _close, build_episode
    from services.strategy_settings import StrategyOverrides
    from shared.strategies.tour import TourSettings
    from shared.world import parse_world

    world = parse_world(world_file.read_text(), str(world_file))
    overrides = StrategyOverrides(strategy={"min_gain_voxels": "80"})
    ep = build_episode(EpisodeConfig(world, 2, "tour", 3, overrides=overrides))
    try:
        vp = ep.server.core.cfg.merged_planning.viewpoints
        assert vp == TourSettings(min_gain_voxels=80).viewpoints()
        assert ep.server.core.merged_planning.finder.settings.min_gain_voxels == 80
    finally:
        _close(ep)
