"""The MCAP writer and reader: channels per key, schemas, log times, metadata, and damaged files refused."""

from __future__ import annotations

import os
from pathlib import Path

import foxglove.messages as fm
import pytest
from mcap.reader import make_reader
from mcap.writer import Writer

from services.recording.mcap_file import McapRecording, RecordingError, RecordingReader, sim_ns
from services.recording.schemas import FOXGLOVE, PUT, REPLY
from shared.bus.keys import Keys
from shared.messages import ClockMsg, StateMsg

KEYS = Keys("fl")


def _state(name: str, x: float) -> StateMsg:
    return StateMsg(name, 1.0, (0.0, 0.0, 0.0), (x, 0.0, 0.0), 0.1, "local", None, -1)


@pytest.fixture
def recording(tmp_path: Path) -> Path:
    path = tmp_path / "r.mcap"
    rec = McapRecording(path, "fl", {"world": "w", "robots": 2, "stop_at_percent": None})
    rec.put(KEYS.sim_clock, ClockMsg(0.5).encode(), sim_ns(0.5))
    rec.put(KEYS.robot_state("r1"), _state("r1", 1.0).encode(), sim_ns(0.6))
    rec.put(KEYS.robot_state("r2"), _state("r2", 2.0).encode(), sim_ns(0.6))
    rec.put(KEYS.robot_state("r1"), _state("r1", 3.0).encode(), sim_ns(0.7))
    rec.reply("server_status", b'{"root": "r1"}', sim_ns(0.7))
    rec.foxglove("/tf", fm.FrameTransforms.get_schema(), fm.FrameTransforms().encode(), sim_ns(0.7))
    rec.close({"sim_s": 0.75, "done_reason": "timeout"})
    return path


def test_each_key_is_a_msgpack_channel_with_a_versioned_schema(recording: Path) -> None:
    with recording.open("rb") as fh:
        reader = make_reader(fh)
        summary = reader.get_summary()
        channels = {c.topic: c for c in summary.channels.values()}
        schemas = summary.schemas
        messages = [(ch.topic, m.log_time, m.data) for _, ch, m in reader.iter_messages(log_time_order=False)]
    state = channels[KEYS.robot_state("r1")]
    assert state.message_encoding == "msgpack" and state.metadata["octofleet.bus"] == PUT
    assert schemas[state.schema_id].name == "octofleet.state/1"
    schema = schemas[state.schema_id]
    assert schema.encoding == "jsonschema" and b'"initial_pose"' in schema.data
    assert schemas[channels[KEYS.sim_clock].schema_id].name == "octofleet.clock/1"
    assert channels[KEYS.robot_state("r2")].id != state.id
    assert channels["/tf"].message_encoding == "protobuf"
    assert schemas[channels["/tf"].schema_id].name == "foxglove.FrameTransforms"
    assert channels[KEYS.server_status].metadata["octofleet.bus"] == REPLY
    # payloads exactly as put, log times on the sim clock in ns
    assert messages[1] == (KEYS.robot_state("r1"), 600_000_000, _state("r1", 1.0).encode())
    assert [t for _, t, _ in messages] == [500_000_000, 600_000_000, 600_000_000, 700_000_000, 700_000_000,
                                           700_000_000]


def test_reader_gives_metadata_and_messages_in_order(recording: Path) -> None:
    rec = RecordingReader(recording)
    assert rec.fleet == "fl" and rec.start["robots"] == 2 and rec.start["stop_at_percent"] is None
    assert rec.end == {"sim_s": 0.75, "done_reason": "timeout"}
    puts = list(rec.messages((PUT,)))
    assert [m.topic for m in puts] == [KEYS.sim_clock, KEYS.robot_state("r1"), KEYS.robot_state("r2"),
                                      KEYS.robot_state("r1")]
    assert StateMsg.decode(puts[3].data).pose == (3.0, 0.0, 0.0)
    assert [m.bus for m in rec.messages((REPLY, FOXGLOVE))] == [REPLY, FOXGLOVE]


def test_truncated_random_and_missing_files_are_refused_naming_the_file(recording: Path,
                                                                       tmp_path: Path) -> None:
    data = recording.read_bytes()
    half = tmp_path / "half.mcap"
    half.write_bytes(data[: len(data) // 2])
    noise = tmp_path / "noise.mcap"
    noise.write_bytes(os.urandom(4096))
    for path in (half, noise, tmp_path / "missing.mcap", tmp_path):
        with pytest.raises(RecordingError) as err:
            RecordingReader(path)
        assert str(path) in str(err.value) and "\n" not in str(err.value)
    assert "truncated" in str(pytest.raises(RecordingError, RecordingReader, half).value)


def test_an_mcap_file_that_is_not_a_recording_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "other.mcap"
    with path.open("wb") as fh:
        w = Writer(fh)
        w.start()
        w.finish()
    with pytest.raises(RecordingError, match="not an OctoFleet recording"):
        RecordingReader(path)


def test_an_unwritable_path_is_a_recording_error(tmp_path: Path) -> None:
    with pytest.raises(RecordingError, match="cannot write"):
        McapRecording(tmp_path / "no" / "such" / "dir.mcap", "fl", {})
