"""``octofleet robot --name NAME``: one robot process; it joins a running fleet through the sim (at the next
free start, or with ``--pose X,Y,YAW`` where it is asked to: a robot joining anywhere at runtime)."""

from __future__ import annotations

import argparse
import math
import re
import socket
from collections.abc import Callable

from services.errors import CliError
from services.process import (
    add_bus_flags,
    add_settings_flags,
    bus_settings,
    check_fleet,
    load_settings,
    setup_logging,
)
from services.replica import ReplicaError, replica_number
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
    add_settings_flags(p, RobotSettings, skip=("strategy_settings", "join_pose"))
    p.add_argument("--pose", default=None, metavar="X,Y,YAW",
                   help="ask the sim to spawn this robot at world x, y (m) and yaw (degrees), known to the "
                   "fleet or not (with --initial-poses unknown the server registers it); refused if "
                   "outside the world or in collision (a negative X: --pose=-1,2,0)")
    add_strategy_settings_flags(p)
    names = p.add_mutually_exclusive_group()
    names.add_argument("--name-from-hostname", action="store_true",
                       help="name the robot after this host")
    names.add_argument("--name-from-replica", action="store_true",
                       help="name the robot rN after its docker-compose replica number N (docker-compose up "
                       "--scale robot=N; the names the router's access rules know, see docs/fleet.md)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Validate the flags and run the robot process."""
    from services.robot.main import RobotProcessConfig, main

    name = derived_robot_name(args)
    overrides = overrides_from_args(args)
    own = overrides.strategy or None
    extra = {} if args.pose is None else {"join_pose": parse_pose(args.pose)}
    settings = load_settings(RobotSettings, args, name=args.name or name, strategy_settings=own, **extra)
    check_fleet(settings.fleet)
    if settings.strategy not in available_strategies():
        raise CliError(f"unknown strategy {settings.strategy!r}; known: {', '.join(available_strategies())}")
    if overrides.coordinator:
        raise CliError("a robot takes no coordinator settings (coordinator.KEY goes to the server)")
    effective_settings(settings.strategy, StrategyOverrides(settings.strategy_settings), False)
    config = RobotProcessConfig(settings, bus_settings(args, settings.name))
    setup_logging()
    return main(config)


def derived_robot_name(args: argparse.Namespace) -> str | None:
    """Return the name --name-from-hostname or --name-from-replica gives (None without either)."""
    if getattr(args, "name_from_hostname", False):
        return hostname_robot_name(socket.gethostname())
    if getattr(args, "name_from_replica", False):
        return replica_robot_name()
    return None


def replica_robot_name(number: Callable[[], int] | None = None) -> str:
    """Return ``r<N>`` for docker-compose replica N (``number``: replica_number); raise CliError outside a
    scaled Compose service."""
    try:
        return f"r{(number or replica_number)()}"
    except (ReplicaError, OSError) as exc:
        raise CliError(f"--name-from-replica: {exc}") from None


def hostname_robot_name(hostname: str) -> str:
    """Return a valid robot name made from a host name (lower case, other characters as '-')."""
    name = re.sub(r"[^a-z0-9_-]", "-", hostname.lower().split(".")[0]).lstrip("-_")[:32]
    return name or "robot"


def parse_pose(text: str) -> tuple[float, float, float]:
    """Return (x m, y m, yaw rad) from ``X,Y,YAW`` (yaw in degrees); CliError unless three finite numbers."""
    parts = text.split(",")
    try:
        x, y, yaw_deg = (float(v) for v in parts)
    except ValueError:
        raise CliError(f"--pose must be X,Y,YAW (three numbers; yaw in degrees), got {text!r}") from None
    if not all(math.isfinite(v) for v in (x, y, yaw_deg)):
        raise CliError(f"--pose must be finite, got {text!r}")
    return x, y, math.radians(yaw_deg)
