"""``octofleet sim``: the simulation process (the fleet's hub)."""

from __future__ import annotations

import argparse

from services.errors import CliError
from services.process import (
    add_bus_flags,
    add_settings_flags,
    bus_settings,
    check_fleet,
    check_world,
    load_settings,
    setup_logging,
)
from services.sim.settings import SimServiceSettings

WAITABLE = ("server", "evaluator", "dashboard")


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``sim`` command."""
    p = sub.add_parser("sim", help="the simulation process: physics, sensors, the clock and robot joins")
    add_bus_flags(p)
    add_settings_flags(p, SimServiceSettings)
    p.add_argument("--wait-robots", type=int, default=0, help="hold the clock until N robots are alive")
    p.add_argument("--wait-for", action="append", choices=WAITABLE, default=[],
                   help="hold the clock until this service is alive (repeatable)")
    p.add_argument("--wait-timeout-s", type=float, default=120.0,
                   help="start the clock anyway after this many wall seconds (default 120)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Validate the flags and run the sim process."""
    from services.sim.main import SimProcessConfig, main

    settings = load_settings(SimServiceSettings, args)
    check_fleet(settings.fleet)
    check_world(settings.world)
    if args.wait_robots < 0:
        raise CliError(f"--wait-robots must be >= 0, got {args.wait_robots}")
    if not args.wait_timeout_s > 0:
        raise CliError(f"--wait-timeout-s must be positive, got {args.wait_timeout_s}")
    config = SimProcessConfig(
        settings, bus_settings(args), args.wait_robots, tuple(args.wait_for), args.wait_timeout_s
    )
    setup_logging()
    return main(config)
