"""One exploration episode, deterministic for a seed: the same services as the fleet, composed over the
in-memory bus and stepped by the sim clock. It has no logic of its own beyond starting, stepping, stopping
and writing the summary (a contract: see README)."""

from __future__ import annotations

import csv
import json
import time
from dataclasses import dataclass, field
from pathlib import Path

from services.evaluator.service import EvaluatorService
from services.evaluator.settings import EvaluatorSettings
from services.robot.service import RobotService, build_robot_system
from services.robot.settings import RobotSettings
from services.server.service import ServerService, build_server_core, strategy_server_parts
from services.server.settings import ServerSettings
from services.sim.service import SimService
from services.sim.settings import SimServiceSettings
from services.strategy_settings import StrategyOverrides, effective_settings
from shared.bus.memory import InMemoryNetwork
from shared.strategies import strategy_class
from shared.strategies.base import STRATEGIES
from shared.world import World, check_robot_count
from sim.pybullet_sim import PyBulletSim, SimSettings
from sim.truth import TruthReport, TruthSettings, cached_explorable_volume
from sim.world_knowledge import TrueWorldKnowledge

FLEET = "episode"


@dataclass(frozen=True)
class EpisodeConfig:
    """What to run; times in sim seconds."""

    world: World
    robots: int
    strategy: str
    seed: int
    max_sim_s: float = 1800.0
    stop_at_percent: float | None = None
    timeline_hz: float = 2.0
    sim: SimSettings = field(default_factory=SimSettings)
    overrides: StrategyOverrides = field(default_factory=StrategyOverrides)  # strategy/coordinator settings
    record: Path | None = None  # an MCAP file to record the bus to (services/recording)
    initial_poses: str = "known"  # "unknown": the server registers the robots (issue 15)
    charge_compute: bool = False  # decisions' wall time as sim time (compute_charge.py); nondeterministic


@dataclass
class Episode:
    """The composed services of one episode."""

    cfg: EpisodeConfig
    sim: SimService
    robots: list[RobotService]
    server: ServerService | None
    evaluator: EvaluatorService
    timeline: list[dict] = field(default_factory=list)
    observers: list = field(default_factory=list)  # stepped after the services; they only watch (recorder)
    charged: list = field(default_factory=list)  # --charge-compute: the robots and server as ChargedService

    def services(self) -> list:
        """Return the services stepped after the sim, in a fixed order."""
        return [*self.robots, *([self.server] if self.server else []), self.evaluator]


def build_episode(cfg: EpisodeConfig, truth_report: TruthReport | None = None) -> Episode:
    """Compose sim, robots, server (when the strategy coordinates several robots) and evaluator.

    ``truth_report`` hears about the explorable volume (cached, or swept now). Raises ValueError/KeyError
    (WorldError, unknown strategy) for bad input."""
    check_robot_count(cfg.world, cfg.robots)
    strat = strategy_class(cfg.strategy)
    strategy_settings = STRATEGIES.settings(cfg.strategy, cfg.overrides.strategy)
    knowledge = TrueWorldKnowledge(cfg.world, robots=cfg.robots) if strat.needs_world else None
    truth = cached_explorable_volume(
        cfg.world, TruthSettings.of_body(cfg.sim.body, sensor=cfg.sim.sensor), truth_report
    )
    net = InMemoryNetwork()
    backend = PyBulletSim(cfg.world, cfg.sim, seed=cfg.seed)
    sim = SimService(
        SimServiceSettings(fleet=FLEET, world=cfg.world.name, seed=cfg.seed, initial_poses=cfg.initial_poses),
        net.endpoint("sim"),
        backend,
        cfg.world,
    )
    robots = []
    for i in range(cfg.robots):
        rs = RobotSettings(
            fleet=FLEET,
            name=f"r{i + 1}",
            strategy=cfg.strategy,
            seed=cfg.seed * 1000 + i,
            max_speed_mps=cfg.sim.max_speed_mps,
            max_yaw_rate_radps=cfg.sim.max_yaw_rate_radps,
            strategy_settings=cfg.overrides.strategy,
        )
        reply = sim.join(rs.name)
        if not reply.ok:
            raise ValueError(f"robot {rs.name} cannot join: {reply.reason}")
        system = build_robot_system(rs, reply, knowledge)
        known = reply.pose_known is not False
        robots.append(RobotService(rs, net.endpoint(rs.name), system, frame_known=known))
    server = None
    if cfg.robots > 1 and strat.coordinator is not None:
        ev = cfg.world.evaluation
        ss = ServerSettings(
            fleet=FLEET,
            coordinator=strat.coordinator,
            coordinator_settings=cfg.overrides.coordinator,
            area_min=ev.lo,
            area_max=ev.hi,
            input_workers=0,
            initial_poses=cfg.initial_poses,
            goal_source=None if strat.server_goal_source is None else strat.server_goal_source.value,
        )
        core = build_server_core(ss, *strategy_server_parts(strategy_settings))
        server = ServerService(ss, net.endpoint("server"), core)
    evaluator = EvaluatorService(
        EvaluatorSettings(fleet=FLEET, world=cfg.world.name, stop_at_percent=cfg.stop_at_percent),
        net.endpoint("evaluator"),
        truth,
    )
    return Episode(cfg, sim, robots, server, evaluator)


