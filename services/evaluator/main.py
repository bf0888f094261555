"""The evaluator process: the sim's ground truth and the robots' clouds in, live measures out, stepped on
the sim clock. ``evaluator/status`` answers with the metrics JSON (``fleet_done`` included)."""

from __future__ import annotations

import logging
from dataclasses import dataclass

from services.bus.zenoh_bus import ZenohBus, ZenohBusSettings
from services.evaluator.service import EvaluatorService
from services.evaluator.settings import EvaluatorSettings
from services.process import SimClock, StopFlag, run_on_clock, step_locked
from services.truth_report import StderrTruthReport
from services.worlds import load_world
from sim.pybullet_sim import SimSettings
from sim.truth import TruthSettings, cached_explorable_volume

log = logging.getLogger("octofleet.evaluator")


@dataclass(frozen=True)
class EvaluatorProcessConfig:
    """What the evaluator process runs: its settings and its bus."""

    settings: EvaluatorSettings
    bus: ZenohBusSettings


# Queryables answer from Zenoh threads: metrics() must never overlap a step.
LockedEvaluatorService = step_locked(EvaluatorService, "metrics")


def truth_for(world_name: str):
    """Return the world's explorable volume, as the episode runner computes it (cached on disk)."""
    sim = SimSettings()
    world = load_world(world_name)
    settings = TruthSettings(sensor=sim.sensor, robot_radius_m=sim.robot_radius_m)
    return cached_explorable_volume(world, settings, StderrTruthReport())


def main(config: EvaluatorProcessConfig) -> int:
    """Score the fleet until SIGTERM/SIGINT; return the exit code."""
    stop = StopFlag().install()
    s = config.settings
    truth = truth_for(s.world)
    with ZenohBus(config.bus) as bus:
        clock = SimClock(bus, s.fleet)
        svc = LockedEvaluatorService(s, bus, truth)
        log.info("evaluator %s: world %s, explorable %.3f m3", s.fleet, s.world, truth.volume_m3)
        try:
            run_on_clock(clock, stop, svc.step)
        finally:
            svc.close()
            clock.close()
    return 0
