"""``octofleet robot --name NAME``: one robot process; it joins a running fleet through the sim."""

from __future__ import annotations

import argparse
import re
import socket

from services.errors import CliError
from services.process import (
    add_bus_flags,
    add_settings_flags,
    bus_settings,
    check_fleet,
    load_settings,
    setup_logging,
)
from services.robot.settings import RobotSettings
from services.strategy_settings import (
    StrategyOverrides,
    add_strategy_settings_flags,
    effective_settings,
    overrides_from_args,
)
from shared.strategies import available_strategies


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``robot`` command."""
    p = sub.add_parser("robot", help="one robot process: joins the fleet, explores, follows the server")
    add_bus_flags(p)
    add_settings_flags(p, RobotSettings, skip=("strategy_settings",))
    add_strategy_settings_flags(p)
    p.add_argument("--name-from-hostname", action="store_true",
                   help="name the robot after this host (for scaled containers)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Validate the flags and run the robot process."""
    from services.robot.main import RobotProcessConfig, main

    name = hostname_robot_name(socket.gethostname()) if args.name_from_hostname else None
    overrides = overrides_from_args(args)
    own = overrides.strategy or None
    settings = load_settings(RobotSettings, args, name=args.name or name, strategy_settings=own)
    check_fleet(settings.fleet)
    if settings.strategy not in available_strategies():
        raise CliError(f"unknown strategy {settings.strategy!r}; known: {', '.join(available_strategies())}")
    if overrides.coordinator:
        raise CliError("a robot takes no coordinator settings (coordinator.KEY goes to the server)")
    effective_settings(settings.strategy, StrategyOverrides(settings.strategy_settings), False)
    config = RobotProcessConfig(settings, bus_settings(args))
    setup_logging()
    return main(config)


def hostname_robot_name(hostname: str) -> str:
    """Return a valid robot name made from a host name (lower case, other characters as '-')."""
    name = re.sub(r"[^a-z0-9_-]", "-", hostname.lower().split(".")[0]).lstrip("-_")[:32]
    return name or "robot"
