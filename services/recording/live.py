"""``octofleet up --record FILE.mcap`` and ``--foxglove-port P``: the fleet's bus, recorded and/or served to
Foxglove live, from the launcher's own Zenoh session.

The tap connects to the fleet's hub as soon as the sim listens, before the other services start, and
subscribes to the fleet's ``**``. Zenoh callbacks only stamp each sample with the latest ``sim/clock`` time
(ns) and queue it; one writer thread writes the queue to the MCAP file and feeds the Foxglove view, whose
messages go to the file and/or foxglove-sdk's WebSocket server. A sampler thread queries the server's
replies every ``map_period_s`` sim seconds and queues them too, so the file has a single writer.
"""

from __future__ import annotations

import contextlib
import logging
import queue
import threading
import time
from pathlib import Path

import foxglove

from services.bus.zenoh_bus import ZenohBus, ZenohBusSettings
from services.errors import CliError
from services.recording.episode_tap import record_replies, sample_replies, world_text
from services.recording.foxglove_view import FIXED_TOPICS, FoxgloveView
from services.recording.mcap_file import McapRecording, RecordingError, sim_ns
from shared.bus.base import Sample
from shared.bus.keys import Keys
from shared.messages import ClockMsg, MessageError

log = logging.getLogger("octofleet.record")

_REPLIES = "replies"  # queue item tag for a sample of the server's replies


class FoxgloveServer:
    """foxglove-sdk's WebSocket server on its own context, one protobuf channel per topic."""

    def __init__(self, port: int, host: str = "127.0.0.1") -> None:
        self.context = foxglove.Context()
        try:
            self.server = foxglove.start_server(name="octofleet", host=host, port=port, context=self.context)
        except Exception as exc:  # the SDK raises its own error types for a port in use
            raise CliError(f"--foxglove-port {port}: cannot serve on {host}: {exc}") from None
        self.port = port
        self._channels: dict[str, foxglove.Channel] = {}
        for topic, cls in FIXED_TOPICS.items():  # advertised at once, so a client sees them before data
            self._channel(topic, cls.get_schema())

    def _channel(self, topic: str, schema) -> foxglove.Channel:
        ch = self._channels.get(topic)
        if ch is None:
            ch = self._channels[topic] = foxglove.Channel(topic, schema=schema, message_encoding="protobuf",
                                                          context=self.context)
        return ch

    def __call__(self, topic: str, schema, data: bytes, t_ns: int) -> None:
        self._channel(topic, schema).log(data, log_time=t_ns)

    def stop(self) -> None:
        """Stop serving."""
        self.server.stop()


class LiveTap:
    """Records and/or serves a running fleet: ``start(hub)`` once the hub listens, ``close(end)``."""

    def __init__(self, fleet: str, meta: dict, record: Path | None, foxglove_port: int | None,
                 lease_s: float = 10.0, map_period_s: float = 5.0, with_server: bool = True) -> None:
        self.keys = Keys(fleet)
        self.lease_s = lease_s
        self.map_period_ns = sim_ns(map_period_s)
        self.with_server = with_server
        self.ws = FoxgloveServer(foxglove_port) if foxglove_port else None
        try:
            self.rec = McapRecording(record, fleet, meta) if record is not None else None
        except RecordingError as exc:
            if self.ws is not None:
                self.ws.stop()
            raise CliError(str(exc)) from None
        self.view = FoxgloveView(fleet, self._foxglove)
        self.bus: ZenohBus | None = None
        self.now_ns = 0
        self._lock = threading.Lock()
        self._queue: queue.SimpleQueue = queue.SimpleQueue()
        self._stop = threading.Event()
        self._threads: list[threading.Thread] = []

    def _foxglove(self, topic: str, schema, data: bytes, t_ns: int) -> None:
        if self.rec is not None:
            self.rec.foxglove(topic, schema, data, t_ns)
        if self.ws is not None:
            self.ws(topic, schema, data, t_ns)

    def start(self, hub: str) -> None:
        """Connect to the fleet's hub and start listening, writing and sampling."""
        self.bus = ZenohBus(ZenohBusSettings(connect=(hub,), lease_s=self.lease_s))
        self.bus.subscribe(self.keys.all, self._on_sample)
        loops = [self._write_loop, *([self._sample_loop] if self.with_server else [])]
        self._threads = [threading.Thread(target=f, name=f"record{f.__name__}", daemon=True) for f in loops]
        for t in self._threads:
            t.start()

    def _on_sample(self, sample: Sample) -> None:
        with self._lock:
            if sample.key == self.keys.sim_clock:
                with contextlib.suppress(MessageError):
                    self.now_ns = max(self.now_ns, sim_ns(ClockMsg.decode(sample.payload).sim_s))
            self._queue.put((sample.key, sample.payload, self.now_ns))

    def _sample_loop(self) -> None:
        next_ns = 0
        while not self._stop.wait(0.05):
            now = self.now_ns
            if now < next_ns or self.bus is None:
                continue
            next_ns = now + self.map_period_ns
            try:
                replies = sample_replies(self.bus, self.keys, timeout_s=1.0)
            except Exception as exc:  # a closing session: stop sampling
                log.debug("reply sampling stopped: %s", exc)
                return
            self._queue.put((_REPLIES, replies, now))

    def _write_loop(self) -> None:
        while True:
            try:
                key, payload, t_ns = self._queue.get(timeout=0.2)
            except queue.Empty:
                if self._stop.is_set():
                    return
                continue
            try:
                self._write(key, payload, t_ns)
            except Exception:  # one bad sample must not end the recording
                log.exception("recording: could not write a sample on %s", key)

    def _write(self, key: str, payload, t_ns: int) -> None:
        if key == _REPLIES:
            record_replies(self.rec, self.view, payload, t_ns)
            return
        if self.rec is not None:
            self.rec.put(key, payload, t_ns)
        self.view.on_put(key, payload, t_ns)

    def close(self, end: dict | None = None) -> None:
        """Stop listening, write what is queued, complete the file and stop the server."""
        if self.bus is not None:
            self.bus.close()
        self._stop.set()
        deadline = time.monotonic() + 30.0
        for t in self._threads:
            t.join(max(0.1, deadline - time.monotonic()))
        if self.rec is not None:
            self.rec.close(None if end is None else {**end, "messages": self.rec.messages})
            log.info("recorded %d messages to %s", self.rec.messages, self.rec.path)
        if self.ws is not None:
            self.ws.stop()


def open_tap(cfg) -> LiveTap | None:
    """Return the tap ``octofleet up``'s flags ask for (``cfg``: an UpConfig), or None. Raises CliError."""
    if cfg.record is None and cfg.foxglove_port is None:
        return None
    from services.worlds import load_world

    source = load_world(cfg.world).source
    meta = {
        "origin": "up",
        "world": cfg.world_name or cfg.world,
        "world_source": cfg.world,
        "world_yaml": world_text(source),
        "robots": cfg.robots,
        "strategy": cfg.strategy,
        "seed": cfg.seed,
        "max_sim_s": cfg.max_sim_s,
        "stop_at_percent": None,
        "exit_when_done": cfg.exit_when_done,
        "rtf": cfg.rtf,
        "strategy_settings": cfg.strategy_settings,
    }
    return LiveTap(cfg.fleet, meta, cfg.record, cfg.foxglove_port, cfg.lease_s,
                   with_server=cfg.coordinator is not None)
