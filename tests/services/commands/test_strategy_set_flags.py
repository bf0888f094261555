"""``--strategy-set`` through the real command line: bad keys and values exit 2 with one line before
anything runs; good ones reach the episode and its summary's ``strategy_settings``."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow

REPO = Path(__file__).resolve().parents[3]
TIMEOUT_S = 120.0
# Third-party noise a child process may print on stderr before our own line.
BANNERS = ("pybullet build time",)


@pytest.fixture(scope="module")
def cache_dir(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("octofleet-cache")


def _octofleet(args: list[str], cache_dir: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "services.cli", *args],
        capture_output=True,
        text=True,
        timeout=TIMEOUT_S,
        env={**os.environ, "OCTOFLEET_CACHE": str(cache_dir)},
        cwd=REPO,
    )


def _error_lines(stderr: str) -> list[str]:
    return [line for line in stderr.splitlines() if line.strip() and not line.startswith(BANNERS)]


def _summary(r: subprocess.CompletedProcess) -> dict:
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout.strip().splitlines()[-1])


def test_an_unknown_key_exits_2_with_one_line_naming_it(cache_dir):
    r = _octofleet(
        [
            "run", "--world", "thesis-single", "--strategy", "oens",
            "--strategy-set", "nope=1", "--max-sim-s", "1",
        ],
        cache_dir,
    )
    assert r.returncode == 2, (r.stdout, r.stderr)
    lines = _error_lines(r.stderr)
    assert len(lines) == 1, r.stderr
    assert "'nope'" in lines[0]
    assert lines[0].startswith("octofleet: error: oens: unknown setting 'nope'; known: ")
    assert "unknown_fraction" in lines[0]  # the known keys are listed
    assert r.stdout.strip() == ""  # no summary: the episode never ran


def test_a_bad_value_exits_2(cache_dir):
    r = _octofleet(
        [
            "run", "--world", "thesis-single", "--strategy", "oens",
            "--strategy-set", "unknown_fraction=2", "--max-sim-s", "1",
        ],
        cache_dir,
    )
    assert r.returncode == 2, (r.stdout, r.stderr)
    lines = _error_lines(r.stderr)
    assert len(lines) == 1, r.stderr
    assert "unknown_fraction" in lines[0]
    assert r.stdout.strip() == ""


def test_a_malformed_flag_exits_2(cache_dir):
    r = _octofleet(
        ["run", "--world", "thesis-single", "--strategy-set", "foo", "--max-sim-s", "1"], cache_dir
    )
    assert r.returncode == 2, (r.stdout, r.stderr)
    lines = _error_lines(r.stderr)
    assert len(lines) == 1 and "KEY=VALUE" in lines[0] and "'foo'" in lines[0], r.stderr


def test_a_valid_setting_reaches_the_summary_of_a_one_robot_run(cache_dir):
    summary = _summary(
        _octofleet(
            [
                "run", "--world", "thesis-single", "--robots", "1", "--strategy", "oens", "--seed", "1",
                "--max-sim-s", "5", "--strategy-set", "min_goal_distance_m=0.5",
            ],
            cache_dir,
        )
    )
    s = summary["strategy_settings"]
    assert s["strategy"] == "oens"
    assert s["settings"]["min_goal_distance_m"] == 0.5
    assert s["settings"]["unknown_fraction"] == 0.5  # the others keep their defaults
    assert s["coordinator"] is None  # one robot: no server
    assert s["coordinator_settings"] is None


def test_coordinator_settings_reach_the_summary_of_a_two_robot_run(cache_dir):
    summary = _summary(
        _octofleet(
            [
                "run", "--world", "thesis-multi", "--robots", "2", "--strategy", "oens", "--seed", "1",
                "--max-sim-s", "3", "--strategy-set", "coordinator.exclusive_m=1.5",
            ],
            cache_dir,
        )
    )
    s = summary["strategy_settings"]
    assert s["coordinator"] == "voronoi"
    assert s["coordinator_settings"]["exclusive_m"] == 1.5
    assert s["coordinator_settings"]["keep_goals"] is True
    assert summary["robots"] == 2


def test_up_help_offers_the_flags(cache_dir):
    r = _octofleet(["up", "--help"], cache_dir)
    assert r.returncode == 0, r.stderr
    assert "--strategy-set" in r.stdout and "--strategy-settings" in r.stdout


def test_up_refuses_coordinator_keys_for_a_strategy_without_one_before_starting_anything(cache_dir, tmp_path):
    runs = tmp_path / "runs"
    r = _octofleet(
        [
            "up", "--world", "thesis-single", "--strategy", "explore-lite",
            "--strategy-set", "coordinator.x=1",
            "--no-dashboard", "--runs-dir", str(runs), "--fleet", "strategy-set-test",
            # Should the check ever be missed, the fleet ends at once instead of running to the timeout.
            "--rtf", "0", "--max-sim-s", "1", "--exit-when-done",
        ],
        cache_dir,
    )
    assert r.returncode == 2, (r.stdout, r.stderr)
    lines = _error_lines(r.stderr)
    assert len(lines) == 1, r.stderr
    assert "explore-lite" in lines[0] and "runs no coordinator" in lines[0] and "'x'" in lines[0]
    assert not runs.exists()  # no fleet was launched: nothing wrote its endpoint


@pytest.mark.parametrize(
    ("args", "says"),
    [
        (["--strategy-set", "min_gain_voxels=80"], "need --strategy"),
        (["--strategy", "tour", "--strategy-set", "nope=1"], "'nope'"),
        (["--strategy", "no-such-strategy"], "no-such-strategy"),
    ],
)
def test_the_server_refuses_strategy_keys_it_cannot_use_before_opening_a_session(cache_dir, args, says):
    r = _octofleet(["server", "--fleet", "strategy-set-test", "--coordinator", "routing", *args], cache_dir)
    assert r.returncode == 2, (r.stdout, r.stderr)
    lines = _error_lines(r.stderr)
    assert len(lines) == 1 and says in lines[0], r.stderr
