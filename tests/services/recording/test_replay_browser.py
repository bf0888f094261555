"""A recording of a 3-robot thesis-multi run: mcap's own reader lists every channel, ``score`` gives the
run's summary, and ``replay`` feeds the dashboard, where a real browser shows the three robots drawn on
the map and one table row each."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import urllib.request
from pathlib import Path

import pytest
from mcap.reader import make_reader

from services.bus.zenoh_bus import free_tcp_port
from services.recording.score import score_recording
from services.runner.episode import EpisodeConfig, run_episode
from services.worlds import load_world

from ..dashboard.test_browser import (
    CHROMIUM,
    CHROMIUM_ARGS,
    LAUNCH_TIMEOUT_MS,
    MIN_MARKER_FRACTION,
    PAGE_TIMEOUT_MS,
    _frame,
    marker_fractions,
)
from ..fleet_helpers import kill_group, wait_for
from .conftest import without_wall

playwright_sync = pytest.importorskip("playwright.sync_api")
pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(not Path(CHROMIUM).exists(), reason="needs Debian's chromium"),
]

ROBOTS = ["r1", "r2", "r3"]
MAX_SIM_S = 10.0  # sim seconds: the three robots are on the map from the start
# The page's robot colours (services/dashboard/static/app.js COLOURS), in name order.
MARKER_RGB = {"r1": (0x4D, 0xAB, 0xF7), "r2": (0xFF, 0x92, 0x2B), "r3": (0x51, 0xCF, 0x66)}
FOXGLOVE_TOPICS = {"/tf", "/robots", "/goals", "/map/occupied", "/map/grid", *(f"/paths/{r}" for r in ROBOTS)}
REPLAY_START_S = 120
OCTOFLEET = str(Path(sys.executable).with_name("octofleet"))


@pytest.fixture(scope="module")
def recording(tmp_path_factory) -> tuple[Path, dict]:
    """Return a 3-robot thesis-multi recording and the summary its run printed."""
    path = tmp_path_factory.mktemp("three") / "run.mcap"
    cfg = EpisodeConfig(load_world("thesis-multi"), 3, "oens", seed=1, max_sim_s=MAX_SIM_S, record=path)
    return path, run_episode(cfg)


def test_mcaps_reader_lists_every_channel(recording):
    path, _ = recording
    with path.open("rb") as fh:
        reader = make_reader(fh)
        topics = {c.topic for c in reader.get_summary().channels.values()}
        counts = {}
        for _schema, channel, _message in reader.iter_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
    for r in ROBOTS:
        for kind in ("state", "cloud", "cmd_vel"):
            assert f"octofleet/episode/robot/{r}/{kind}" in topics
    assert "octofleet/episode/server/goals" in topics
    assert topics >= FOXGLOVE_TOPICS, FOXGLOVE_TOPICS - topics
    assert all(counts.get(t, 0) > 0 for t in FOXGLOVE_TOPICS)


def test_the_recording_scores_to_the_runs_summary(recording):
    path, summary = recording
    assert without_wall(score_recording(str(path))) == without_wall(summary)


def test_replay_shows_the_three_robots_in_the_browser(recording, tmp_path):
    path, _ = recording
    port = free_tcp_port()
    err = (tmp_path / "replay.err").open("w")
    proc = subprocess.Popen([OCTOFLEET, "replay", str(path), "--rtf", "0", "--dashboard-port", str(port)],
                            stdout=subprocess.DEVNULL, stderr=err, stdin=subprocess.DEVNULL,
                            start_new_session=True)
    try:
        base = f"http://127.0.0.1:{port}"
        wait_for("three robots on the dashboard", lambda: _names(base) == ROBOTS, REPLAY_START_S, 0.5)
        with playwright_sync.sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS, headless=True,
                                         timeout=LAUNCH_TIMEOUT_MS)
            try:
                page = browser.new_page(viewport={"width": 1500, "height": 900})
                page.goto(base + "/", timeout=PAGE_TIMEOUT_MS)
                page.wait_for_function("document.querySelectorAll('#robots tbody tr').length === 3",
                                       timeout=PAGE_TIMEOUT_MS)
                names = page.locator("#robots tbody tr td:nth-child(2)").all_inner_texts()
                assert names == ROBOTS
                _assert_markers_drawn(_frame(page))
            finally:
                browser.close()
        proc.send_signal(signal.SIGINT)
        assert proc.wait(60) == 0, (tmp_path / "replay.err").read_text()[-2000:]
    finally:
        kill_group(proc)


def _names(base: str) -> list[str]:
    """Return the robot names the dashboard lists (empty while it does not answer)."""
    try:
        with urllib.request.urlopen(base + "/api/robots", timeout=3) as r:
            return [x["name"] for x in json.loads(r.read())]
    except OSError:
        return []


def _assert_markers_drawn(frame: dict) -> None:
    """Each robot's marker colour fills its disc on the map canvas where the page placed it."""
    assert [r["name"] for r in frame["robots"]] == ROBOTS
    at = {r["name"]: r["at"] for r in frame["robots"]}
    for name, fraction in marker_fractions(frame, MARKER_RGB).items():
        assert fraction >= MIN_MARKER_FRACTION, f"{name} at {at[name]}: {fraction:.0%} its colour"


def test_the_fixture_is_what_the_tests_say(recording):
    _, summary = recording
    assert summary["robots"] == 3 and [r["name"] for r in summary["per_robot"]] == ROBOTS
