"""``octofleet score FILE.mcap``: the run's summary recomputed from its recording alone.

The recorded puts are put again, in their recorded order, on a fresh in-memory bus where an
``EvaluatorService`` listens, exactly as it listened in the run; it is stepped at each recorded sim time, as
the runner stepped it. The world, the robots, the strategy, the seed, the run's limits and the effective
strategy settings come from the recording's ``octofleet`` metadata, and the end time from ``octofleet.end``,
with what the bus does not carry: the goals the robots and the server dropped (``goals_dropped``, and each
robot's in ``goals_dropped_by_robot``) and the compute charged (``compute_charged``). A recording without
them (made before they were recorded, or by ``up``) scores them as null, and its robots' rows without
``goals_dropped``, as ``octofleet up`` reports them.
The done reason is recomputed by the run's rules: ``no_goals`` when the evaluator sees the fleet done, else
``explored`` when ``--stop-at-percent`` was reached, else ``timeout`` (``up`` recordings: ``no_goals`` only
with ``--exit-when-done``, ``timeout`` at ``--max-sim-s``, else ``interrupted``).
"""

from __future__ import annotations

import time

from services.evaluator.service import EvaluatorService
from services.evaluator.settings import EvaluatorSettings
from services.recording.mcap_file import RecordingError, RecordingReader
from services.recording.schemas import PUT
from services.runner.episode import summary_from_metrics
from services.worlds import load_world
from shared.bus.memory import InMemoryNetwork
from shared.world import World, WorldError, parse_world
from sim.pybullet_sim import SimSettings
from sim.truth import TruthSettings, cached_explorable_volume


def recorded_world(rec: RecordingReader) -> World:
    """Return the recorded world: the file text kept in the recording, else the world it names."""
    text = rec.start.get("world_yaml")
    try:
        if isinstance(text, str) and text:
            return parse_world(text, f"{rec.path} (recorded world)")
        return load_world(str(rec.start.get("world_source") or rec.start.get("world")))
    except WorldError as exc:
        raise RecordingError(f"{rec.path}: the recorded world cannot be loaded: {exc}") from None


def score_recording(path: str) -> dict:
    """Return the summary recomputed from the recording at ``path``. Raises RecordingError."""
    wall0 = time.perf_counter()
    rec = RecordingReader(path)
    meta = rec.start
    world = recorded_world(rec)
    sim = SimSettings()
    truth = cached_explorable_volume(world, TruthSettings.of_body(sim.body, sensor=sim.sensor))
    stop = meta.get("stop_at_percent")
    net = InMemoryNetwork()
    evaluator = EvaluatorService(
        EvaluatorSettings(fleet=rec.fleet, world=world.name, stop_at_percent=stop),
        net.endpoint("evaluator"),
        truth,
    )
    player = net.endpoint("player")
    end_s = _end_s(rec)
    end_ns = None if end_s is None else int(round(end_s * 1e9))
    current = None
    try:
        for m in rec.messages((PUT,)):
            if end_ns is not None and m.log_time_ns > end_ns:
                break
            if current is not None and m.log_time_ns != current:
                evaluator.step(current / 1e9)
            current = m.log_time_ns
            player.put(m.topic, m.data)
        sim_s = end_s if end_s is not None else (current or 0) / 1e9
        evaluator.step(sim_s)
        evaluator.refresh()
        metrics = evaluator.metrics()
        reason = _done_reason(meta, evaluator, sim_s)
    finally:
        evaluator.close()
        player.close()
    robots = max(int(meta.get("robots") or 0), len(metrics.get("per_robot", [])))
    # up: a fleet that was done explored until then, however long it ran on (services/launcher/main.py).
    explore_s = evaluator.done_at_s if meta.get("origin") == "up" and reason == "no_goals" else None
    return summary_from_metrics(str(meta.get("world") or world.name), robots, str(meta.get("strategy")),
                                int(meta.get("seed") or 0), reason, sim_s, time.perf_counter() - wall0,
                                metrics, meta.get("strategy_settings"), time_to_explore_s=explore_s,
                                goals_dropped=_end_object(rec, "goals_dropped"),
                                compute_charged=_end_object(rec, "compute_charged"),
                                goals_dropped_by_robot=_end_object(rec, "goals_dropped_by_robot"))


def _end_object(rec: RecordingReader, key: str) -> dict | None:
    """Return an object the end record carries for the summary (None when absent: an older recording, or
    ``up``'s, which does not see it). Raises RecordingError for a value that is not an object."""
    value = (rec.end or {}).get(key)
    if value is None or isinstance(value, dict):
        return value
    raise RecordingError(f"{rec.path}: the end record's {key!r} is not an object: {str(value)[:80]!r}")


def _end_s(rec: RecordingReader) -> float | None:
    """Return the recorded end time in sim seconds, or None without an end record."""
    try:
        return float(rec.end["sim_s"]) if rec.end else None
    except (KeyError, TypeError, ValueError):
        return None


def _done_reason(meta: dict, evaluator: EvaluatorService, sim_s: float) -> str:
    """Return the done reason by the rules of the command that made the recording."""
    max_s = meta.get("max_sim_s")
    if meta.get("origin") == "up":
        if evaluator.done_at_s is not None:  # done at some point: up says no_goals however it stopped
            return "no_goals"
        return "timeout" if max_s is not None and sim_s >= float(max_s) else "interrupted"
    stop = meta.get("stop_at_percent")
    if evaluator.fleet_done():
        return "no_goals"
    if stop is not None and evaluator.explored_pct >= float(stop):
        return "explored"
    return "timeout"
