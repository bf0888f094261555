"""``octofleet run``: one deterministic episode (unless --charge-compute); the summary is the last line of
stdout (a contract)."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from services.errors import CliError
from services.recording.paths import check_record_path
from services.strategy_settings import add_strategy_settings_flags, effective_settings, overrides_from_args
from services.worlds import load_world
from shared.strategies import available_strategies
from shared.world import WorldError, check_robot_count

INITIAL_POSES = ("known", "unknown")  # --initial-poses (run and up)


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``run`` command."""
    p = sub.add_parser("run", help="run one deterministic episode (all services in one process)")
    p.add_argument("--world", required=True, help="a shipped world's name or a path to a world file")
    p.add_argument("--robots", type=int, default=1, help="number of robots (default 1)")
    p.add_argument("--strategy", default="oens", help="exploration strategy (default oens)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--max-sim-s", type=float, default=1800.0, help="sim-time limit in seconds (default 1800)")
    p.add_argument("--stop-at-percent", type=float, default=None, help="end once this explored %% is reached")
    p.add_argument("--out", type=Path, default=None, help="folder for summary.json and timeline.csv")
    p.add_argument("--record", type=Path, default=None, metavar="FILE.mcap",
                   help="record every bus message (and Foxglove channels) to this MCAP file")
    p.add_argument("--charge-compute", action="store_true",
                   help="charge the wall time of each robot's and the server's decisions as sim time (a step "
                   "that takes w s of wall time takes effect w s of sim time later, and its service is busy "
                   "until then); such a run is NOT bit-deterministic")
    p.add_argument("--initial-poses", choices=INITIAL_POSES, default="known",
                   help="known (default): the server merges from the start poses; unknown: only the sim "
                   "and the evaluator know them, the server registers the robots' maps")
    add_strategy_settings_flags(p)
    p.set_defaults(func=run_command)


def run_command(args: argparse.Namespace) -> int:
    """Validate the arguments, run the episode and print the summary."""
    from services.runner.episode import EpisodeConfig, run_episode
    from services.truth_report import StderrTruthReport

    strategy = _strategy(args.strategy)
    overrides = overrides_from_args(args)
    effective_settings(strategy, overrides)  # refuses an unknown key or a bad value before the run
    cfg = EpisodeConfig(
        world=_world(args.world, args.robots),
        robots=args.robots,
        strategy=strategy,
        seed=args.seed,
        max_sim_s=_positive(args.max_sim_s, "--max-sim-s"),
        stop_at_percent=None if args.stop_at_percent is None else _percent(args.stop_at_percent),
        overrides=overrides,
        record=None if args.record is None else check_record_path(args.record),
        initial_poses=args.initial_poses,
        charge_compute=args.charge_compute,
    )
    summary = run_episode(cfg, args.out, truth_report=StderrTruthReport())
    print(json.dumps(summary, sort_keys=False), flush=True)
    return 0


def _world(name: str, robots: int):
    try:
        world = load_world(name)
        check_robot_count(world, robots)
    except (WorldError, ValueError) as exc:
        raise CliError(str(exc)) from None
    return world


def _strategy(name: str) -> str:
    known = available_strategies()
    if name not in known:
        raise CliError(f"unknown strategy {name!r}; known: {', '.join(known)}")
    return name


def _positive(v: float, flag: str) -> float:
    if not math.isfinite(v) or v <= 0:
        raise CliError(f"{flag} must be a positive number, got {v}")
    return v


def _percent(v: float) -> float:
    if not math.isfinite(v) or not 0 < v <= 100:
        raise CliError(f"--stop-at-percent must be in (0, 100], got {v}")
    return v
