"""``octofleet health --service S``: exit 0 when the service's liveliness token is on the bus, else 1
(for container health checks)."""

from __future__ import annotations

import argparse
import threading

from services.commands.robot import derived_robot_name
from services.errors import CliError
from services.process import add_bus_flags, bus_settings, check_fleet
from shared.bus.keys import Keys, is_valid_name

SERVICES = ("sim", "server", "evaluator", "dashboard", "robot")


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``health`` command."""
    p = sub.add_parser("health", help="check that a service of the fleet is alive (liveliness)")
    add_bus_flags(p)
    p.add_argument("--fleet", default="default", help="fleet name (default 'default')")
    p.add_argument("--service", required=True, choices=SERVICES, help="which service to look for")
    p.add_argument("--name", default=None, help="the robot's name (with --service robot; default any)")
    p.add_argument("--name-from-hostname", action="store_true",
                   help="the robot is named after this host (as with octofleet robot --name-from-hostname)")
    p.add_argument("--name-from-replica", action="store_true",
                   help="the robot is named after its docker-compose replica (octofleet robot "
                   "--name-from-replica)")
    p.add_argument("--timeout-s", type=float, default=3.0, help="how long to wait (default 3 s)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Return 0 if the token shows up within the timeout, 1 otherwise."""
    from services.bus.zenoh_bus import ZenohBus

    keys = Keys(check_fleet(args.fleet))
    name = args.name or derived_robot_name(args)
    key = liveliness_key(keys, args.service, name)
    if not args.timeout_s > 0:
        raise CliError(f"--timeout-s must be positive, got {args.timeout_s}")
    seen = threading.Event()
    with ZenohBus(bus_settings(args, name)) as bus:
        bus.subscribe_liveliness(key, lambda k, alive: alive and seen.set())
        ok = seen.wait(args.timeout_s)
    print(f"{args.service}: {'alive' if ok else 'not seen'} ({key})")
    return 0 if ok else 1


def liveliness_key(keys: Keys, service: str, name: str | None) -> str:
    """Return the liveliness key expression of ``service`` (a robot: ``name`` or any)."""
    if service != "robot":
        if name is not None:
            raise CliError("--name is only for --service robot")
        return getattr(keys, f"alive_{service}")
    if name is not None and not is_valid_name(name):
        raise CliError(f"invalid robot name {name!r}")
    return keys.alive_robot(name or "*")
