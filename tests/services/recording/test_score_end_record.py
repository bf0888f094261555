"""What ``score`` takes from a recording's end record (what the bus does not carry), old ones included."""

from __future__ import annotations

from pathlib import Path

import pytest

from services.recording.mcap_file import McapRecording, RecordingError, RecordingReader
from services.recording.score import _end_object
from services.runner.episode import summary_from_metrics

DROPPED = {"unreachable": 1, "observed_unexplorable": 2, "other": 0}
END_KEYS = ("goals_dropped", "goals_dropped_by_robot", "compute_charged")


def _recording(path: Path, end: dict | None) -> RecordingReader:
    McapRecording(path, "fl", {"world": "w", "robots": 1}).close(end)
    return RecordingReader(path)


def test_an_old_recording_scores_the_unseen_fields_as_null(tmp_path: Path) -> None:
    old = _recording(tmp_path / "old.mcap", {"sim_s": 1.0, "done_reason": "timeout", "messages": 0})
    unfinished = _recording(tmp_path / "unfinished.mcap", None)
    for rec in (old, unfinished):
        assert [_end_object(rec, k) for k in END_KEYS] == [None, None, None]


def test_the_end_record_carries_the_dropped_goals_and_the_compute_charged(tmp_path: Path) -> None:
    charged = {"r1": {"charged_s": 0.5, "max_step_s": 0.1, "steps": 7}}
    end = {"sim_s": 1.0, "done_reason": "timeout", "goals_dropped": DROPPED,
           "goals_dropped_by_robot": {"r1": DROPPED}, "compute_charged": charged}
    rec = _recording(tmp_path / "new.mcap", end)
    assert [_end_object(rec, k) for k in END_KEYS] == [DROPPED, {"r1": DROPPED}, charged]


def test_a_malformed_end_field_is_refused_naming_the_file(tmp_path: Path) -> None:
    rec = _recording(tmp_path / "bad.mcap", {"sim_s": 1.0, "goals_dropped": [1, 2]})
    with pytest.raises(RecordingError, match=r"bad\.mcap.*'goals_dropped' is not an object"):
        _end_object(rec, "goals_dropped")


def test_the_summary_adds_each_named_robots_dropped_goals_to_its_row() -> None:
    rows = [{"name": "r1", "path_length_m": 1.0}, {"name": "r2", "path_length_m": 2.0}]
    m = {k: 0.0 for k in ("explored_percent", "explored_volume_m3", "explorable_volume_m3",
                          "path_length_total_m", "path_length_mean_m", "path_length_sd_m",
                          "lateral_stress_total", "tangential_stress_total", "collisions_total")}
    m["per_robot"] = rows

    def summary(**kw) -> dict:
        return summary_from_metrics("w", 2, "oens", 1, "timeout", 1.0, 0.1, m, **kw)

    assert summary()["per_robot"] == rows and summary()["goals_dropped"] is None
    s = summary(goals_dropped=DROPPED, goals_dropped_by_robot={"r2": DROPPED})
    assert s["per_robot"] == [rows[0], {**rows[1], "goals_dropped": DROPPED}]
    assert list(s["per_robot"][1])[-1] == "goals_dropped" and s["goals_dropped"] == DROPPED
    assert "goals_dropped" not in rows[1]  # the metrics are not changed