def run_episode(
    cfg: EpisodeConfig, out_dir: Path | None = None, truth_report: TruthReport | None = None
) -> dict:
    """Run one episode to its end and return the summary (also written to ``out_dir`` when given)."""
    wall0 = time.perf_counter()
    ep = build_episode(cfg, truth_report)
    try:
        if cfg.record is not None:
            from services.recording.episode_tap import EpisodeRecorder

            ep.observers.append(EpisodeRecorder(ep, cfg.record))
        reason = _run(ep)
        ep.evaluator.step(ep.sim.time_s)
        ep.evaluator.refresh()
        summary = _summary(ep, reason, time.perf_counter() - wall0)
        for obs in ep.observers:
            obs.finish(summary)
    finally:
        _close(ep)
    if out_dir is not None:
        write_outputs(Path(out_dir), summary, ep.timeline)
    return summary


def _run(ep: Episode) -> str:
    """Step every service in lockstep until done; return the done reason."""
    cfg = ep.cfg
    next_sample_s = 0.0
    stepped = _charged_services(ep) if cfg.charge_compute else ep.services()
    while True:
        ep.sim.step()
        now = ep.sim.time_s
        for svc in stepped:
            svc.step(now)
        for obs in ep.observers:
            obs.step(now)
        if now + 1e-9 >= next_sample_s:
            next_sample_s = now + 1.0 / cfg.timeline_hz
            _sample(ep, now)
        if ep.evaluator.fleet_done():
            return "no_goals"
        if cfg.stop_at_percent is not None and ep.evaluator.explored_pct >= cfg.stop_at_percent:
            return "explored"
        if now >= cfg.max_sim_s:
            return "timeout"


def _charged_services(ep: Episode) -> list:
    """Return the services to step with the robots' and the server's compute charged (the evaluator not)."""
    from services.runner.compute_charge import ChargedService

    ep.charged = [ChargedService(r.settings.name, r, r.shell.bus) for r in ep.robots]
    if ep.server is not None:
        ep.charged.append(ChargedService("server", ep.server, ep.server.shell.bus))
    return [*ep.charged, ep.evaluator]


def goals_dropped(ep: Episode) -> tuple[dict, dict[str, dict]]:
    """Return the goals dropped into the unreachable sets by reason: the fleet's total (robots and server)
    and each robot's. The server counts the goals its robots report under the reason they give (a goal
    reached and looked from counts under none)."""
    per_robot = {r.settings.name: r.system.unreachable.dropped_counts() for r in ep.robots}
    counts = list(per_robot.values()) + ([ep.server.core.unreachable.dropped_counts()] if ep.server else [])
    total = {k: sum(c[k] for c in counts) for k in (counts[0] if counts else {})}
    return total, per_robot


