"""``run --record`` leaves the run unchanged and holds every put; ``score`` gives back the run's summary."""

from __future__ import annotations

import json
import subprocess
import sys
from collections import Counter
from pathlib import Path

import pytest

from services.recording.mcap_file import RecordingReader
from services.recording.schemas import FOXGLOVE, PUT, REPLY
from services.recording.score import score_recording
from shared.bus.keys import Keys

from .conftest import MAX_SIM_S, without_wall

pytestmark = pytest.mark.slow

OCTOFLEET = str(Path(sys.executable).with_name("octofleet"))
KEYS = Keys("episode")


@pytest.mark.parametrize("name", ["single", "multi"])
def test_recording_does_not_change_the_run(recorded_runs, name: str) -> None:
    run = recorded_runs[name]
    assert without_wall(run.recorded) == without_wall(run.plain)
    assert run.plain["done_reason"] == "timeout" and run.plain["path_length_total_m"] > 0


@pytest.mark.parametrize("name", ["single", "multi"])
def test_score_recomputes_the_summary(recorded_runs, name: str) -> None:
    run = recorded_runs[name]
    assert without_wall(score_recording(str(run.path))) == without_wall(run.recorded)


def test_score_command_prints_the_runs_json_line(recorded_runs) -> None:
    run = recorded_runs["multi"]
    proc = subprocess.run([OCTOFLEET, "score", str(run.path)], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    printed = json.loads(proc.stdout.strip().splitlines()[-1])
    assert list(printed) == list(run.recorded)
    assert without_wall(printed) == without_wall(run.recorded)


def test_every_put_is_recorded_on_the_sim_clock(recorded_runs) -> None:
    run = recorded_runs["multi"]
    rec = RecordingReader(run.path)
    msgs = list(rec.messages())
    puts = Counter(m.topic for m in msgs if m.bus == PUT)
    steps = round(MAX_SIM_S * 20)  # clock, truth and odometry at 20 Hz
    assert puts[KEYS.sim_clock] == steps and puts[KEYS.sim_truth] == steps
    for r in ("r1", "r2"):
        assert puts[KEYS.sim_odom(r)] == steps and puts[KEYS.sim_depth(r)] == MAX_SIM_S * 5
        assert puts[KEYS.sim_slam(r)] == MAX_SIM_S * 2
        assert min(puts[KEYS.robot_state(r)], puts[KEYS.robot_cloud(r)], puts[KEYS.robot_cmd_vel(r)]) > 0
    assert puts[KEYS.server_goals] > 0 and puts[KEYS.evaluator_metrics] == MAX_SIM_S  # 1 Hz
    times = [m.log_time_ns for m in msgs]
    assert times == sorted(times) and times[-1] == round(rec.end["sim_s"] * 1e9)
    assert rec.start["world"] == "thesis-multi" and rec.start["strategy_settings"] == run.recorded[
        "strategy_settings"]


def test_foxglove_and_reply_channels_are_in_the_file_and_maps_are_sampled(recorded_runs) -> None:
    rec = RecordingReader(recorded_runs["multi"].path)
    counts = Counter((m.bus, m.topic, m.schema) for m in rec.messages((FOXGLOVE, REPLY)))
    by_topic = {t: n for (_, t, _), n in counts.items()}
    schemas = {t: s for (_, t, s) in counts}
    assert schemas["/tf"] == "foxglove.FrameTransforms" and schemas["/map/grid"] == "foxglove.Grid"
    assert schemas["/map/occupied"] == "foxglove.PointCloud"
    assert schemas["/paths/r1"] == "foxglove.PosesInFrame"
    assert schemas["/robots"] == "foxglove.SceneUpdate" and schemas["/goals"] == "foxglove.SceneUpdate"
    # maps every 5 sim s, never more; the raw channels are never thinned (test above)
    for topic in ("/map/grid", "/map/occupied", KEYS.server_map2d, KEYS.server_map_bt):
        assert 2 <= by_topic[topic] <= MAX_SIM_S / 5 + 1, (topic, by_topic[topic])
    single = {m.topic for m in RecordingReader(recorded_runs["single"].path).messages((FOXGLOVE,))}
    assert "/tf" in single and "/map/grid" not in single  # no server, no map
