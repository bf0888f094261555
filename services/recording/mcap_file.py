"""Writing and reading OctoFleet's MCAP recordings with the ``mcap`` package.

A recording holds, in the order they were put: the bus channels, the sampled reply channels and the
Foxglove channels (see ``schemas``), every message stamped with its log time on the sim clock (ns). A
metadata record ``octofleet`` comes first (what ``score`` needs: world, robots, strategy, seed, the run's
limits, the effective strategy settings) and ``octofleet.end`` last (the sim time the run ended at).

The reader checks the whole file (structure, CRCs, the footer) before anything uses it, so a broken or
truncated file is refused with one line naming it.
"""

from __future__ import annotations

import json
import struct
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import zstandard
from mcap.exceptions import McapError
from mcap.records import Channel, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer

from services.recording.schemas import (
    BUS_META,
    FORMAT,
    FOXGLOVE,
    META_END,
    META_START,
    PUT,
    REPLY,
    REPLY_KINDS,
    message_schema,
    put_kind,
    schema_name,
    sniff_kind,
)
from shared.bus.keys import Keys

LIBRARY = "octofleet"


class RecordingError(ValueError):
    """A file is not a complete, readable OctoFleet recording. The message names the file."""


def sim_ns(sim_s: float) -> int:
    """Return sim seconds as integer nanoseconds (MCAP log times)."""
    return max(0, int(round(sim_s * 1e9)))


class McapRecording:
    """One MCAP file being written. Not thread-safe: one caller at a time."""

    def __init__(self, path: str | Path, fleet: str, meta: dict) -> None:
        self.path = Path(path)
        self.keys = Keys(fleet)
        try:
            self._file = self.path.open("wb")
        except OSError as exc:
            raise RecordingError(f"{self.path}: cannot write the recording: {exc.strerror or exc}") from None
        self._writer = Writer(self._file, compression=CompressionType.ZSTD, enable_data_crcs=True)
        self._writer.start(library=LIBRARY)
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self.messages = 0
        self.last_ns = 0
        self._closed = False
        self._writer.add_metadata(META_START, {"format": FORMAT, "fleet": fleet, **_strings(meta)})

    def _schema(self, name: str, encoding: str, data: bytes) -> int:
        sid = self._schemas.get(name)
        if sid is None:
            sid = self._schemas[name] = self._writer.register_schema(name, encoding, data)
        return sid

    def _channel(self, topic: str, encoding: str, schema_id: int, bus: str) -> int:
        cid = self._channels.get(topic)
        if cid is None:
            cid = self._writer.register_channel(topic, encoding, schema_id, {BUS_META: bus})
            self._channels[topic] = cid
        return cid

    def _add(self, cid: int, t_ns: int, data: bytes) -> None:
        self._writer.add_message(cid, log_time=t_ns, data=data, publish_time=t_ns, sequence=self.messages)
        self.messages += 1
        self.last_ns = max(self.last_ns, t_ns)

    def put(self, key: str, payload: bytes, t_ns: int) -> None:
        """Record one bus put, its payload exactly as it travelled."""
        cid = self._channels.get(key)
        if cid is None:
            kind = put_kind(self.keys.fleet, key)
            kind = sniff_kind(payload) if kind == "unknown" else kind
            sid = self._schema(schema_name(kind), "jsonschema", message_schema(kind))
            cid = self._channel(key, "msgpack", sid, PUT)
        self._add(cid, t_ns, payload)

    def reply(self, attr: str, payload: bytes, t_ns: int) -> None:
        """Record one reply to a query on ``Keys.<attr>`` (``server_status``, ``server_map2d``...)."""
        key = getattr(self.keys, attr)
        cid = self._channels.get(key)
        if cid is None:
            name, schema_encoding, encoding = REPLY_KINDS[attr]
            cid = self._channel(key, encoding, self._schema(name, schema_encoding, b""), REPLY)
        self._add(cid, t_ns, payload)

    def foxglove(self, topic: str, schema, data: bytes, t_ns: int) -> None:
        """Record one Foxglove message (``schema``: a ``foxglove.Schema``, protobuf)."""
        cid = self._channels.get(topic)
        if cid is None:
            sid = self._schema(schema.name, schema.encoding, bytes(schema.data))
            cid = self._channel(topic, "protobuf", sid, FOXGLOVE)
        self._add(cid, t_ns, data)

    def close(self, end: dict | None = None) -> None:
        """Write the end record (when given) and the summary section, and close the file. Idempotent."""
        if self._closed:
            return
        self._closed = True
        try:
            if end is not None:
                self._writer.add_metadata(META_END, _strings(end))
            self._writer.finish()
        finally:
            self._file.close()


