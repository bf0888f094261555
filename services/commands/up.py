"""``octofleet up``: launch a whole fleet (sim, server, evaluator, N robots, dashboard) as OS processes."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from services.commands.run import INITIAL_POSES
from services.errors import CliError
from services.process import check_fleet, check_world, setup_logging
from services.recording.paths import check_port, check_record_path
from services.strategy_settings import add_strategy_settings_flags, effective_settings, overrides_from_args
from shared.strategies import available_strategies, strategy_class


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``up`` command."""
    p = sub.add_parser("up", help="launch the fleet: every service as its own process over Zenoh")
    p.add_argument("--world", required=True, help="a shipped world's name or a path to a world file")
    p.add_argument("--robots", type=int, default=3, help="number of robots (default 3)")
    p.add_argument("--rtf", type=float, default=4.0, help="sim seconds per wall second (default 4; 0 = max)")
    p.add_argument("--fleet", default="default", help="fleet name (default 'default')")
    p.add_argument("--strategy", default="oens", help="exploration strategy (default oens)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--no-dashboard", action="store_true", help="do not start the dashboard")
    p.add_argument("--dashboard-port", type=int, default=8000, help="dashboard HTTP port (default 8000)")
    p.add_argument("--exit-when-done", action="store_true",
                   help="stop the fleet when the evaluator reports it done (or at --max-sim-s)")
    p.add_argument("--max-sim-s", type=float, default=None, help="stop at this sim time (seconds)")
    p.add_argument("--lease-s", type=float, default=10.0, help="zenoh link lease in seconds (default 10)")
    p.add_argument("--runs-dir", type=Path, default=Path("runs"),
                   help="where <fleet>/endpoint is written (default runs)")
    p.add_argument("--stop-timeout-s", type=float, default=10.0,
                   help="wall seconds between SIGTERM and SIGKILL at shutdown (default 10)")
    p.add_argument("--record", type=Path, default=None, metavar="FILE.mcap",
                   help="record every bus message (and Foxglove channels) to this MCAP file")
    p.add_argument("--foxglove-port", type=int, default=None, metavar="PORT",
                   help="serve the Foxglove channels live on ws://127.0.0.1:PORT (e.g. 8765)")
    p.add_argument("--initial-poses", choices=INITIAL_POSES, default="known",
                   help="known (default): the server merges from the start poses; unknown: only the sim "
                   "and the evaluator know them, the server registers the robots' maps")
    add_strategy_settings_flags(p)
    p.set_defaults(func=up_command)


def up_command(args: argparse.Namespace) -> int:
    """Validate the flags and run the fleet."""
    from services.launcher.main import UpConfig, main

    world = check_world(args.world, args.robots)
    if args.strategy not in available_strategies():
        raise CliError(f"unknown strategy {args.strategy!r}; known: {', '.join(available_strategies())}")
    _check(math.isfinite(args.rtf) and args.rtf >= 0, f"--rtf must be >= 0, got {args.rtf}")
    _check(0 <= args.dashboard_port <= 65535, f"--dashboard-port out of range: {args.dashboard_port}")
    _check(args.max_sim_s is None or (math.isfinite(args.max_sim_s) and args.max_sim_s > 0),
           f"--max-sim-s must be positive, got {args.max_sim_s}")
    _check(0.1 <= args.lease_s <= 3600, f"--lease-s must be within [0.1, 3600], got {args.lease_s}")
    _check(args.stop_timeout_s > 0, f"--stop-timeout-s must be positive, got {args.stop_timeout_s}")
    overrides = overrides_from_args(args)
    with_server = args.robots > 1 and strategy_class(args.strategy).coordinator is not None
    settings = effective_settings(args.strategy, overrides, with_coordinator=with_server)
    cfg = UpConfig(
        world=args.world,
        world_name=world.name,
        robots=args.robots,
        strategy=args.strategy,
        seed=args.seed,
        rtf=args.rtf,
        fleet=check_fleet(args.fleet),
        dashboard=not args.no_dashboard,
        dashboard_port=args.dashboard_port,
        exit_when_done=args.exit_when_done,
        max_sim_s=args.max_sim_s,
        lease_s=args.lease_s,
        runs_dir=args.runs_dir,
        stop_timeout_s=args.stop_timeout_s,
        coordinator=strategy_class(args.strategy).coordinator,
        overrides=overrides,
        strategy_settings=settings,
        record=None if args.record is None else check_record_path(args.record),
        foxglove_port=None if args.foxglove_port is None else check_port(args.foxglove_port,
                                                                         "--foxglove-port"),
        initial_poses=args.initial_poses,
    )
    setup_logging()
    return main(cfg)


def _check(ok: bool, message: str) -> None:
    """Raise CliError(message) unless ``ok``."""
    if not ok:
        raise CliError(message)
