"""``octofleet run --record``: a tap on the episode's in-memory bus that writes every put to MCAP.

The tap is one more endpoint on the episode's ``InMemoryNetwork`` with a wildcard subscriber on the fleet's
``**``: declared last, it hears every put after the services did, in put order, inline, and it only writes,
so the run is unchanged. Log times are the sim service's time at the put. Between steps (``step``, called by
the runner after the services) it samples the server's replies every ``map_period_s`` sim seconds for the
reply channels and Foxglove's map topics; the server's query handlers only read its state.
"""

from __future__ import annotations

import logging
from pathlib import Path

from services.recording.foxglove_view import FoxgloveView
from services.recording.mcap_file import McapRecording, sim_ns
from shared.bus.base import Sample
from shared.bus.keys import Keys

log = logging.getLogger("octofleet.record")

REPLY_ATTRS = ("server_status", "server_map2d", "server_map_bt", "server_map_voxels")


def world_text(source: str) -> str | None:
    """Return the world file's text, or None when it cannot be read (a world made in memory)."""
    try:
        return Path(source).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError):
        return None


def sample_replies(bus, keys: Keys, timeout_s: float = 1.0) -> dict[str, bytes | None]:
    """Return the first reply to a get on each of the server's reply keys (None: no reply)."""
    out: dict[str, bytes | None] = {}
    for attr in REPLY_ATTRS:
        replies = bus.get(getattr(keys, attr), timeout_s=timeout_s)
        out[attr] = replies[0].payload if replies else None
    return out


def record_replies(
    rec: McapRecording | None, view: FoxgloveView, replies: dict[str, bytes | None], t_ns: int
) -> None:
    """Write the sampled replies to the reply channels (when recording) and hand them to the Foxglove view."""
    if all(v is None for v in replies.values()):
        return
    for attr, payload in replies.items():
        if payload is not None and rec is not None:
            rec.reply(attr, payload, t_ns)
    view.on_replies(t_ns, replies["server_status"], replies["server_map2d"], replies["server_map_bt"])


class EpisodeRecorder:
    """Records one in-process episode (``services.runner.episode``) to ``path``."""

    def __init__(self, ep, path: str | Path, map_period_s: float = 5.0) -> None:
        from services.strategy_settings import effective_settings

        cfg = ep.cfg
        fleet = ep.sim.settings.fleet
        self.ep = ep
        self.keys = Keys(fleet)
        self.map_period_s = map_period_s
        meta = {
            "origin": "run",
            "world": cfg.world.name,
            "world_source": cfg.world.source,
            "world_yaml": world_text(cfg.world.source),
            "robots": cfg.robots,
            "strategy": cfg.strategy,
            "seed": cfg.seed,
            "max_sim_s": cfg.max_sim_s,
            "stop_at_percent": cfg.stop_at_percent,
            "strategy_settings": effective_settings(cfg.strategy, cfg.overrides,
                                                    with_coordinator=ep.server is not None),
        }
        self.rec = McapRecording(path, fleet, meta)
        self.view = FoxgloveView(fleet, self.rec.foxglove, body=cfg.sim.body)
        self.bus = ep.sim.shell.bus.network.endpoint("recorder")
        self.bus.subscribe(self.keys.all, self._on_sample)
        self._next_map_s = 0.0
        self._end: dict | None = None

    def _on_sample(self, sample: Sample) -> None:
        t_ns = sim_ns(self.ep.sim.time_s)
        self.rec.put(sample.key, sample.payload, t_ns)
        self.view.on_put(sample.key, sample.payload, t_ns)

    def step(self, now_s: float) -> None:
        """Sample the server's replies when due (between steps, so the services are at rest)."""
        if now_s + 1e-9 < self._next_map_s:
            return
        self._next_map_s = now_s + self.map_period_s
        record_replies(self.rec, self.view, sample_replies(self.bus, self.keys), sim_ns(now_s))

    def finish(self, summary: dict) -> None:
        """Remember where the run ended, for the end record, with what the bus does not carry and ``score``
        needs: the goals dropped (fleet total and per robot) and the compute charged (--charge-compute)."""
        by_robot = {r["name"]: r["goals_dropped"] for r in summary["per_robot"] if "goals_dropped" in r}
        self._end = {"sim_s": self.ep.sim.time_s, "done_reason": summary["done_reason"],
                     "messages": self.rec.messages, "goals_dropped": summary["goals_dropped"],
                     "goals_dropped_by_robot": by_robot, "compute_charged": summary["compute_charged"]}

    def close(self) -> None:
        """Leave the bus and complete the file."""
        self.bus.close()
        self.rec.close(self._end)
        log.info("recorded %d messages to %s", self.rec.messages, self.rec.path)