def _sample(ep: Episode, now: float) -> None:
    """Append one timeline row: sim time, explored %, each robot's true pose and speeds."""
    row = {"sim_s": round(now, 4), "explored_percent": round(ep.evaluator.refresh(), 4)}
    for name in ep.sim.backend.robot_names():
        t = ep.sim.backend.truth(name)
        row.update(
            {
                f"{name}_x": round(t.pose.x, 4),
                f"{name}_y": round(t.pose.y, 4),
                f"{name}_yaw": round(t.pose.yaw, 4),
                f"{name}_v": round(t.v_mps, 4),
                f"{name}_w": round(t.w_radps, 4),
            }
        )
    ep.timeline.append(row)


def _summary(ep: Episode, reason: str, wall_s: float) -> dict:
    c = ep.cfg
    dropped, dropped_by_robot = goals_dropped(ep)
    m = ep.evaluator.metrics()
    charged = {s.name: s.summary() for s in ep.charged} if c.charge_compute else None
    return summary_from_metrics(
        c.world.name,
        c.robots,
        c.strategy,
        c.seed,
        reason,
        ep.sim.time_s,
        wall_s,
        m,
        effective_settings(c.strategy, c.overrides, with_coordinator=ep.server is not None),
        goals_dropped=dropped,
        compute_charged=charged,
        goals_dropped_by_robot=dropped_by_robot,
    )


def summary_from_metrics(
    world: str,
    robots: int,
    strategy: str,
    seed: int,
    reason: str,
    sim_s: float,
    wall_s: float,
    m: dict,
    strategy_settings: dict | None = None,
    time_to_explore_s: float | None = None,
    goals_dropped: dict | None = None,
    compute_charged: dict | None = None,
    goals_dropped_by_robot: dict[str, dict] | None = None,
) -> dict:
    """Return the run summary (the ``octofleet run`` and ``up`` contract) from evaluator metrics.

    ``time_to_explore_s`` defaults to ``sim_s`` (the run ended when it was done); ``octofleet up`` passes the
    sim time at which the fleet was done when it was stopped later. ``goals_dropped`` (by reason) and
    ``compute_charged`` (per service, with --charge-compute) are None where the caller cannot see them;
    ``goals_dropped_by_robot`` (name: by reason) adds each named robot's to its ``per_robot`` row."""
    per_robot = m["per_robot"]
    if goals_dropped_by_robot:
        per_robot = [
            {**row, "goals_dropped": goals_dropped_by_robot[row["name"]]}
            if row.get("name") in goals_dropped_by_robot else row
            for row in per_robot
        ]
    return {
        "world": world,
        "robots": robots,
        "strategy": strategy,
        "seed": seed,
        "done_reason": reason,
        "time_to_explore_s": round(sim_s if time_to_explore_s is None else time_to_explore_s, 4),
        "explored_percent": m["explored_percent"],
        "explored_volume_m3": m["explored_volume_m3"],
        "explorable_volume_m3": m["explorable_volume_m3"],
        "path_length_total_m": m["path_length_total_m"],
        "path_length_mean_m": m["path_length_mean_m"],
        "path_length_sd_m": m["path_length_sd_m"],
        "lateral_stress_total": m["lateral_stress_total"],
        "tangential_stress_total": m["tangential_stress_total"],
        "collisions_total": m["collisions_total"],
        "sim_s": round(sim_s, 4),
        "wall_s": round(wall_s, 3),
        "per_robot": per_robot,
        "strategy_settings": strategy_settings,
        "merge": m.get("merge"),  # initial poses unknown: each robot's registration against the truth
        # Gained later (the contract only gains fields): what the collisions touched.
        "collisions_robot_total": m.get("collisions_robot_total", 0),
        "collisions_world_total": m.get("collisions_world_total", 0),
        # Gained later: goals dropped by reason {unreachable, observed_unexplorable, other} (fleet total;
        # each robot's in per_robot), and the compute charged as sim time (--charge-compute, else None).
        "goals_dropped": goals_dropped,
        "compute_charged": compute_charged,
    }


def write_outputs(out_dir: Path, summary: dict, timeline: list[dict]) -> None:
    """Write ``summary.json`` and ``timeline.csv``."""
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    if timeline:
        with (out_dir / "timeline.csv").open("w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(timeline[-1]))
            w.writeheader()
            w.writerows(timeline)


def _close(ep: Episode) -> None:
    for obs in ep.observers:
        obs.close()
    for svc in ep.services():
        svc.close()
    ep.sim.close()
    ep.sim.backend.close()