def _strings(d: dict) -> dict[str, str]:
    """Return metadata values as strings: strings as they are, anything else as JSON."""
    return {k: v if isinstance(v, str) else json.dumps(v) for k, v in d.items()}


def _values(d: dict[str, str]) -> dict:
    """Invert ``_strings`` for the keys whose value is JSON."""
    out: dict = {}
    for k, v in d.items():
        try:
            out[k] = json.loads(v)
        except ValueError:
            out[k] = v
    return out


@dataclass(frozen=True)
class Recorded:
    """One recorded message."""

    topic: str
    bus: str  # put, reply or foxglove
    schema: str
    log_time_ns: int
    data: bytes


# Exceptions the mcap reader raises for damaged input (EOF inside a record, bad magic, bad CRC, bad
# compression frames, nonsense lengths).
_READ_ERRORS = (McapError, EOFError, struct.error, ValueError, OSError, MemoryError, KeyError, IndexError,
                UnicodeDecodeError, RuntimeError, zstandard.ZstdError)


class RecordingReader:
    """An OctoFleet recording, checked whole on opening. Raises RecordingError naming the file."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        if not self.path.is_file():
            what = "no such file" if not self.path.exists() else "not a file"
            raise RecordingError(f"{self.path}: {what}")
        self.start: dict = {}
        self.end: dict | None = None
        self._check()

    def _fail(self, why: str) -> RecordingError:
        return RecordingError(f"{self.path}: not a valid MCAP recording ({why})")

    def _check(self) -> None:
        """Read every record (chunks not unpacked) to the footer: structure, CRCs and metadata."""
        found_start = False
        try:
            with self.path.open("rb") as fh:
                for record in StreamReader(fh, emit_chunks=True, validate_crcs=True).records:
                    if isinstance(record, Metadata) and record.name == META_START:
                        self.start, found_start = _values(record.metadata), True
                    elif isinstance(record, Metadata) and record.name == META_END:
                        self.end = _values(record.metadata)
        except _READ_ERRORS as exc:
            raise self._fail(_describe(exc)) from None
        if not found_start or self.start.get("format") != FORMAT:
            raise RecordingError(f"{self.path}: an MCAP file, but not an OctoFleet recording (no "
                                 f"'{META_START}' metadata of format {FORMAT})")

    @property
    def fleet(self) -> str:
        """Return the fleet whose keys the recording holds."""
        return str(self.start.get("fleet", "default"))

    def messages(self, buses: tuple[str, ...] = (PUT, REPLY, FOXGLOVE)) -> Iterator[Recorded]:
        """Yield the recorded messages on the given kinds of channel, in the order they were written."""
        schemas: dict[int, str] = {}
        channels: dict[int, tuple[str, str, str]] = {}
        try:
            with self.path.open("rb") as fh:
                for record in StreamReader(fh, validate_crcs=True).records:
                    if isinstance(record, Message):
                        topic, bus, schema = channels[record.channel_id]
                        if bus in buses:
                            yield Recorded(topic, bus, schema, record.log_time, record.data)
                    elif isinstance(record, Channel):
                        bus = record.metadata.get(BUS_META, FOXGLOVE if record.topic.startswith("/") else PUT)
                        channels[record.id] = (record.topic, bus, schemas.get(record.schema_id, ""))
                    elif isinstance(record, Schema):
                        schemas[record.id] = record.name
        except _READ_ERRORS as exc:
            raise self._fail(_describe(exc)) from None


def _describe(exc: BaseException) -> str:
    """Return a short reason for a read failure."""
    name = type(exc).__name__
    text = str(exc).strip().splitlines()[0][:120] if str(exc).strip() else ""
    if name == "EndOfFile" or isinstance(exc, EOFError | struct.error):
        return "it ends inside a record: truncated or still being written"
    return f"{name}: {text}" if text else name
