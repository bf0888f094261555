"""services/truth_report.py: what the user reads while the explorable volume is swept or read back."""

from __future__ import annotations

import io
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from services.truth_report import StderrTruthReport
from shared.geometry import Aabb
from shared.world import Arena, World
from sim.truth import TruthSettings, cached_explorable_volume

REPO = Path(__file__).resolve().parents[2]
TIMEOUT_S = 180
TINY = """\
format: octofleet-world/1
name: tiny-report
arena: {min: [-1.5, -1.5], max: [1.5, 1.5]}
evaluation: {min: [-1.5, -1.5, 0.0], max: [1.5, 1.5, 0.5]}
starts: [[0.0, 0.0, 90]]
"""


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


@pytest.fixture(autouse=True)
def _private_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("OCTOFLEET_CACHE", str(tmp_path / "cache"))


def _room() -> World:
    return World(name="report-room", description="", arena=Arena((0.0, 0.0), (2.0, 2.0)),
                 evaluation=Aabb((0.0, 0.0, 0.0), (2.0, 2.0, 0.5)), obstacles=(), starts=((1.0, 1.0, 0.0),))


def test_a_pipe_gets_two_lines_then_one_and_no_bar() -> None:
    s = TruthSettings(headings=4)
    err = io.StringIO()
    vol = cached_explorable_volume(_room(), s, StderrTruthReport(err))
    lines = err.getvalue().splitlines()
    assert lines[0] == "computing the explorable volume of report-room (cached for later runs)..."
    assert lines[1].startswith(f"explorable volume of report-room: {vol.volume_m3:.3f} m3 (")
    assert len(lines) == 2 and "\r" not in err.getvalue()
    again = io.StringIO()
    cached_explorable_volume(_room(), s, StderrTruthReport(again))
    (line,) = again.getvalue().splitlines()
    assert line.startswith("using the cached explorable volume of report-room (") and ".npz)" in line


def test_a_terminal_gets_a_progress_bar() -> None:
    err = _Terminal()
    cached_explorable_volume(_room(), TruthSettings(headings=4, poses_per_batch=10), StderrTruthReport(err))
    text = err.getvalue()
    assert text.startswith("computing the explorable volume of report-room (cached for later runs)...\n")
    assert "sensor sweep" in text and "pose" in text and "\r" in text
    assert text.rstrip().splitlines()[-1].startswith("explorable volume of report-room: ")


def test_octofleet_run_says_what_it_computes_then_that_it_uses_the_cache(tmp_path) -> None:
    world = tmp_path / "tiny-report.yaml"
    world.write_text(TINY)
    env = {**os.environ, "OCTOFLEET_CACHE": str(tmp_path / "cli-cache")}
    cmd = [sys.executable, "-m", "services.cli", "run", "--world", str(world), "--max-sim-s", "0.5"]
    runs = [subprocess.run(cmd, capture_output=True, text=True, timeout=TIMEOUT_S, cwd=REPO, env=env)
            for _ in range(2)]
    for r in runs:
        assert r.returncode == 0, r.stderr
        assert json.loads(r.stdout.splitlines()[-1])["world"] == "tiny-report"  # the summary stays last
    first, second = (r.stderr.splitlines() for r in runs)
    assert first[0] == "computing the explorable volume of tiny-report (cached for later runs)..."
    assert first[1].startswith("explorable volume of tiny-report: ")
    assert second[0].startswith("using the cached explorable volume of tiny-report (")
    assert str(tmp_path / "cli-cache" / "truth") in second[0]
